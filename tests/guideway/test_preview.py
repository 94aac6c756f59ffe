"""Guideway preview: stage parameters, the vehicle's profile store, the map and its error model."""

from __future__ import annotations

import numpy as np
import pytest

from maglev.config import load_params, with_overrides
from maglev.guideway.bending import GirderBending
from maglev.guideway.preview import (
    GuidewayMap,
    MapPreview,
    ProfileStore,
    RideMap,
    SharedBody,
    VehiclePreview,
    advance,
    anchored_horizon,
    guideway_map,
    integrated_horizon,
    stage_parameters,
)
from maglev.guideway.profile import GuidewayProfile, guideway_profile

V = 600 / 3.6
DELTA = 1e-3
TAU = np.arange(51) * 1e-3  # C2M's nodes: 50 intervals of 1 ms
INTERP = 2 * 1e-4 * (2 * np.pi * V * DELTA / 3.0) ** 2 / 8
"""Linear interpolation error of the 3 m, 0.1 mm wave of ``_sine`` between reports one sample
(0.167 m) apart, (k h)^2 / 8 of its amplitude, twice: reports -> cells -> reads (3 um)."""


def _sine(x):
    """A smooth test profile: 1 mm at 24.768 m wavelength plus 0.1 mm at 3 m [m]."""
    return 1e-3 * np.sin(2 * np.pi * x / 24.768) + 1e-4 * np.sin(2 * np.pi * x / 3.0 + 0.3)


def test_stage_rates_are_the_mean_rates_of_the_intervals_on_any_grid():
    tau = np.concatenate([[0.0], np.cumsum([1e-3] * 5 + [2e-3, 4e-3, 8e-3])])
    d = _sine(100.0 + V * tau)
    P = stage_parameters(d, tau)
    assert P.shape == (tau.size, 2)
    np.testing.assert_array_equal(P[:, 0], d)
    # integrating the stage rates over the intervals gives back every node exactly
    np.testing.assert_allclose(d[0] + np.concatenate([[0], np.cumsum(P[:-1, 1] * np.diff(tau))]),
                               d, rtol=0, atol=1e-15)
    assert P[-1, 1] == P[-2, 1]


def test_stage_parameters_of_a_constant_guideway_are_the_papers():
    P = stage_parameters(np.full((3, TAU.size), 2e-3), TAU)
    assert np.all(P[..., 0] == 2e-3) and np.all(P[..., 1] == 0.0)


def test_advancing_a_horizon_moves_it_by_one_sample_on_the_uniform_grid():
    d = _sine(40.0 + V * TAU)
    P = stage_parameters(d, TAU)
    nxt = advance(P, TAU, 1e-3)
    np.testing.assert_allclose(nxt[:-1, 0], d[1:], rtol=0, atol=1e-16)
    assert nxt[-1, 0] == d[-1] and nxt[-1, 1] == 0.0  # nothing known beyond: held
    np.testing.assert_allclose(nxt[:-2, 1], P[1:-1, 1], rtol=1e-12)


def test_anchor_uses_increments_and_holds_the_last_known_value():
    stored = np.array([[5.0, 6.0, 8.0, np.nan, np.nan], [np.nan, 1.0, 2.0, 3.0, 4.0]])
    known = np.isfinite(stored)
    d = anchored_horizon(np.array([1.0, 7.0]), stored, known)
    np.testing.assert_array_equal(d[0], [1.0, 2.0, 4.0, 4.0, 4.0])  # held after node 2
    np.testing.assert_array_equal(d[1], [7.0] * 5)  # node 0 unknown: constant, the paper's


def test_store_fills_the_track_between_reports_and_keeps_the_latest():
    store = ProfileStore(resolution=0.05)
    x = np.array([10.0, 5.0])  # two reporters 5 m apart, the first ahead
    for k in range(40):
        X = x + V * DELTA * k
        store.report(X, _sine(X))
    # passed by both: everything between the rear reporter's start and the front one's position
    q = np.linspace(5.2, 10.0 + V * DELTA * 39 - 0.1, 400)
    d, known = store.lookup(q)
    assert known.all()
    # linear interpolation of reports 0.167 m apart on a 3 m wave: error < (k h)^2 / 8 of 0.1 mm
    np.testing.assert_allclose(d, _sine(q), atol=INTERP)
    d_out, known_out = store.lookup(np.array([4.0, 10.0 + V * DELTA * 39 + 0.2]))
    assert not known_out.any() and np.isnan(d_out).all()
    # a later reporter over the same track overwrites what the earlier one saw
    later = ProfileStore(resolution=0.05)
    for value in (1.0, 2.0):  # reporter 0 passes 0 -> 10 m seeing 1, then reporter 1 seeing 2
        for X in np.linspace(0.0, 10.0, 61):
            later.report(np.array([X if value == 1.0 else -1.0, X if value == 2.0 else 20.0]),
                         np.array([value, value]))
    np.testing.assert_array_equal(later.lookup(np.array([2.0, 5.0, 9.0]))[0], 2.0)


def test_store_forgets_what_falls_out_of_its_capacity():
    store = ProfileStore(resolution=0.1, capacity=20.0)
    for k in range(400):  # one reporter travels 66.7 m
        X = np.array([V * DELTA * k])
        store.report(X, _sine(X))
    _, known = store.lookup(np.array([1.0, 40.0, 60.0]))
    assert known.tolist() == [False, False, True]


def test_store_at_standstill_writes_nothing():
    store = ProfileStore()
    for _ in range(5):
        store.report(np.array([3.0]), np.array([1e-3]))
    assert not store.lookup(np.array([3.0]))[1].any()


def _ride_vehicle(n_samples, x_units, profile=_sine, node_times=TAU):
    prev = VehiclePreview(node_times, V)
    for k in range(n_samples):
        X = x_units + V * DELTA * k
        P = prev.step(X, profile(X))
    return prev, X, P


def test_vehicle_preview_hands_each_unit_the_guideway_the_units_ahead_passed():
    x_units = 100.0 - 1.548 * np.arange(8)  # front to rear, the half-magnet pitch
    prev, X, P = _ride_vehicle(200, x_units)
    assert P.shape == (8, TAU.size, 2)
    # the front unit has nothing ahead: the paper's constant guideway
    assert prev.known_nodes[0] == 0
    np.testing.assert_array_equal(P[0, :, 0], _sine(X[0]))
    assert np.all(P[0, :, 1] == 0.0)
    # unit i knows the track up to the front unit's position: nodes with X_i + v tau <= X_0
    expected = np.array([np.sum(X[i] + V * TAU <= X[0] - 0.05) for i in range(8)])
    assert np.all(np.abs(prev.known_nodes - expected) <= 1)
    for i in range(1, 8):
        m = prev.known_nodes[i]
        truth = _sine(X[i]) + _sine(X[i] + V * TAU[:m]) - _sine(X[i])
        np.testing.assert_allclose(P[i, :m, 0], truth, atol=INTERP)
        np.testing.assert_array_equal(P[i, m:, 0], P[i, m - 1, 0])  # held constant beyond
    # unit 6 and behind see the whole 50 ms horizon (9.3 m > 8.3 m ahead)
    assert np.all(prev.known_nodes[6:] == TAU.size)
    np.testing.assert_allclose(P[7, :-1, 1], np.diff(_sine(X[7] + V * TAU)) / 1e-3,
                               atol=2 * INTERP / 1e-3)


def test_vehicle_preview_takes_the_units_estimates_as_they_are():
    # a unit's own error (e.g. an estimator's offset) stays in its own anchor only
    x_units = np.array([50.0, 40.0])
    prev = VehiclePreview(TAU, V)
    for k in range(100):
        X = x_units + V * DELTA * k
        est = _sine(X) + np.array([0.0, 3e-4])
        P = prev.step(X, est)
    np.testing.assert_allclose(P[1, 0, 0], est[1])
    np.testing.assert_allclose(P[1, :, 0] - est[1], _sine(X[1] + V * TAU) - _sine(X[1]),
                               atol=INTERP)


def test_vehicle_preview_horizon_reads_only_and_the_report_reaches_the_next_sample():
    # the loop reads every unit's horizon before the controllers run and reports their estimates
    # after: a horizon never writes, and a report is read from the next sample on
    x_units = np.array([60.0, 50.0])
    split, joint = VehiclePreview(TAU, V), VehiclePreview(TAU, V)
    for k in range(80):
        X = x_units + V * DELTA * k
        est = _sine(X) + 1e-4 * np.sin(0.3 * k)  # estimates with their own error
        P = split.horizon(X, _sine(X))
        again = split.horizon(X, _sine(X))
        split.report(X, est)
        np.testing.assert_array_equal(again, P)
        Q = joint.step(X, est)
        # the anchor only moves the horizon; the increments are those of the reports
        np.testing.assert_allclose(P[..., 0] - P[:, :1, 0], Q[..., 0] - Q[:, :1, 0], atol=1e-15)
        np.testing.assert_allclose(P[..., 1], Q[..., 1], atol=1e-12)
    assert split.known_nodes[1] == TAU.size


def _sine_rate(x):
    """The time rate [m/s] of ``_sine`` under a unit at speed V at track position x."""
    return V * (1e-3 * 2 * np.pi / 24.768 * np.cos(2 * np.pi * x / 24.768)
                + 1e-4 * 2 * np.pi / 3.0 * np.cos(2 * np.pi * x / 3.0 + 0.3))


def test_integrated_horizon_gives_back_the_rates_and_holds_past_the_known_prefix():
    rates = np.tile(np.linspace(0.01, 0.06, TAU.size), (2, 1))
    known = np.ones_like(rates, dtype=bool)
    known[1, 20] = False  # the second unit knows nodes 0-19 only
    d = integrated_horizon(np.array([1e-3, -2e-3]), rates, known, TAU)
    np.testing.assert_array_equal(d[:, 0], [1e-3, -2e-3])
    P = stage_parameters(d, TAU)
    # every known interval's stage rate is the mean of its two nodes' rates
    np.testing.assert_allclose(P[0, :-1, 1], 0.5 * (rates[0, :-1] + rates[0, 1:]), rtol=1e-9)
    np.testing.assert_allclose(P[1, :19, 1], 0.5 * (rates[1, :19] + rates[1, 1:20]), rtol=1e-9)
    # ... and past the prefix the guideway is held (rate 0), even where a later node is known
    assert np.all(P[1, 19:, 1] == 0.0)
    none = integrated_horizon(np.array([5e-4]), rates[:1], np.zeros((1, TAU.size), bool), TAU)
    np.testing.assert_array_equal(none, 5e-4)


def test_a_rate_preview_hands_each_unit_the_rates_the_units_ahead_reported():
    """Told the true rates, a store of rates gives the unit behind the guideway ahead to the
    interpolation error of its rates (reports 0.167 m apart, read between 0.05 m cells: 0.8 mm/s
    on the 3 m wave's 35 mm/s) integrated over the horizon (4.6 um over 50 ms; a position store
    2.5 um); the front unit keeps the paper's horizon."""
    x_units = 100.0 - 1.548 * np.arange(8)
    prev = VehiclePreview(TAU, V, reports="rate", one_source=True)
    for k in range(200):
        X = x_units + V * DELTA * k
        P = prev.step(X, _sine(X), reported=_sine_rate(X))
    assert prev.known_nodes[0] == 0 and np.all(P[0, :, 1] == 0.0)
    assert np.all(prev.known_nodes[6:] == TAU.size)
    truth = _sine(X[7] + V * TAU)
    np.testing.assert_allclose(P[7, :, 0], _sine(X[7]) + truth - truth[0], rtol=0, atol=6e-6)
    np.testing.assert_allclose(P[7, :-1, 1], np.diff(truth) / DELTA, rtol=0, atol=1.2e-3)


def test_rate_and_position_reports_are_checked():
    with pytest.raises(ValueError, match="reports must be"):
        VehiclePreview(TAU, V, reports="slope")


SPAN = 24.768


def _sag(s, r):
    """A girder's deflection under a moving vehicle [m]: at span position s [m] when the vehicle's
    front is r [m] past it; the girder sags as more of the vehicle comes onto it (sin^2: smooth
    across the supports, so that linear interpolation stays within ``INTERP``)."""
    return 1e-3 * np.sin(np.pi * s / SPAN) ** 2 * (1.0 - np.exp(-np.maximum(r, 0.0) / 5.0))


def _ride_flexible(n_samples, span, one_source=False):
    """Eight units in a row over identical flexible girders plus a rigid irregularity; returns the
    preview, the last sample's positions, horizons, and the guideway each unit will meet."""
    r_units = 1.548 * np.arange(8)  # how far behind the front each unit rides [m]
    prev = VehiclePreview(TAU, V, span=span, one_source=one_source)
    for k in range(n_samples):
        front = 10.0 + V * DELTA * k
        X = front - r_units
        d = _sine(X) + _sag(X % SPAN, r_units)  # the rigid profile plus the girder's sag
        P = prev.horizon(X, d)
        prev.report(X, d)
    x = X[:, None] + V * TAU[None, :]
    met = _sine(x) + _sag(x % SPAN, r_units[:, None])  # the sag under this unit, not the one ahead
    return prev, X, P, met


def test_span_correction_predicts_a_repeating_girder_deflection_the_unit_ahead_did_not_see():
    prev, X, P, met = _ride_flexible(400, SPAN)  # 67 m: more than a span and a horizon
    plain = _ride_flexible(400, None)[2]
    assert np.all(prev.corrected_nodes[6:] == TAU.size)
    inc = P[6:, :, 0] - P[6:, :1, 0]
    truth = met[6:] - met[6:, :1]
    np.testing.assert_allclose(inc, truth, rtol=0, atol=2 * INTERP)
    # the plain store hands on the sag under the unit ahead
    plain_err = np.abs(plain[6:, :, 0] - plain[6:, :1, 0] - truth).max()
    assert plain_err > 5 * 2 * INTERP  # 43 um


def test_one_source_reads_the_nearest_unit_ahead_that_passed_the_whole_horizon():
    prev = VehiclePreview(TAU, V, one_source=True)
    X = 100.0 - 1.548 * np.arange(10)  # 8.33 m of horizon: six units (9.29 m) ahead cover it
    np.testing.assert_array_equal(prev.sources(X), [-1, 0, 0, 0, 0, 0, 0, 1, 2, 3])
    prev, X, P, met = _ride_flexible(400, SPAN, one_source=True)
    assert np.all(prev.known_nodes[6:] == TAU.size) and np.all(prev.corrected_nodes[6:] == TAU.size)
    np.testing.assert_allclose(P[6:, :, 0] - P[6:, :1, 0], met[6:] - met[6:, :1], rtol=0,
                               atol=2 * INTERP)


def test_smoothed_reports_have_no_lag_in_position_and_less_noise_in_the_rates():
    # a moving average of the last M estimates reported at the mean of their positions: a linear
    # profile is stored exactly (centred: no lag), white estimation noise shrinks in the rates
    rng = np.random.default_rng(4)
    x_units = 100.0 - 1.548 * np.arange(8)

    def ride(smoothing, noise):
        prev = VehiclePreview(TAU, V, one_source=True, smoothing=smoothing)
        for k in range(300):
            X = x_units + V * DELTA * k
            P = prev.horizon(X, 1e-4 * X)
            prev.report(X, 1e-4 * X + noise * rng.standard_normal(X.size))
        return P

    P = ride(20, 0.0)
    # the reports lag 9.5 samples (1.6 m) behind: the seventh unit behind covers the horizon
    np.testing.assert_allclose(P[7:, :-1, 1], 1e-4 * V, rtol=1e-9)  # the rate of the ramp
    noisy, smooth = ride(1, 1e-5), ride(20, 1e-5)
    spread = [np.std(P[7:, :-1, 1] - 1e-4 * V) for P in (noisy, smooth)]
    assert spread[1] < spread[0] / 5  # sqrt(2) sigma / dt per interval, against about 1 / M of it


def test_span_correction_falls_back_to_the_plain_store_before_a_span_has_passed():
    prev, _, P, _ = _ride_flexible(100, SPAN)  # 17 m: no unit has a report one span back
    assert np.all(prev.corrected_nodes == 0)
    np.testing.assert_array_equal(P, _ride_flexible(100, None)[2])


def test_per_reporter_store_keeps_each_reporters_own_profile():
    store = ProfileStore(capacity=50.0, n_reporters=2)
    for k in range(60):
        X = np.array([20.0, 18.0]) + 0.2 * k
        store.report(X, np.array([1e-3, -1e-3]) * X)
    d, known = store.lookup(np.array([[25.0, 25.0]]), np.array([[0, 1]]))
    assert known.all()
    np.testing.assert_allclose(d, [[25e-3, -25e-3]], rtol=1e-12)
    with pytest.raises(ValueError, match="needs the reporter"):
        store.lookup(np.array([25.0]))


def test_vehicle_preview_knows_nothing_at_the_first_sample():
    prev, _, P = _ride_vehicle(1, 100.0 - 1.548 * np.arange(4))
    assert np.all(prev.known_nodes == 0) and np.all(P[..., 1] == 0.0)


def _bending():
    return GuidewayProfile(GirderBending(24.768, 1e-3), None)


def test_error_free_map_preview_is_the_true_guideway_ahead():
    prof = _bending()
    P = MapPreview(prof, TAU, V).step(np.array([37.0]), np.array([prof.d_gw(37.0)]))
    np.testing.assert_allclose(P[0, :, 0], prof.d_gw(37.0 + V * TAU), atol=1e-15)


def test_map_offset_cancels_in_the_horizon():
    prof = _bending()
    exact = MapPreview(GuidewayMap(prof), TAU, V).step(np.array([12.0]), np.array([3e-4]))
    shifted = MapPreview(GuidewayMap(prof, offset=2e-3), TAU, V).step(np.array([12.0]),
                                                                     np.array([3e-4]))
    np.testing.assert_allclose(shifted, exact, atol=1e-15)


def test_map_misalignment_reads_the_profile_that_far_ahead():
    prof = _bending()
    gmap = GuidewayMap(prof, misalignment=0.4)
    x = np.linspace(0, 50, 101)
    np.testing.assert_allclose(gmap.at_position(x), prof.d_gw(x + 0.4), atol=1e-15)


def test_map_noise_has_the_stated_spread_and_spacing_and_is_seeded():
    prof = GuidewayProfile(None, None)  # flat: the map is its error alone
    gmap = GuidewayMap(prof, noise_std=2e-5, noise_spacing=0.25, seed=3, x_range=(0.0, 5000.0))
    nodes = gmap.at_position(np.arange(0.0, 5000.0, 0.25))
    assert np.std(nodes) == pytest.approx(2e-5, rel=0.03)  # 20 000 samples: ~0.5 % sampling error
    assert abs(np.corrcoef(nodes[:-1], nodes[1:])[0, 1]) < 0.03  # independent per sample
    mid = gmap.at_position(np.arange(0.125, 100.0, 0.25))
    np.testing.assert_allclose(mid, 0.5 * (nodes[:400] + nodes[1:401]), atol=1e-18)
    again = GuidewayMap(prof, noise_std=2e-5, noise_spacing=0.25, seed=3, x_range=(0.0, 5000.0))
    np.testing.assert_array_equal(again.at_position(np.arange(0.0, 10.0, 0.1)),
                                  gmap.at_position(np.arange(0.0, 10.0, 0.1)))


def test_map_from_the_shipped_parameters():
    params = with_overrides(load_params(), {"scenario.duration": 1.0})
    prof = guideway_profile(params)
    gmap = guideway_map(prof, params.preview)
    assert gmap.misalignment == params.preview.map_misalignment > 0
    err = gmap.at_position(np.linspace(0, 150, 2000)) - prof.d_gw(np.linspace(0, 150, 2000) + 0.05)
    assert 0.5 * params.preview.map_noise_std < np.std(err) < 1.5 * params.preview.map_noise_std


def test_a_noisy_map_needs_a_finite_track():
    with pytest.raises(ValueError, match="finite track"):
        GuidewayMap(_bending(), noise_std=1e-5)


def _hat_shapes(x_units: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """Continuous piecewise-linear shapes on ``nodes`` (decreasing, like the vehicle's x)."""
    eye = np.eye(nodes.size)
    return np.stack([np.interp(-x_units, -nodes, eye[j]) for j in range(nodes.size)], axis=1)


def test_the_local_part_is_what_the_rigid_bodies_cannot_follow():
    """Increments that are a rigid-body motion of the bodies (a heave and a pitch here) have no
    local part; a bump under one unit is mostly local, and what is local is orthogonal to every
    shape (the bodies feel none of it, to the least-squares fit). Node 0 is zero (increments)."""
    x_units = 12.0 - 1.5 * np.arange(16)
    B = _hat_shapes(x_units, np.array([12.5, -12.5]))
    body = SharedBody(B)
    rigid = (1e-3 + 2e-5 * x_units)[:, None] * (TAU / TAU[-1])[None, :]
    np.testing.assert_allclose(body.local(rigid), 0.0, rtol=0, atol=1e-17)
    bump = np.zeros((16, TAU.size))
    bump[5] = 1e-4 * np.sin(np.pi * TAU / TAU[-1]) ** 2 + 3e-3  # an offset at node 0 cancels
    local = body.local(bump)
    np.testing.assert_array_equal(local[:, 0], 0.0)
    np.testing.assert_allclose(B.T @ local, 0.0, rtol=0, atol=1e-18)
    inc = bump[5] - bump[5, 0]
    # the unit keeps all but its leverage in the fit (two shapes over 16 units: about 1/8)
    leverage = (B @ np.linalg.pinv(B))[5, 5]
    np.testing.assert_allclose(local[5], (1.0 - leverage) * inc, rtol=1e-12, atol=0)
    assert 0.05 < leverage < 0.2
    # the others see the bump's fit with the opposite sign: the body rises under them
    assert np.all(np.sign(local[np.arange(16) != 5, 25]) <= 0) and local[0, 25] != 0.0


def test_only_units_with_a_whole_horizon_enter_the_fit_and_get_a_local_part():
    """Units whose horizon is not wholly known (held constant where unknown: the front units)
    do not pull the fit toward a flat guideway and keep the paper's model: a heave known by
    half the units is still a rigid motion; a failed unit's NaN stays its own."""
    x_units = 12.0 - 1.5 * np.arange(16)
    body = SharedBody(_hat_shapes(x_units, np.array([12.5, -12.5])))
    heave = np.tile(1e-4 * TAU / TAU[-1], (16, 1))
    n_known = np.where(np.arange(16) < 8, 20, TAU.size)  # the first 8 know 20 nodes of 51
    heave[:8, 20:] = heave[:8, 19:20]  # what the loop hands them: the last known value held
    local = body.local(heave, n_known)
    np.testing.assert_allclose(local[8:], 0.0, rtol=0, atol=1e-18)
    np.testing.assert_array_equal(local[:8], 0.0)  # not wholly known: the paper's model
    assert np.abs(body.local(heave)[8:]).max() > 1e-6  # the plain fit would have made it local
    heave[10] = np.nan
    out = body.local(heave, n_known)
    assert np.all(np.isnan(out[10])) and np.all(np.isfinite(np.delete(out, 10, axis=0)))
    with pytest.raises(ValueError, match="16 units"):
        body.local(heave[:8])


def test_a_unit_enters_the_fit_by_its_weight():
    """Weights of 1 are the plain fit, bit for bit; a weight of 0 leaves the unit out of the fit
    and its local part zero; in between, the unit's local part is its weight times its residual
    of the weighted fit, and the others' local parts lie between those without and with it."""
    x_units = 12.0 - 1.5 * np.arange(16)
    body = SharedBody(_hat_shapes(x_units, np.array([12.5, -12.5])))
    bump = np.zeros((16, TAU.size))
    bump[5] = 1e-4 * np.sin(np.pi * TAU / TAU[-1]) ** 2
    np.testing.assert_array_equal(body.local(bump, weights=np.ones(16)), body.local(bump))
    out = np.ones(16)
    out[5] = 0.0
    n_known = np.where(np.arange(16) == 5, 0, TAU.size)
    np.testing.assert_allclose(body.local(bump, weights=out), body.local(bump, n_known),
                               rtol=0, atol=1e-18)
    half = np.ones(16)
    half[5] = 0.5
    mid, full, none = (body.local(bump, weights=w) for w in (half, np.ones(16), out))
    r = np.sqrt(half)[:, None]
    B = body.shapes
    fit = B @ (np.linalg.pinv(r * B) @ (r * bump))
    np.testing.assert_allclose(mid[5], 0.5 * (bump[5] - fit[5]), rtol=1e-12, atol=1e-20)
    others = np.arange(16) != 5
    lo, hi = np.minimum(full, none)[others], np.maximum(full, none)[others]
    assert np.all((mid[others] >= lo - 1e-18) & (mid[others] <= hi + 1e-18))


def test_units_enter_the_bodies_fit_over_fit_entry_samples():
    """A unit's weight in the fit counts the samples in a row its horizon has been whole, over
    ``fit_entry``: it rises 1/20, 2/20, ... to 1 and falls to 0 when the horizon stops being
    whole. The local part of a unit that has just entered is a small share of the one it gets
    at weight 1, so no step of the whole local part reaches its controller in one sample."""
    x_units = 100.0 - 1.548 * np.arange(16)
    shapes = _hat_shapes(x_units - x_units.mean(), np.array([12.5, -12.5]))
    ramped = VehiclePreview(TAU, V, one_source=True, body_shapes=shapes, fit_entry=20)
    at_once = VehiclePreview(TAU, V, one_source=True, body_shapes=shapes)
    weights, first = [], None
    for k in range(200):
        X = x_units + V * DELTA * k
        P = ramped.step(X, _sine(X))
        P1 = at_once.step(X, _sine(X))
        weights.append(ramped.fit_weights.copy())
        if first is None and (ramped.fit_weights > 0).any():
            first = k, ramped.fit_weights > 0, P.copy(), P1.copy()
    w = np.array(weights)
    whole = at_once.known_nodes == TAU.size
    entered = np.argmax(w > 0, axis=0)
    for u in np.nonzero(whole)[0]:
        k0 = entered[u]
        np.testing.assert_allclose(w[k0:k0 + 20, u], np.arange(1, 21) / 20, rtol=1e-12)
        assert np.all(w[k0 + 20:, u] == 1.0)
    np.testing.assert_array_equal(w[-1, ~whole], 0.0)
    k, new, P, P1 = first
    small = np.abs(P[new, :, 2]).max()
    assert 0 < small < 0.1 * np.abs(P1[new, :, 2]).max()
    np.testing.assert_array_equal(P[..., :2], P1[..., :2])  # the plain horizon is the same
    with pytest.raises(ValueError, match="fit_entry"):
        VehiclePreview(TAU, V, body_shapes=shapes, fit_entry=0)


def test_vehicle_preview_with_body_shapes_adds_the_local_part_to_the_horizon():
    """The first two columns are the plain horizon for the units that know all of it, the
    paper's constant guideway for the others; the other two the local part of its increments
    (``SharedBody.local`` over the known nodes) as stage parameters."""
    x_units = 100.0 - 1.548 * np.arange(16)
    shapes = _hat_shapes(x_units - x_units.mean(), np.array([12.5, -12.5]))
    plain = VehiclePreview(TAU, V, one_source=True)
    shared = VehiclePreview(TAU, V, one_source=True, body_shapes=shapes)
    for k in range(200):
        X = x_units + V * DELTA * k
        P0 = plain.step(X, _sine(X))
        P = shared.step(X, _sine(X))
    assert (P0.shape, P.shape) == ((16, TAU.size, 2), (16, TAU.size, 4))
    whole = plain.known_nodes == TAU.size
    assert 0 < plain.known_nodes[~whole].max() and whole[-1]  # some units know a part only
    np.testing.assert_array_equal(P[whole, :, :2], P0[whole])
    # a unit that knows a part of its horizon previews none of it (its prefix would step)
    np.testing.assert_array_equal(P[~whole, :, 0], np.repeat(P0[~whole, :1, 0], TAU.size, 1))
    np.testing.assert_array_equal(P[~whole, :, 1], 0.0)
    np.testing.assert_array_equal(shared.known_nodes, np.where(whole, TAU.size, 0))
    local = SharedBody(shapes).local(P0[..., 0], shared.known_nodes)
    np.testing.assert_allclose(P[..., 2:], stage_parameters(local, TAU), rtol=0, atol=1e-15)
    assert np.max(np.abs(P[8:, :, 2])) > 1e-5  # the 3 m wave (0.1 mm) is local: 16 units span 25 m


def test_the_bodies_feel_the_fit_of_the_guideway_under_every_unit_now():
    """A rigid-body position of the bodies (heave and pitch) is felt whole; a bump under one unit
    is felt only by its leverage in the fit, and a position the shapes cannot take (orthogonal
    to them) not at all. A unit without an estimate leaves the fit and gets NaN."""
    x_units = 12.0 - 1.5 * np.arange(16)
    B = _hat_shapes(x_units, np.array([12.5, -12.5]))
    body = SharedBody(B)
    rigid = 1e-3 + 2e-5 * x_units
    np.testing.assert_allclose(body.felt(rigid), rigid, rtol=1e-12, atol=0)
    bump = np.zeros(16)
    bump[5] = 1e-4
    leverage = (B @ np.linalg.pinv(B))[5, 5]
    np.testing.assert_allclose(body.felt(bump)[5], leverage * 1e-4, rtol=1e-12)
    unseen = bump - B @ np.linalg.pinv(B) @ bump
    np.testing.assert_allclose(body.felt(unseen), 0.0, rtol=0, atol=1e-18)
    rigid[3] = np.nan
    out = body.felt(rigid)
    assert np.isnan(out[3])
    np.testing.assert_allclose(np.delete(out, 3), np.delete(rigid, 3), rtol=1e-12, atol=0)
    with pytest.raises(ValueError, match="16 units"):
        body.felt(rigid[:8])


def test_the_felt_part_that_has_arrived_becomes_a_gap_offset_that_fades():
    """``felt_mean``: the vehicle heaves onto a guideway 0.1 mm lower (a step every body feels):
    right after it every horizon carries a gap offset of about minus the step in its fifth
    column, the same at every node, which fades as the running means follow (a high-pass: after
    20 time constants nothing is left). A girder-passing heave (6.7 Hz, 0.1 mm) passes the
    high-pass nearly whole (two means of 100 samples: 1 - 1 / (1 + j w T)^2 = 1.03 there); a
    guideway the bodies cannot follow gives no offset."""
    x_units = 100.0 - 1.548 * np.arange(16)
    shapes = _hat_shapes(x_units - x_units.mean(), np.array([12.5, -12.5]))
    with pytest.raises(ValueError, match="body_shapes"):
        VehiclePreview(TAU, V, felt_mean=100)
    pv = VehiclePreview(TAU, V, one_source=True, body_shapes=shapes, felt_mean=100)
    offsets = []
    for k in range(4000):
        X = x_units + V * DELTA * k
        heave = np.full(16, 1e-4 if k >= 1000 else 0.0)
        P = pv.horizon(X, heave)
        offsets.append(P[:, :, 4].copy())
        pv.report(X, heave, guideway=heave)
    g = np.array(offsets)  # (samples, units, nodes)
    assert P.shape == (16, TAU.size, 5)
    np.testing.assert_array_equal(g, g[:, :, :1].repeat(TAU.size, axis=2))
    np.testing.assert_array_equal(g[:1001], 0.0)  # held level: nothing felt has arrived
    np.testing.assert_allclose(g[1001], -1e-4 * (1 - 1 / 100 ** 2), rtol=1e-9)  # the means: 1 %, 0.01 %
    assert np.abs(g[-1]).max() < 1e-7
    w = 2 * np.pi * V / 24.768
    pv.reset()
    unseen_shape = np.linalg.svd(shapes)[0][:, -1]  # orthogonal to every shape
    for k in range(2000):
        X = x_units + V * DELTA * k
        heave = np.full(16, 1e-4 * np.sin(w * k * DELTA))
        unseen = 1e-4 * np.sin(w * k * DELTA) * unseen_shape
        P = pv.horizon(X, heave + unseen)
        offsets[k] = P[:, 0, 4].copy()
        pv.report(X, heave, guideway=heave + unseen)
    amp = np.abs(np.array(offsets[1000:2000])).max(axis=0)
    np.testing.assert_allclose(amp, 1e-4 * abs(1 - 1 / (1 + 1j * w * 0.1) ** 2), rtol=0.02)


def test_a_preview_that_does_not_learn_keeps_the_papers_horizon_and_only_the_gap_offsets():
    """``learn = False``: the units ahead report into nothing, so every horizon holds the
    guideway constant and has no local part, while the gap offsets of the felt part act as
    with a learning preview (the units coordinated without a preview)."""
    x_units = 100.0 - 1.548 * np.arange(16)
    shapes = _hat_shapes(x_units - x_units.mean(), np.array([12.5, -12.5]))
    kw = dict(one_source=True, body_shapes=shapes, felt_mean=40)
    learning, blind = VehiclePreview(TAU, V, **kw), VehiclePreview(TAU, V, learn=False, **kw)
    for k in range(300):
        X = x_units + V * DELTA * k
        d = _sine(X) + 1e-4 * np.sin(2 * np.pi * 6.7 * k * DELTA)  # a wave and a heave
        P, Q = learning.horizon(X, d), blind.horizon(X, d)
        for pv in (learning, blind):
            pv.report(X, d, guideway=d)
    assert blind.known_nodes.max() == 0 and learning.known_nodes.max() == TAU.size
    np.testing.assert_array_equal(Q[..., 0], np.repeat(Q[:, :1, 0], TAU.size, axis=1))
    np.testing.assert_array_equal(Q[..., 1:4], 0.0)
    assert np.abs(Q[..., 4]).max() > 1e-5
    np.testing.assert_array_equal(Q[..., 4], P[..., 4])


def test_a_rate_store_can_take_off_the_estimates_slowly_wandering_mean():
    """Each unit's reported rate less its running mean (``rate_mean``): a constant bias of the
    units' rate estimates (2 mm/s, 0.1 mm over a 50 ms horizon) is gone from the horizon of the
    unit behind once the mean has settled, and the girder's rate, which has no mean, passes:
    (1 / (w T))^2 = 0.2 % of its 42 mm/s leaks at 6.7 Hz with T = 0.5 s, 5 um over 50 ms."""
    x_units = 100.0 - 1.548 * np.arange(8)
    plain = VehiclePreview(TAU, V, reports="rate", one_source=True)
    biased = VehiclePreview(TAU, V, reports="rate", one_source=True, rate_mean=500)
    for k in range(6000):
        X = x_units + V * DELTA * k
        P0 = plain.step(X, _sine(X), reported=_sine_rate(X))
        P = biased.step(X, _sine(X), reported=_sine_rate(X) + 2e-3)
    truth = _sine(X[7] + V * TAU)
    np.testing.assert_allclose(P[7, :, 0] - P[7, 0, 0], truth - truth[0], rtol=0, atol=1e-5)
    np.testing.assert_allclose(P[7, :, 0], P0[7, :, 0], rtol=0, atol=1e-5)
    with pytest.raises(ValueError, match="rate_mean"):
        VehiclePreview(TAU, V, reports="rate", rate_mean=-1)


def _record(x_start, n_samples, rate):
    """Every unit's rate record (n_samples, n) [m/s]: ``rate`` of the track positions it passed
    riding at V from ``x_start`` (n,), one per sample."""
    return rate(x_start[None, :] + V * DELTA * np.arange(n_samples)[:, None])


def test_a_ride_map_reads_each_units_own_record_at_its_track_positions():
    """Unit u's record of an earlier ride, taken at X_u(t) = x_u + V t, read back at any track
    position it passed: linear between samples 0.167 m apart ((k h)^2 / 8 of the 3 m wave's
    0.1 mm / (3 m / (2 pi V)) rate, 1.4 mm/s times 0.04 = 60 um/s), not known outside the
    record; a misalignment reads it that far ahead."""
    x_start = 100.0 - 1.548 * np.arange(4)
    scale = 1.0 + np.arange(4)  # each unit's own record: the rates differ by this factor
    rates = _record(x_start, 2000, lambda X: _sine_rate(X) * scale)
    ride = RideMap(x_start, rates, DELTA, V)
    pos = x_start[[2, 0], None] + 30.0 + V * TAU[None, :]
    got, known = ride.lookup(np.array([2, 0]), pos)
    assert known.all()
    np.testing.assert_allclose(got, _sine_rate(pos) * scale[[2, 0], None], rtol=0, atol=6e-5)
    _, known = ride.lookup(np.array([1, 1]), x_start[[1, 1], None] + np.array([[-0.1], [400.0]]))
    assert not known.any()  # before the record's start, after its end
    shifted = RideMap(x_start, rates, DELTA, V, misalignment=0.5)
    got, _ = shifted.lookup(np.array([2, 0]), pos)
    np.testing.assert_allclose(got, _sine_rate(pos + 0.5) * scale[[2, 0], None], rtol=0,
                               atol=6e-5)


def test_the_ride_maps_smoothing_has_no_lag_and_takes_off_a_wandering_mean():
    """A map is made after the ride, so it smooths without a lag: the centred mean over 21
    samples (3.5 m) keeps the 24.768 m wave's phase (its gain that of a 21-sample mean of a
    sine, 0.967), and the slow mean over 1001 samples taken twice takes off a rate offset of
    2 mm/s, which the girder wave's rate, with no mean, survives: each 1 s mean passes
    |sinc(6.73 Hz x 1 s)| = 3 % of it, the two in a row 0.1 % (0.2 % allowed)."""
    x_start = np.array([0.0])
    wave = lambda X: 1e-3 * np.cos(2 * np.pi * X / 24.768) * 2 * np.pi * V / 24.768  # noqa: E731
    rates = _record(x_start, 12000, lambda X: wave(X) + 2e-3)
    ride = RideMap(x_start, rates, DELTA, V, smoothing=20, slow_mean=1000)
    pos = np.linspace(800.0, 1200.0, 801)[None, :]
    got, known = ride.lookup(np.array([0]), pos)
    assert known.all()
    theta = 2 * np.pi * V * DELTA / 24.768  # the wave's phase per sample
    gain = np.sin(21 * theta / 2) / (21 * np.sin(theta / 2))  # a centred mean: no phase
    amplitude = np.abs(wave(pos[0])).max()
    np.testing.assert_allclose(got[0], gain * wave(pos[0]), rtol=0, atol=2e-3 * amplitude)
    raw = RideMap(x_start, rates, DELTA, V, smoothing=20)
    assert np.abs(raw.lookup(np.array([0]), pos)[0] - gain * wave(pos)).min() > 1.9e-3
    with pytest.raises(ValueError, match="shape"):
        RideMap(x_start, rates[:, :0], DELTA, V)


def test_the_front_units_read_the_ride_map_and_enter_the_bodies_fit_at_once():
    """With a ride map the ``map_units`` front-most units know their whole horizon from the
    first sample (none ahead of them ever could); their horizons integrate the map's rates, and
    they enter the shared bodies' fit. The units behind still read the units ahead (their plain
    horizon is the one without a map). Without a map, or with map_units = 0, nothing changes."""
    x_units = 100.0 - 1.548 * np.arange(16)
    shapes = _hat_shapes(x_units - x_units.mean(), np.array([12.5, -12.5]))
    rates = _record(x_units - 10.0, 3000, _sine_rate)  # the ride began 10 m back
    ride = RideMap(x_units - 10.0, rates, DELTA, V)
    kw = dict(reports="rate", one_source=True, body_shapes=shapes)
    mapped = VehiclePreview(TAU, V, ride_map=ride, map_units=6, **kw)
    plain = VehiclePreview(TAU, V, **kw)
    unused = VehiclePreview(TAU, V, ride_map=ride, map_units=0, **kw)
    for k in range(200):
        X = x_units + V * DELTA * k
        P = mapped.step(X, _sine(X), reported=_sine_rate(X))
        P0 = plain.step(X, _sine(X), reported=_sine_rate(X))
        P00 = unused.step(X, _sine(X), reported=_sine_rate(X))
        if k == 0:
            np.testing.assert_array_equal(mapped.known_nodes, np.where(np.arange(16) < 6, 51, 0))
            np.testing.assert_array_equal(mapped.map_readers(X), np.arange(16) < 6)
    np.testing.assert_array_equal(P00, P0)
    front = np.arange(16) < 6
    truth = _sine(X[front, None] + V * TAU) - _sine(X[front, None])
    assert np.abs(truth).max() > 1e-4
    np.testing.assert_allclose(P[front, :, 0] - P[front, :1, 0], truth, rtol=0, atol=1e-5)
    behind = mapped.known_nodes == 51
    assert behind.all() and (plain.known_nodes[front] == 0).all()
    np.testing.assert_array_equal(P[~front, :, :2], P0[~front, :, :2])
    assert np.abs(P[front, :, 2]).max() > 1e-6  # the front units have a local part now
    with pytest.raises(ValueError, match="positions"):
        VehiclePreview(TAU, V, reports="rate", ride_map=RideMap(x_units, rates, DELTA, V,
                                                                rates=False))


def _local_steps(prev_local, local):
    """Each unit's largest change of its local part from one sample to the next [m], the
    horizon's advance by one node taken out (n,)."""
    return np.abs((local[:, :-1] - local[:, :1]) - (prev_local[:, 1:] - prev_local[:, 1:2])
                  ).max(axis=1)


def test_the_map_readers_leave_the_fit_at_an_even_pace_and_stay_out():
    """Over the last map_exit samples of the recorded ride the local parts of the units behind
    move from the fit with the front units to the fit without them at an even pace: no sample
    moves them by more than twice the 1 / map_exit share of what leaving at once (map_exit = 1)
    moves them by in one sample. Past the map the readers read the store (unit 7 has 7 units,
    10.8 m, ahead) but stay out of the fit."""
    x_units = 100.0 - 1.548 * np.arange(16)
    shapes = _hat_shapes(x_units - x_units.mean(), np.array([12.5, -12.5]))
    n_rec = 400  # the recorded ride: 400 samples, 66.7 m
    rates = _record(x_units, n_rec, _sine_rate)
    last = n_rec - 1 - (TAU.size - 1)  # the last sample whose whole horizon the map covers
    steps = {}
    for exit_ in (1, 100):
        prev = VehiclePreview(TAU, V, reports="rate", one_source=True, body_shapes=shapes,
                              fit_entry=20, ride_map=RideMap(x_units, rates, DELTA, V),
                              map_units=8, map_exit=exit_)
        w, on, step, before = [], [], [], None
        for k in range(420):
            X = x_units + V * DELTA * k
            P = prev.step(X, _sine(X), reported=_sine_rate(X))
            if before is not None:
                step.append(_local_steps(before, P[:, :, 2])[8:].max())
            before = P[:, :, 2].copy()
            w.append(prev.fit_weights.copy())
            on.append(prev.on_map.copy())
        w, on, step = np.array(w), np.array(on), np.array([0.0] + step)
        steps[exit_] = step
        assert on[last, :8].all() and not on[last + 1:, :8].any() and not on[:, 8:].any()
        assert np.all(w[last + 1:, :8] == 0.0) and np.all(w[last + 1:, 8:] == 1.0)
        assert prev.known_nodes[7] == TAU.size and prev.known_nodes[0] == 0  # the store's
    at_once = steps[1][last - 100:last + 20].max()  # the whole move in one sample
    assert at_once > 1e-4  # [m]: the readers hold much of the front body's fit
    assert steps[100][last - 100:last + 20].max() < 2.0 * at_once / 100  # an even pace
    assert steps[100][200:last - 100].max() < 1e-12  # before it: the exact profile, no step
    with pytest.raises(ValueError, match="map_exit"):
        VehiclePreview(TAU, V, map_exit=0)
