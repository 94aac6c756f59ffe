"""The detailed plant (vehicle + flexible girders + 48 magnets in one state): rest, equivalence of
the fused magnet evaluation, RK4 convergence at the chosen step."""

from __future__ import annotations

import numpy as np

from maglev.config import load_params
from maglev.magnet.factory import plant_magnet
from maglev.sim.multibody.plant import MultibodyPlant
from maglev.vehicle.multibody.model import multibody_vehicle

PARAMS = load_params()
VEHICLE = multibody_vehicle(PARAMS)
MAGNET = plant_magnet(PARAMS)


def _plant(n_sub: int = 10, flexible: bool = True) -> MultibodyPlant:
    return MultibodyPlant(VEHICLE, MAGNET, PARAMS, n_sub, flexible=flexible)


def _nominal_voltage(plant: MultibodyPlant, X: np.ndarray) -> np.ndarray:
    return MAGNET.R * plant.currents(X)  # steady coil: U = R I


def test_rest_on_a_rigid_guideway_stays_at_rest():
    plant = _plant(flexible=False)
    X = plant.initial_state()
    U = _nominal_voltage(plant, X)
    for k in range(50):
        X = plant.step(X, U, k * plant.delta)
    m = plant.measure(X, 50 * plant.delta)
    # the equilibrium is exact up to the bisection of the currents (~1e-12 relative): gaps stay
    # at s_nom to far below a micrometre, the body does not accelerate
    np.testing.assert_allclose(m["s"], PARAMS.vehicle.s_nom, atol=1e-9)
    assert np.abs(m.section_z2ddot).max() < 1e-6
    # each magnet carries (m1 + m2) g
    np.testing.assert_allclose(m["force"], VEHICLE.F_nom, rtol=1e-9)


def test_initial_state_on_flexible_girders_is_static():
    plant = _plant()
    X = plant.initial_state()
    m = plant.measure(X, 0.0)
    np.testing.assert_allclose(m["s"], PARAMS.vehicle.s_nom, atol=1e-12)
    # the girders sag under the vehicle (about 1 mm, 5 q L^4 / 384 EI for a full girder)
    assert 0.3e-3 < m["d_gw"].max() < 2e-3
    # forces, sag and vehicle in equilibrium: no acceleration anywhere (fixed point converged
    # to < 1e-6 of the load; 1e-4 m/s^2 is 1e-5 g)
    assert np.abs(m["z1ddot"]).max() < 1e-4 and np.abs(m.section_z2ddot).max() < 1e-4
    # redistribution: the sum of the forces is still the vehicle weight
    np.testing.assert_allclose(m["force"].sum(), VEHICLE.F_nom * VEHICLE.n_units, rtol=1e-9)


def test_fused_magnet_evaluation_equals_the_magnet_interface():
    plant = _plant()
    rng = np.random.default_rng(3)
    s = 0.010 + 1e-3 * rng.standard_normal(48)
    s_dot = 0.02 * rng.standard_normal(48)
    xm = 25.0 + rng.standard_normal((2, 48))
    U = 150.0 + 50.0 * rng.standard_normal(48)
    F1, d1 = plant._magnet_eddy_tables(s, s_dot, xm, U)
    F2, d2 = plant._magnet_generic(s, s_dot, xm, U)
    np.testing.assert_allclose(F1, F2, rtol=1e-13)
    np.testing.assert_allclose(d1, d2, rtol=1e-12)


def _ride(n_sub: int, samples: int = 8) -> np.ndarray:
    plant = _plant(n_sub)
    X = plant.initial_state()
    U = _nominal_voltage(plant, X) + 20.0 * np.sin(np.arange(48))  # uneven voltages
    gaps = []
    for k in range(samples):
        X = plant.step(X, U, k * plant.delta)
        gaps.append(plant.measure(X, (k + 1) * plant.delta)["s"])
    return np.array(gaps)


def test_rk4_at_the_plant_step_has_converged():
    """8 ms of a 600 km/h ride over flexible girders with held, uneven voltages (open loop, the
    gaps move by tens of micrometres). Reference: h = 12.5 us."""
    ref = _ride(80)
    err = {n: np.abs(_ride(n) - ref).max() for n in (2, 5, 10, 20)}
    moved = np.abs(ref - PARAMS.vehicle.s_nom).max()
    assert moved > 5e-6  # the test is not trivial
    # the chosen step (n_sub = 10, 0.1 ms) is accurate to far below a micrometre ...
    assert err[10] < 1e-9
    # ... and it falls with h (measured 2.1e-9, 1.7e-10, 6.9e-11, 2.4e-11 m for n_sub = 2, 5,
    # 10, 20: not RK4's clean 4th order, because the bilinear magnet tables have kinks at cell
    # edges and s' kinks where a magnet crosses a girder joint (docs/multibody.md); at these
    # error levels that is immaterial)
    assert err[2] > err[5] > err[10] > err[20] and err[2] / err[10] > 10.0



def _ride_over_a_window_move(measure_first: bool) -> tuple[np.ndarray, np.ndarray, int]:
    """An open-loop ride (held voltages) until 5 samples after the first girder-window move,
    measuring before every step as ``run_multibody_loop`` does, or never.

    Returns the final state, the gaps and d_gw measured after every step [m], shape
    (samples, 2, 48) (empty without measuring), and the sample at whose start the window moved.
    """
    plant = _plant()
    X = plant.initial_state()
    U = _nominal_voltage(plant, X)
    first, moved, k = plant.window.first, None, 0
    signals = []
    while moved is None or k < moved + 5:
        t = k * plant.delta
        if measure_first:
            plant.measure(X, t)
        X = plant.step(X, U, t)
        if moved is None and plant.window.first != first:
            moved = k
        k += 1
        if measure_first:
            m = plant.measure(X, k * plant.delta)
            signals.append((m["s"], m["d_gw"]))
    return X, np.array(signals), moved


def test_measuring_does_not_change_the_ride_across_a_girder_window_move():
    """``measure`` is a pure function of (X, t): a ride that measures before every step ends in
    the same state as one that never does, also when the girder window moves on meanwhile. (The
    window moving inside ``measure`` while the loop kept the old state shifted every girder's
    modal state by one span: the validation ride's gaps jumped by 1.2 mm and it lost levitation.)
    """
    X_a, _, moved_a = _ride_over_a_window_move(measure_first=False)
    X_b, sig_b, moved_b = _ride_over_a_window_move(measure_first=True)
    assert moved_a == moved_b and moved_a > 10  # the ride crossed a window move
    np.testing.assert_array_equal(X_b, X_a)
    # the guideway seen by the magnets is continuous across the move: its largest change in one
    # sample there is no larger than anywhere else in the ride
    d_gw = sig_b[:, 1]
    jump = np.abs(np.diff(d_gw, axis=0)).max(axis=1)
    at_move = jump[moved_b - 2:moved_b + 2].max()
    assert at_move <= 1.05 * jump[:moved_b - 2].max()


def test_units_see_every_signal_and_the_default_observer_gives_the_controller_inputs():
    from maglev.sim.multibody.control import MEAS_LABELS, STATE_LABELS
    from maglev.sim.multibody.loop import UnitIdentity, unit_measurements, unit_signals
    from maglev.sim.multibody.plant import UNIT_SIGNALS
    from maglev.sim.sensors import SENSOR_KEYS, Sensors
    from maglev.vehicle.two_mass import dz2_nominal

    plant = _plant()
    X = plant.initial_state()
    m = plant.measure(X, 0.0)
    I_nom = np.full(plant.n_units, 25.0)
    sensors = Sensors(PARAMS.sensors, plant.delta, plant.n_units, seed=1)
    signals = unit_signals(m, plant.s_nom, I_nom, plant.dz2_offset, sensors)
    assert set(UNIT_SIGNALS) | {"ds", "dz2", "dI", "deflection", *SENSOR_KEYS} <= set(signals)
    meas = UnitIdentity().observe(0.0, signals)
    assert meas.shape == (plant.n_units, len(MEAS_LABELS))
    perfect = unit_measurements(m, plant.s_nom, I_nom, plant.dz2_offset)[0]
    np.testing.assert_array_equal(meas[:, :len(STATE_LABELS)], perfect)
    # at the static equilibrium on a rigid, straight guideway the deflection reads the two-mass
    # value m2 g / c_k (on the girders the rigid body spans a sag that varies by ~0.6 mm)
    v = PARAMS.vehicle
    rigid = _plant(flexible=False)
    at_rest = unit_signals(rigid.measure(rigid.initial_state(), 0.0), rigid.s_nom, I_nom,
                           rigid.dz2_offset)
    np.testing.assert_allclose(at_rest["deflection"], dz2_nominal(v) - v.s_nom, rtol=1e-12)
    gap = PARAMS.sensors.gap
    assert np.abs(signals["meas_s"] - m["s"]).max() < abs(gap.bias) + 5 * gap.noise_std + gap.resolution


def test_body_points_above_the_magnets_move_in_the_span_of_the_body_shapes():
    """The car bodies are rigid and joined: the accelerations of the body points above all 48
    magnets (``P_body_unit``) are a combination of ``body_shapes``, the shapes a shared-body
    preview fits the guideway by, while the magnets' own accelerations are not."""
    from maglev.vehicle.multibody.layout import body_shapes

    plant = _plant(flexible=False)
    rng = np.random.default_rng(3)
    X = plant.initial_state()
    X = X + 1e-4 * rng.standard_normal(X.size) * (np.abs(X) + 1e-3)  # every coordinate kicked
    U = _nominal_voltage(plant, X) * (1.0 + 0.05 * rng.standard_normal(plant.n_units))
    for k in range(20):
        X = plant.step(X, U, k * plant.delta)
    m = plant.measure(X, 20 * plant.delta)
    B = body_shapes(plant.vehicle.layout, PARAMS.multibody.coupling)
    H = B @ np.linalg.pinv(B)
    a2, a1 = m["z2ddot"], m["z1ddot"]
    assert np.ptp(a2) > 1e-3  # the bodies accelerate, unevenly along the vehicle
    np.testing.assert_allclose(H @ a2, a2, rtol=0, atol=1e-9 * np.abs(a2).max())
    # and the check can fail: the magnets' accelerations are no body motion
    assert np.abs(H @ a1 - a1).max() > 0.1 * np.abs(a1).max()
