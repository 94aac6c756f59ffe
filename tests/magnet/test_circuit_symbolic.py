"""The equivalent circuit as CasADi SX arithmetic (``magnet_eval = "circuit"``) against the
numpy circuit, whose safeguarded Newton iterates to 1e-14 and is independent of the unrolled one."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from maglev.config import ParameterError, load_params
from maglev.magnet.circuit_symbolic import N_NEWTON, SymbolicCircuitMagnet


@pytest.fixture(scope="module")
def magnet(params, tables):
    return SymbolicCircuitMagnet(params.magnet, I_max=float(tables.I[-1]))


def test_matches_the_converged_circuit_on_the_whole_table_box(params, tables, magnet):
    s = np.linspace(params.magnet.table_s_min, params.magnet.table_s_max, 47)[:, None]
    I = np.linspace(0.01, 1.0, 45)[None, :] * tables.I[-1]
    # the default step count reaches rounding level everywhere (deep saturation included)
    assert magnet.newton_error(s, I) < 1e-10


def test_fewer_newton_steps_are_less_accurate(params, tables):
    # the unrolled count matters: the test above would catch a broken iteration only if
    # truncating it shows (guards against a starting guess that is already the answer)
    s = np.linspace(0.004, 0.016, 13)[:, None]
    I = np.linspace(0.3, 2.5, 12)[None, :] * 25.3
    short = SymbolicCircuitMagnet(params.magnet, I_max=float(tables.I[-1]), n_newton=1)
    assert short.newton_error(s, I) > 1e-4 > 1e3 * SymbolicCircuitMagnet(
        params.magnet, I_max=float(tables.I[-1]), n_newton=N_NEWTON).newton_error(s, I)


def test_reciprocity_of_the_symbolic_derivatives(magnet):
    # dF/dI = -d psi/ds (co-energy), here through CasADi AD of the SX expression
    s, i = ca.SX.sym("s"), ca.SX.sym("I")
    dF_dI = ca.Function("dF", [s, i], [ca.jacobian(magnet.force(s, i), i)])
    for s0, i0 in [(0.008, 20.0), (0.010, 25.3), (0.013, 40.0)]:
        lhs = float(dF_dI(s0, i0))
        rhs = -float(magnet.dpsi_ds(s0, i0))
        assert lhs == pytest.approx(rhs, rel=1e-8)


def test_psi_I_is_the_derivative_of_psi(magnet):
    s, i = ca.SX.sym("s"), ca.SX.sym("I")
    dpsi = ca.Function("dpsi", [s, i], [ca.jacobian(magnet.flux_linkage(s, i), i)])
    assert float(dpsi(0.011, 30.0)) == pytest.approx(float(magnet.dpsi_dI(0.011, 30.0)), rel=1e-8)


def test_inputs_outside_the_box_stay_finite(magnet):
    out = magnet.evaluate(np.array([1e-4, 0.01, 0.2]), np.array([-50.0, 1e4, 25.0]))
    assert np.all(np.isfinite(out))


def test_table_kind_with_circuit_eval_fails_at_load_time(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[magnet]\nkind = "table"\ntable_file = "x.npz"\n'
                   '[controller]\nmagnet_eval = "circuit"\n')
    with pytest.raises(ParameterError, match="magnet_eval"):
        load_params(bad)
