"""acados environment and code-generation cache: build, reuse without compiling, coexistence."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from maglev._util.cache import cache_root
from maglev.control import acados_env
from maglev.control.acados_env import build_solver, ensure_acados, ocp_hash

pytestmark = pytest.mark.acados


def pendulum_ocp(N: int = 10, tf: float = 1.0, u_max: float = 1.0, max_iter: int = 50, extra_state=False,
                 r: float = 0.1):
    """A small swing-up-like OCP: x = [angle, rate] (+ an integrator state), u = torque."""
    ensure_acados()
    from acados.acados_template import AcadosModel, AcadosOcp

    nx = 3 if extra_state else 2
    x, u = ca.SX.sym("x", nx), ca.SX.sym("u", 1)
    f = [x[1], -ca.sin(x[0]) + u[0]] + ([x[0]] if extra_state else [])
    m = AcadosModel()
    m.name, m.x, m.u, m.f_expl_expr = "tmp", x, u, ca.vertcat(*f)
    m.cost_y_expr = ca.vertcat(x, u)
    ocp = AcadosOcp()
    ocp.model, ocp.dims.N = m, N
    ocp.cost.cost_type = "NONLINEAR_LS"
    ocp.cost.W = np.diag([1.0] * nx + [r])
    ocp.cost.yref = np.zeros(nx + 1)
    ocp.constraints.lbu, ocp.constraints.ubu, ocp.constraints.idxbu = (np.array([-u_max]),
                                                                        np.array([u_max]), np.array([0]))
    ocp.constraints.x0 = np.zeros(nx)
    so = ocp.solver_options
    so.tf, so.nlp_solver_type, so.nlp_solver_max_iter, so.tol = tf, "SQP", max_iter, 1e-10
    return ocp


def solve_from(solver, x0) -> tuple[np.ndarray, float]:
    solver.set(0, "lbx", np.asarray(x0, float))
    solver.set(0, "ubx", np.asarray(x0, float))
    assert solver.solve() == 0
    return np.array([solver.get(k, "u")[0] for k in range(solver.N)]), float(solver.get_cost())


def test_ensure_acados_is_idempotent_and_sets_the_environment():
    ensure_acados()
    ensure_acados()
    import acados

    assert os.environ["ACADOS_SOURCE_DIR"] == acados.DIR
    assert os.environ["TERA_PATH"] == acados.TERA_PATH


def test_cache_root_follows_maglev_cache_dir(monkeypatch, tmp_path):
    monkeypatch.setenv("MAGLEV_CACHE_DIR", str(tmp_path))
    assert cache_root("acados") == (tmp_path / "acados").resolve()
    monkeypatch.setenv("MAGLEV_CACHE_DIR", "~/somewhere")
    assert cache_root("tables") == (Path.home() / "somewhere" / "tables").resolve()
    monkeypatch.delenv("MAGLEV_CACHE_DIR")
    assert cache_root("acados") == (Path.home() / ".cache" / "maglev" / "acados").resolve()


def test_hash_sees_model_dims_and_options_but_not_the_name():
    base = ocp_hash(pendulum_ocp())
    renamed = pendulum_ocp()
    renamed.model.name = "other"
    assert ocp_hash(renamed) == base
    assert ocp_hash(pendulum_ocp(N=11)) != base
    assert ocp_hash(pendulum_ocp(max_iter=3)) != base
    assert ocp_hash(pendulum_ocp(u_max=2.0)) != base
    changed = pendulum_ocp()
    changed.model.f_expl_expr = ca.vertcat(changed.model.x[1], -2 * ca.sin(changed.model.x[0]))
    assert ocp_hash(changed) != base
    assert ocp_hash(pendulum_ocp(r=5.0)) == base  # weights are data (set_weights), not code


def test_a_solver_loaded_for_other_weights_solves_with_its_own_weights(tmp_path):
    cheap, info = build_solver(pendulum_ocp(r=0.1), prefix="pend", cache_dir=tmp_path / "a")
    costly, info2 = build_solver(pendulum_ocp(r=5.0), prefix="pend", cache_dir=tmp_path / "a")
    assert info.compiled and not info2.compiled and info2.folder == info.folder
    # the reference: the same OCP compiled on its own, with its weights in the generated code
    alone, info3 = build_solver(pendulum_ocp(r=5.0), prefix="pend", cache_dir=tmp_path / "b")
    assert info3.compiled
    u_loaded, cost_loaded = solve_from(costly, [0.5, 0.0])
    u_alone, cost_alone = solve_from(alone, [0.5, 0.0])
    np.testing.assert_allclose(u_loaded, u_alone, rtol=0, atol=1e-9)  # converged to 1e-10
    assert cost_loaded == pytest.approx(cost_alone, rel=1e-9)
    # and the weights matter here: the cheap input's plan is another one
    u_cheap, _ = solve_from(cheap, [0.5, 0.0])
    assert np.max(np.abs(u_cheap - u_alone)) > 1e-2


def test_build_solve_then_reuse_without_compiling(tmp_path, monkeypatch):
    solver, info = build_solver(pendulum_ocp(), prefix="pend", cache_dir=tmp_path)
    assert info.compiled and info.folder.parent == tmp_path.resolve()
    assert info.name.startswith("pend_") and info.key.startswith(info.name.split("_")[1])
    u_first, cost_first = solve_from(solver, [0.5, 0.0])
    assert abs(u_first[0]) <= 1.0 + 1e-9 and cost_first > 0
    lib = info.folder / f"libacados_ocp_solver_{info.name}.so"
    mtime = lib.stat().st_mtime_ns

    # from here on nothing may generate or compile: every way acados starts a tool is blocked
    def forbidden(*args, **kwargs):
        raise AssertionError(f"a tool was started while loading a cached solver: {args}")

    import acados.acados_template.acados_ocp_solver as aos
    import acados.acados_template.utils as autils
    monkeypatch.setattr(aos, "call", forbidden)
    monkeypatch.setattr(subprocess, "call", forbidden)
    monkeypatch.setattr(subprocess, "Popen", forbidden)
    monkeypatch.setattr(os, "system", forbidden)
    monkeypatch.setattr(autils.os, "system", forbidden)
    solver2, info2 = build_solver(pendulum_ocp(), prefix="pend", cache_dir=tmp_path)
    assert not info2.compiled and info2.folder == info.folder
    assert lib.stat().st_mtime_ns == mtime
    u_again, cost_again = solve_from(solver2, [0.5, 0.0])
    np.testing.assert_array_equal(u_again, u_first)  # same library, same data: bit-identical
    assert cost_again == cost_first


def test_an_incomplete_build_is_rebuilt(tmp_path):
    _, info = build_solver(pendulum_ocp(N=8), prefix="pend", cache_dir=tmp_path)
    (info.folder / acados_env._MARKER).unlink()
    _, info2 = build_solver(pendulum_ocp(N=8), prefix="pend", cache_dir=tmp_path)
    assert info2.compiled


def test_two_different_solvers_in_one_process_match_each_alone(tmp_path):
    a, _ = build_solver(pendulum_ocp(N=10), prefix="pend", cache_dir=tmp_path)
    ua, ca_ = solve_from(a, [0.5, 0.0])
    b, info_b = build_solver(pendulum_ocp(N=25, tf=2.0, extra_state=True, max_iter=30), prefix="pend",
                             cache_dir=tmp_path)
    ub, cb = solve_from(b, [0.3, 0.1, 0.0])
    # interleave: solve each again after the other; each must give its own answer again
    for _ in range(2):
        ua2, ca2 = solve_from(a, [0.5, 0.0])
        ub2, cb2 = solve_from(b, [0.3, 0.1, 0.0])
        np.testing.assert_allclose(ua2, ua, rtol=0, atol=1e-9)  # converged to 1e-10: same optimum
        np.testing.assert_allclose(ub2, ub, rtol=0, atol=1e-9)
        assert ca2 == pytest.approx(ca_, rel=1e-9) and cb2 == pytest.approx(cb, rel=1e-9)
    assert len(ua) == 10 and len(ub) == 25 and info_b.name != a.model_name

