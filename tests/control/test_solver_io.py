"""The all-stages C loops of ``flat_io`` move exactly what the per-stage calls move."""

from __future__ import annotations

import os
import shutil

import numpy as np
import pytest

from maglev.control.nmpc.flat_io import load_flat_io
from maglev.control.nmpc.solver_io import SolverIO
from maglev.vehicle.control_model import full_parameters

pytestmark = pytest.mark.acados


def _have_compiler() -> bool:
    return bool(os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc"))


@pytest.fixture
def io(c2m):
    if load_flat_io() is None:
        if _have_compiler():  # a compiler is there, so the helper must have been built
            pytest.fail("a C compiler is available but the flat I/O helper did not compile")
        pytest.skip("no C compiler: SolverIO uses its per-stage fallback only")
    c2m.reset()
    return SolverIO(c2m.solver, c2m.nx, 1, c2m.n_p)


def _per_stage(io: SolverIO) -> SolverIO:
    slow = SolverIO(io.solver, io.nx, io.nu, io.n_p)
    slow._flat = None  # the per-stage fallback, as without a compiler
    return slow


def test_flat_write_then_per_stage_read_round_trips(io):
    rng = np.random.default_rng(0)
    io.X_init[:] = rng.normal(size=io.X_init.shape)
    io.U_init[:] = rng.normal(size=io.U_init.shape)
    io.write_guess()
    slow = _per_stage(io)
    slow.read_solution()
    assert np.array_equal(slow.X, io.X_init) and np.array_equal(slow.U, io.U_init)


def test_per_stage_write_then_flat_read_round_trips(io):
    rng = np.random.default_rng(1)
    slow = _per_stage(io)
    slow.X_init[:] = rng.normal(size=slow.X_init.shape)
    slow.U_init[:] = rng.normal(size=slow.U_init.shape)
    slow.write_guess()
    io.read_solution()
    assert np.array_equal(io.X, slow.X_init) and np.array_equal(io.U, slow.U_init)


def test_flat_parameters_reach_every_stage(io, c2m):
    # a guideway rate changes the solution exactly as the per-stage update does
    x0 = c2m.spec.model.x_nom.copy()
    solutions = []
    for flat in (True, False):
        one = io if flat else _per_stage(io)
        io.reset()
        one.set_params(full_parameters([0.0, 0.05]))
        one.set_x0(x0)
        one.solve()
        one.read_solution()
        solutions.append(one.U.copy())
    np.testing.assert_array_equal(solutions[0], solutions[1])
    assert np.abs(solutions[0]).max() > 1e-3  # the rate moved the plan away from rest


def test_models_do_not_use_d_gw_and_d_gw_alone_is_not_resent(c2m, monkeypatch):
    from maglev.control.nmpc.controller import used_parameters

    # the rate, the disturbance force, the two cost targets and the preview's body reference,
    # local part of a shared body (position and rate) and gap reference; the position d_gw is
    # not used
    assert used_parameters(c2m.spec.model).tolist() == [False] + [True] * 8
    c2m.reset()
    calls = []
    original = c2m.io.set_params
    monkeypatch.setattr(c2m.io, "set_params", lambda P: (calls.append(1), original(P)))
    x = c2m.spec.model.x_nom
    for k, d_gw in enumerate((0.0, 1e-3, 2e-3)):
        c2m.step_state(1e-3 * k, x, np.array([d_gw, 0.0]))
    assert len(calls) == 1  # the first step sends p; changes of d_gw alone do not
    c2m.step_state(3e-3, x, np.array([2e-3, 0.01]))
    assert len(calls) == 2  # a change of the rate does
