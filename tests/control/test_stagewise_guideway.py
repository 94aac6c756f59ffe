"""The guideway per shooting node reaches the solver: the plan follows the previewed guideway as
the model predicts, only changed stages are sent, and real-time iterations prepare with the
horizon moved on by one sample."""

from __future__ import annotations

import numpy as np
import pytest

from maglev.control import build_controller
from maglev.control.nmpc.ocp import rk4_step
from maglev.guideway.preview import advance, stage_parameters

pytestmark = pytest.mark.acados


def _ramp_preview(ctrl, rise: float = 1e-3, start: int = 20, stop: int = 30) -> np.ndarray:
    """The guideway at rest, then rising by ``rise`` [m] between nodes ``start`` and ``stop``."""
    tau = ctrl.node_times
    d = np.interp(tau, [tau[start], tau[stop]], [0.0, rise])
    return stage_parameters(d, tau)


def _gw(ctrl) -> list[int]:
    return [ctrl.p_labels.index("d_gw"), ctrl.p_labels.index("d_gw_dot")]


def test_the_plan_obeys_the_stagewise_guideway_and_moves_before_it_arrives(c2m):
    c2m.reset()
    x = c2m.spec.model.x_nom
    P = _ramp_preview(c2m)
    c2m.step_state(0.0, x, np.zeros(2), preview=P)
    _, X, U = c2m.predicted_trajectory()
    u = U - c2m.U_nom
    F = rk4_step(c2m.spec)
    p_full = np.array(c2m.io.P)  # what the solver holds, stage by stage
    np.testing.assert_allclose(p_full[:, _gw(c2m)], P, rtol=0, atol=0)
    # every shooting interval of the plan is the model's RK4 step with that stage's guideway
    for k in range(c2m.N):
        nxt = np.asarray(F(X[k], u[k], p_full[k])).ravel()
        np.testing.assert_allclose(X[k + 1], nxt, rtol=0, atol=1e-7)
    # ... and not with the guideway held constant, where the rate is not zero
    k = 25
    held = np.asarray(F(X[k], u[k], p_full[0])).ravel()
    assert abs(held[0] - X[k + 1][0]) > 1e-6
    # the magnet starts to follow the rise before it arrives (node 20), which the paper's
    # constant guideway cannot do
    c2m.reset()
    c2m.step_state(0.0, x, np.zeros(2))
    _, X_const, _ = c2m.predicted_trajectory()
    i_v = c2m.spec.model.x_labels.index("z1dot")
    assert abs(X[18, i_v]) > 10 * max(abs(X_const[18, i_v]), 1e-6)


def test_only_the_changed_stages_are_sent(c2m, monkeypatch):
    c2m.reset()
    x = c2m.spec.model.x_nom
    calls = {"all": 0, "rows": []}
    io = c2m.io
    set_all, set_row = io.set_params, io.set_stage_params
    monkeypatch.setattr(io, "set_params", lambda P: (calls.__setitem__("all", calls["all"] + 1),
                                                     set_all(P)))
    monkeypatch.setattr(io, "set_stage_params",
                        lambda k, row: (calls["rows"].append(k), set_row(k, row)))
    P = _ramp_preview(c2m)
    c2m.step_state(0.0, x, np.zeros(2), preview=P)
    assert calls == {"all": 1, "rows": []}
    c2m.step_state(1e-3, x, np.zeros(2), preview=P)  # the same horizon: nothing to send
    assert calls == {"all": 1, "rows": []}
    Q = P.copy()
    Q[7, 1] += 1e-3
    c2m.step_state(2e-3, x, np.zeros(2), preview=Q)
    assert calls == {"all": 1, "rows": [7]}
    c2m.step_state(3e-3, x, np.zeros(2), preview=advance(Q, c2m.node_times, 1e-3))
    assert calls["all"] == 2  # a moved horizon changes most stages: one all-stages call
    # back to the paper's constant guideway: every stage gets it again
    c2m.step_state(4e-3, x, np.array([0.0, 0.0]))
    assert calls["all"] == 3
    np.testing.assert_array_equal(np.array(io.P)[:, _gw(c2m)], 0.0)
    # ... and no body reference of the last preview is left behind
    np.testing.assert_array_equal(np.array(io.P)[:, c2m.p_labels.index("dz2_ref")], 0.0)


def test_a_constant_preview_is_the_papers_controller(c2m):
    x = c2m.spec.model.x_nom.copy()
    x[0] = 3e-4
    p = np.array([1e-3, 0.0])
    c2m.reset()
    U0 = c2m.step_state(0.0, x, p)
    c2m.reset()
    U1 = c2m.step_state(0.0, x, p, preview=stage_parameters(np.full(c2m.N + 1, 1e-3),
                                                             c2m.node_times))
    assert U1 == U0


def test_a_non_finite_preview_falls_back_to_the_constant_guideway(c2m):
    c2m.reset()
    P = _ramp_preview(c2m)
    P[10, 1] = np.nan
    c2m.step_state(0.0, c2m.spec.model.x_nom, np.zeros(2), preview=P)
    assert c2m.counts["nan_parameter"] == 1
    assert c2m.log.events[-1].detail == "preview"
    np.testing.assert_array_equal(np.array(c2m.io.P)[:, _gw(c2m)], 0.0)


def test_real_time_iterations_prepare_with_the_horizon_one_sample_on(params):
    rti = build_controller("C2M-RTI", params)
    rti.reset()
    x = rti.spec.model.x_nom
    P = _ramp_preview(rti)
    rti.step_state(0.0, x, np.zeros(2), preview=P)
    rti.prepare()
    np.testing.assert_allclose(np.array(rti.io.P)[:, _gw(rti)], advance(P, rti.node_times, 1e-3))
    rti.prepare()  # a second preparation without a feedback in between keeps that horizon
    np.testing.assert_allclose(np.array(rti.io.P)[:, _gw(rti)], advance(P, rti.node_times, 1e-3))


def _body_plan(ctrl, P: np.ndarray) -> np.ndarray:
    """The planned absolute body position z2 - z2(0) = dz2 + d_gw - (dz2 + d_gw)(0) [m] (N + 1,)
    from rest under the stage-wise guideway ``P``."""
    ctrl.reset()
    ctrl.step_state(0.0, ctrl.spec.model.x_nom, np.zeros(2), preview=P)
    _, X, _ = ctrl.predicted_trajectory()
    z2 = X[:, ctrl.spec.model.x_labels.index("dz2")] + P[:, 0]
    return z2 - z2[0]


def test_the_held_body_reference_moves_the_body_less_under_a_guideway_ahead(params):
    """The guideway rises 1 mm ahead; the multibody study's weights, where the body position
    weighs 1e4. Held (the default): the cost's body reference is the body where it is relative to
    the guideway now (dz2_ref = d_gw_0 - d_gw_k reaches the solver), so the planned body moves
    far less than with the reference at the guideway of each stage, which asks the body to rise
    with the guideway ahead. Without a preview both are the paper's controller."""
    from maglev.config import with_overrides

    w = "multibody-study"
    c2m = build_controller("C2M", params, weights=w)
    gw = build_controller("C2M", with_overrides(params, {"preview.body_reference": "guideway"}),
                          weights=w)
    assert (c2m.body_reference, gw.body_reference) == ("held", "guideway")
    P = _ramp_preview(c2m, rise=1e-3, start=5, stop=15)
    held = _body_plan(c2m, P)
    i_ref = c2m.p_labels.index("dz2_ref")
    np.testing.assert_array_equal(np.array(c2m.io.P)[:, i_ref], -P[:, 0])
    follow = _body_plan(gw, P)
    np.testing.assert_array_equal(np.array(gw.io.P)[:, i_ref], 0.0)
    # the body rises toward the guideway's 1 mm when asked to follow it; held, a fraction of that
    # within 50 ms the 1 Hz suspension lets the body rise only microns either way (the magnet
    # follows the ramp and pulls it); asked to follow the guideway it rises about 1.5 times as
    # far (13 against 8.6 um with the ideal magnet)
    assert np.max(np.abs(follow)) > 1.3 * np.max(np.abs(held))
    assert np.max(np.abs(follow)) > 1e-5
    x = c2m.spec.model.x_nom.copy()
    x[0] = 3e-4
    c2m.reset()
    gw.reset()
    assert c2m.step_state(0.0, x, np.zeros(2)) == gw.step_state(0.0, x, np.zeros(2))


def test_real_time_iterations_hold_the_body_reference_of_the_moved_horizon(params):
    rti = build_controller("C2M-RTI", params)
    rti.reset()
    P = _ramp_preview(rti)
    rti.step_state(0.0, rti.spec.model.x_nom, np.zeros(2), preview=P)
    rti.prepare()
    moved = advance(P, rti.node_times, 1e-3)[:, 0]
    np.testing.assert_allclose(np.array(rti.io.P)[:, rti.p_labels.index("dz2_ref")],
                               moved[0] - moved, rtol=0, atol=1e-15)


def _local_preview(P: np.ndarray, node_times: np.ndarray, felt: float) -> np.ndarray:
    """``P`` (N + 1, 2) with the local part of a shared body: all but ``felt`` of the increments
    (a body that feels ``felt`` of this unit's guideway ahead)."""
    local = (1.0 - felt) * (P[:, 0] - P[0, 0])
    return np.concatenate([P, stage_parameters(local, node_times)], axis=1)


def test_a_shared_body_lets_the_magnet_follow_a_guideway_rise_it_does_not_feel(params):
    """The guideway rises 1 mm ahead, the multibody study's weights. With its own share of the
    body (the paper's model) following the rise would pull the body along, so the plan trades
    gap for comfort: the magnet follows 0.09 mm of it within 50 ms. The less of the rise the
    body feels (the local part: the rest of the units' guideway stays), the closer the plan
    follows it; a local part of zero is the paper's plan bit for bit. The local part reaches
    the solver stage by stage."""
    from maglev.config import with_overrides

    c2m = build_controller("C2M", with_overrides(params, {"preview.vehicle_gap_reference":
                                                           "guideway"}), weights="multibody-study")
    P = _ramp_preview(c2m, rise=1e-3, start=5, stop=15)
    i_ds = c2m.spec.model.x_labels.index("ds")
    gap, plans = {}, {}
    for felt in (None, 1.0, 0.5, 0.0):
        c2m.reset()
        pv = P if felt is None else _local_preview(P, c2m.node_times, felt)
        c2m.step_state(0.0, c2m.spec.model.x_nom, np.zeros(2), preview=pv)
        _, X, U = c2m.predicted_trajectory()
        plans[felt] = (X, U)
        gap[felt] = np.sqrt(np.mean(X[:, i_ds] ** 2))
    i_local = [c2m.p_labels.index("d_local"), c2m.p_labels.index("d_local_dot")]
    np.testing.assert_array_equal(np.array(c2m.io.P)[:, i_local], pv[:, 2:])
    np.testing.assert_array_equal(plans[1.0][0], plans[None][0])
    np.testing.assert_array_equal(plans[1.0][1], plans[None][1])
    # planned gap error RMS over the horizon: own 0.81 mm, half felt 0.51 mm, none felt 0.34 mm
    assert gap[0.0] < 0.8 * gap[0.5] and gap[0.5] < 0.8 * gap[None]


def test_real_time_iterations_take_the_local_part_from_the_moved_horizons_start(params):
    """In the preparation the local part is moved on by one sample and taken from the moved
    horizon's start: the spring at node 0 is the measured one."""
    rti = build_controller("C2M-RTI", params)
    rti.reset()
    P = _local_preview(_ramp_preview(rti, start=0, stop=30), rti.node_times, felt=0.25)
    rti.step_state(0.0, rti.spec.model.x_nom, np.zeros(2), preview=P)
    rti.prepare()
    i_local = [rti.p_labels.index("d_local"), rti.p_labels.index("d_local_dot")]
    moved = advance(P[:, 2:], rti.node_times, 1e-3)
    got = np.array(rti.io.P)[:, i_local]
    assert moved[0, 0] > 0.0 and got[0, 0] == 0.0
    np.testing.assert_allclose(got[:, 0], moved[:, 0] - moved[0, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(got[:, 1], moved[:, 1], rtol=0, atol=1e-15)


def test_the_local_gap_reference_lets_the_gap_take_up_what_the_body_feels(params):
    """The guideway rises 1 mm ahead, all of it felt by the body (a rise under the whole
    vehicle: the local part is zero). With the gap reference at the local part (``ds_ref =
    d_local_k - (d_gw_k - d_gw_0)`` reaches the solver) the magnet is asked to stay where it is
    and the gap to take up the rise: the planned magnet moves far less than with the nominal
    gap as the reference. With the whole rise local (the body feels none of it) the two
    references are the same, and a preview without a local part keeps the nominal gap."""
    from maglev.config import with_overrides

    w = "multibody-study"
    plain = build_controller("C2M", with_overrides(params, {"preview.vehicle_gap_reference":
                                                             "guideway"}), weights=w)
    local = build_controller("C2M", with_overrides(params, {"preview.vehicle_gap_reference":
                                                             "local"}), weights=w)
    assert (plain.gap_reference, local.gap_reference) == ("guideway", "local")
    P = _ramp_preview(plain, rise=1e-3, start=5, stop=15)
    i_z1 = plain.spec.model.x_labels.index("z1dot")
    travel = {}
    for ctrl in (plain, local):
        ctrl.reset()
        ctrl.step_state(0.0, ctrl.spec.model.x_nom, np.zeros(2),
                        preview=_local_preview(P, ctrl.node_times, felt=1.0))
        _, X, _ = ctrl.predicted_trajectory()
        travel[ctrl.gap_reference] = np.sum(np.abs(X[:-1, i_z1])) * ctrl.dt  # magnet path [m]
    i_ref = local.p_labels.index("ds_ref")
    np.testing.assert_allclose(np.array(local.io.P)[:, i_ref], -(P[:, 0] - P[0, 0]), atol=1e-18)
    np.testing.assert_array_equal(np.array(plain.io.P)[:, i_ref], 0.0)
    assert travel["local"] < 0.3 * travel["guideway"]
    for ctrl in (plain, local):  # all of the rise local: both follow it alike
        ctrl.reset()
        ctrl.step_state(0.0, ctrl.spec.model.x_nom, np.zeros(2),
                        preview=_local_preview(P, ctrl.node_times, felt=0.0))
    np.testing.assert_allclose(np.array(local.io.P)[:, i_ref], 0.0, atol=1e-18)
    np.testing.assert_allclose(local.predicted_trajectory()[1], plain.predicted_trajectory()[1],
                               rtol=0, atol=1e-12)
    # a preview without a local part (the map's) keeps the nominal gap as the reference
    local.reset()
    local.step_state(0.0, local.spec.model.x_nom, np.zeros(2), preview=P)
    np.testing.assert_array_equal(np.array(local.io.P)[:, i_ref], 0.0)


def test_a_gap_offset_asks_the_gap_to_take_up_the_felt_part_that_has_arrived(params):
    """A fifth preview column (``VehiclePreview.felt_mean``: the bodies have already felt
    0.1 mm of guideway that the gap is to take up) is added to the local gap reference at every
    stage, reaches the solver, and the plan moves the gap toward it; a zero fifth column is the
    four-column plan bit for bit. The real-time iterations' preparation (where this sample's
    horizon enters, moved on by one sample) keeps the offset."""
    w = "multibody-study"
    c2m = build_controller("C2M", params, weights=w)
    assert c2m.gap_reference == "local"
    i_ds = c2m.spec.model.x_labels.index("ds")
    i_ref = c2m.p_labels.index("ds_ref")
    P4 = _local_preview(_ramp_preview(c2m, rise=0.0), c2m.node_times, felt=1.0)

    def with_offset(g: float) -> np.ndarray:
        return np.concatenate([P4, np.full((P4.shape[0], 1), g)], axis=1)

    plans = {}
    for g in (None, 0.0, 1e-4):
        c2m.reset()
        c2m.step_state(0.0, c2m.spec.model.x_nom, np.zeros(2),
                       preview=P4 if g is None else with_offset(g))
        plans[g] = c2m.predicted_trajectory()[1]
        np.testing.assert_allclose(np.array(c2m.io.P)[:, i_ref], g or 0.0, rtol=0, atol=1e-18)
    np.testing.assert_array_equal(plans[0.0], plans[None])
    late = plans[1e-4][c2m.N // 2:, i_ds]  # planned gap over the horizon's second half [m]
    # toward the offset, not past it: from rest in 50 ms about 8 % (the current the offset gap
    # needs is weighted too, and so is the magnet acceleration that moves it)
    assert 0.05e-4 < late.mean() < 1e-4 and np.all(np.diff(late[:10]) > 0), late.mean()
    rti = build_controller("C2M-RTI", params, weights=w)
    rti.reset()
    rti.step_state(0.0, rti.spec.model.x_nom, np.zeros(2), preview=with_offset(1e-4))
    rti.prepare()
    np.testing.assert_allclose(np.array(rti.io.P)[:, i_ref], 1e-4, rtol=0, atol=1e-18)
