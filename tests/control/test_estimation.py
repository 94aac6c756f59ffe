"""The unit's extended Kalman filter: observability with the real sensors, convergence from a wrong
start, offset-free control of a load mismatch, and what a run records."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from maglev.config import load_params, with_overrides
from maglev.control.estimation import NEES_LABELS
from maglev.control.nmpc.builder import kalman_estimator
from maglev.control.nmpc.description import describe

PARAMS = with_overrides(load_params(), {"estimation.method": "ekf"})
FORMS = ("model", "accelerometer")
"""How the filter predicts the magnet's and the body's motion (``magnet_motion``, ``body_motion``)."""


def _form(form: str, params=PARAMS):  # noqa: ANN001, ANN202
    return with_overrides(params, {"estimation.magnet_motion": form,
                                   "estimation.body_motion": form})


def _estimator(name: str, params=PARAMS):  # noqa: ANN001, ANN202
    return kalman_estimator(describe(name, params).spec.model, params)


def _linearised(est):  # noqa: ANN001, ANN202
    """Discrete A (n, n), C (m, n) of the filter's model at the equilibrium, and the state scale."""
    A, _, C = est.ekf.aug.linearised()
    return A, C, np.sqrt(np.diag(est.ekf.P0))


def _pbh_margin(A: np.ndarray, C: np.ndarray, T: np.ndarray, R: np.ndarray) -> float:
    """Smallest singular value of [lambda I - A; C] over the eigenvalues of A, in scaled
    coordinates (states by their initial std T, outputs by their noise std): zero exactly when a
    mode is unobservable (Popov-Belevitch-Hautus)."""
    Az = A * T[None, :] / T[:, None]
    Cz = C * T[None, :] / np.sqrt(R)[:, None]
    n = A.shape[0]
    return min(np.linalg.svd(np.vstack([lam * np.eye(n) - Az, Cz]), compute_uv=False)[-1]
               for lam in np.linalg.eigvals(Az))


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("name", ["C1M", "C2M"])
def test_augmented_model_is_observable_with_the_units_sensors(name, form):
    est = _estimator(name, _form(form))
    A, C, T = _linearised(est)
    margin = _pbh_margin(A, C, T, est.ekf.R)
    # every mode, the common vertical drift of vehicle and guideway included, is seen; the margin
    # is small only because that drift is seen through the guideway's slow dynamics
    assert margin > 1e-6
    # and the test can fail: without the gap sensor the gap level is unobservable
    assert _pbh_margin(A, C[1:], T, est.ekf.R[1:]) < 1e-9


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("name", ["C1M", "C2M"])
def test_filter_converges_from_a_wrong_start(name, form):
    """A unit at rest at its equilibrium, the filter started 0.5 mm, 20 mm/s, 2 A and 1 kN off:
    after 3 s every state error is inside three of the filter's own standard deviations and the
    force error below 2 % of the load (the accelerometers, read as inputs too, reading rest)."""
    est = _estimator(name, _form(form))
    ekf, aug = est.ekf, est.ekf.aug
    h = ca.Function("h", [aug._xa, aug._U], [aug.h])
    truth = aug.nominal()
    y_true = np.asarray(h(truth, est.model.U_nom), float).ravel()
    start = truth.copy()
    i = aug.index
    start[i["ds"]] += 0.5e-3
    start[i["z1dot"]] += 0.02
    start[i["dI"]] += 2.0
    start[i["F_d"]] += 1000.0
    ekf.start(start)
    rng = np.random.default_rng(3)
    for _ in range(3000):
        ekf.update(y_true + np.sqrt(ekf.R) * rng.standard_normal(aug.m), est.model.U_nom)
    err = ekf.x - truth
    sd = np.sqrt(np.diag(ekf.P))
    assert np.all(np.abs(err) < 3.0 * sd + 1e-12), dict(zip(aug.labels, err / sd, strict=True))
    assert abs(err[i["F_d"]]) < 0.02 * PARAMS.vehicle.load


def test_an_accelerometer_read_as_input_drives_its_velocity():
    """With the accelerometers as inputs and every reading missing, one prediction from the
    equilibrium is kinematics: readings a0 at the sample's start and a1 at its end (linear in
    between) give the magnet and the body the velocity delta (a0 + a1) / 2 and the gap
    delta^2 (a0 / 3 + a1 / 6) (RK4 integrates this exactly); the velocities' process noise is the
    accelerometers' noise variance times delta. In the model form the same readings change
    nothing: they are no input there."""
    params = _form("accelerometer")
    est = _estimator("C2M", params)
    ekf, aug = est.ekf, est.ekf.aug
    assert aug.inputs == ("z1ddot", "z2ddot")
    d = aug.delta
    a0, a1 = np.array([0.4, -0.02]), np.array([1.0, 0.05])
    ekf.start(aug.nominal())
    ekf.update(np.full(aug.m, np.nan), est.model.U_nom, np.concatenate([a0, a1]))
    i = aug.index
    np.testing.assert_allclose(ekf.x[[i["z1dot"], i["z2dot"]]], d * (a0 + a1) / 2, rtol=1e-9)
    np.testing.assert_allclose(ekf.x[i["ds"]], d**2 * (a0[0] / 3 + a1[0] / 6), rtol=1e-6)
    s = params.sensors
    for name, sensor in (("z1dot", s.magnet_accelerometer), ("z2dot", s.body_accelerometer)):
        assert aug.q[i[name]] == pytest.approx((sensor.noise_std**2 + sensor.resolution**2 / 12) * d)
    assert _estimator("C1M", params).ekf.aug.inputs == ("z1ddot",)  # no body in its model
    model = _estimator("C2M", _form("model")).ekf
    model.start(model.aug.nominal())
    model.update(np.full(model.aug.m, np.nan), est.model.U_nom, np.zeros(0))
    np.testing.assert_allclose(model.x[model.aug.index["z1dot"]], 0.0, atol=1e-15)


def test_with_the_accelerometers_as_inputs_the_deflection_noise_barely_reaches_the_velocities():
    """The stationary filter's response from the deflection reading to its magnet and body
    velocity estimates at 30 Hz (in the band where C2M's feedback turns that sensor's noise
    into the car bodies' vibration). In the model form the velocities follow the position the
    deflection reads (the accelerometers see only the model's force balance, never its error);
    with them as inputs the response is 13 and 40 times smaller (asserted at 5x)."""
    def response(form: str) -> np.ndarray:
        ekf = _estimator("C2M", _form(form)).ekf
        aug = ekf.aug
        K, _ = ekf.stationary()
        A, _, H = aug.linearised()
        F = (np.eye(aug.n) - K @ H) @ A
        z = np.exp(2j * np.pi * 30.0 * aug.delta)
        r = np.linalg.solve(z * np.eye(aug.n) - F, z * K[:, aug.measured.index("deflection")])
        return np.abs(r[[aug.index["z1dot"], aug.index["z2dot"]]])

    model, inputs = response("model"), response("accelerometer")
    assert np.all(inputs < model / 5.0), (model, inputs)


def test_missing_measurements_leave_the_prediction_alone():
    est = _estimator("C2M")
    ekf, aug = est.ekf, est.ekf.aug
    x0 = aug.nominal()
    x0[aug.index["ds"]] = 2e-4
    ekf.start(x0)
    P0 = ekf.P.copy()
    phi, A, ends = aug.transition()
    f = ca.Function("pred", [aug._xa, aug._U, ends], [phi, A])
    x_pred, A = (np.asarray(v, float) for v in f(x0, est.model.U_nom, np.zeros(ends.numel())))
    ekf.update(np.full(aug.m, np.nan), est.model.U_nom)
    np.testing.assert_allclose(ekf.x, x_pred.ravel(), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(ekf.P, A @ P0 @ A.T + ekf.Qd, rtol=1e-9, atol=1e-20)


def _quiet(load_factor: float, offset_free: bool):  # noqa: ANN202
    """A 5 s ride on a guideway without bending or irregularity, the gap sensor without bias (a
    bias moves the true gap by design: nothing observes it)."""
    return with_overrides(PARAMS, {
        "scenario.duration": 5.0, "scenario.load_factor": load_factor,
        "guideway.irregularity": "none", "guideway.bending_amplitude": 0.0,
        "sensors.gap.bias": 0.0, "estimation.offset_free": offset_free})


@pytest.mark.acados
def test_a_constant_load_mismatch_leaves_no_steady_gap_error():
    from maglev.studies.run import run

    errors = {}
    for offset_free in (True, False):
        ds = run("two-mass", "C2M", _quiet(1.25, offset_free)).dataset
        late = ds["time"].values > 4.0  # the disturbance estimate settles within about 3 s
        errors[offset_free] = float(ds["gap_error"].values[late].mean())
        if offset_free:
            F_true = 0.25 * PARAMS.vehicle.m2 * PARAMS.vehicle.g
            # the estimated disturbance is the extra weight of the body (level-controlled springs),
            # 2 % high: the current sensor's 0.05 A bias, which the filter does not estimate
            assert float(ds["est_F_d"].values[-1]) == pytest.approx(F_true, rel=0.05)
            assert {f"est_{n}" for n in ("z1dot", "d_gw_dot", "F_d")} <= set(ds.data_vars)
    # 5 um: half the gap sensor's noise; without the target the nominal current reference
    # (weighted 1e3 times the gap) pulls the gap 1 mm away
    assert abs(errors[True]) < 5e-6
    assert abs(errors[False]) > 1e-4


def test_nees_is_taken_over_the_states_a_simulation_knows():
    est = _estimator("C2M")
    est.state(np.array([0.010, 0.0, est.model.I_nom, 0.2482, 0.0]), np.zeros(2))
    truth = {name: float(est.estimate[est.ekf.aug.index[name]]) for name in NEES_LABELS}
    rep = est.report(truth)
    assert rep["nees"] == pytest.approx(0.0, abs=1e-12)  # no error, no NEES
    truth["ds"] += 3.0 * np.sqrt(est.ekf.P_consider[0, 0])
    assert est.report(truth)["nees"] >= 9.0 - 1e-9  # at least the 3-sigma error's own share


def _at_rest_with_offset_sensors(params, samples: int = 3000):  # noqa: ANN001, ANN202
    """A unit at rest at its equilibrium read by sensors with the shipped offsets and noise: the
    estimator after ``samples`` samples, and its mean NEES against the truth over the last
    second with the consider covariance and with the filter's own. An accelerometer read as an
    input gets the same reading (offset, and the sensor's noise) in the prediction."""
    est = _estimator("C2M", params)
    ekf, aug = est.ekf, est.ekf.aug
    h = ca.Function("h", [aug._xa, aug._U], [aug.h])
    truth = aug.nominal()
    sensors = params.sensors.by_signal()[: aug.m]
    offset = np.array([sn.bias for sn in sensors])
    sensor_std = np.array([sn.noise_std for sn in sensors])
    y_true = np.asarray(h(truth, est.model.U_nom), float).ravel() + offset
    ekf.start(truth)
    rng = np.random.default_rng(5)
    true = {name: float(truth[aug.index[name]]) for name in est.nees_labels}
    nees = {True: [], False: []}
    inputs = [aug.measured.index(name) for name in aug.inputs]
    a_prev = y_true[inputs]
    for k in range(samples):
        # an accelerometer read as an input: its sensor's noise, the same in the prediction (at
        # rest the model's force balance is exact); every other reading: noise of its R
        sensor_noise = sensor_std * rng.standard_normal(aug.m)
        y = y_true + np.where(np.isin(np.arange(aug.m), inputs), sensor_noise,
                              np.sqrt(ekf.R) * rng.standard_normal(aug.m))
        a = y[inputs]
        ekf.update(y, est.model.U_nom, np.concatenate([a_prev, a]))
        a_prev = a
        if k >= samples - 1000:
            for consider in nees:
                nees[consider].append(est.nees(true, consider=consider))
    return est, {c: float(np.mean(v)) for c, v in nees.items()}


def test_the_consider_covariance_carries_the_sensor_offsets_the_filter_ignores():
    """At rest on offset sensors (gap 10 um, current 0.05 A) the NEES against the truth with the
    filter's own covariance is above the chi-square 95 % band; with the consider covariance,
    which carries the offsets it ignores, it is inside. The estimate is the same either way."""
    from scipy.stats import chi2

    est, nees = _at_rest_with_offset_sensors(PARAMS)
    dof = len(est.nees_labels)
    lo, hi = chi2.ppf(0.025, dof), chi2.ppf(0.975, dof)
    assert lo < nees[True] < hi
    assert nees[False] > hi
    # the offsets' own block is their prior (they are never estimated), and the estimated states
    # know they are correlated with them (the gap's error, truth - estimate, is -bs)
    n = est.ekf.aug.n
    Pc = est.ekf.P_consider
    np.testing.assert_allclose(np.diag(Pc)[n:], [PARAMS.estimation.gap_offset_std**2,
                                                 PARAMS.estimation.current_offset_std**2])
    assert -Pc[est.ekf.aug.index["ds"], n] > 0.5 * PARAMS.estimation.gap_offset_std**2
    blind = with_overrides(PARAMS, {"estimation.gap_offset_std": 0.0,
                                    "estimation.current_offset_std": 0.0})
    est0, _ = _at_rest_with_offset_sensors(blind)
    np.testing.assert_array_equal(est0.ekf.x, est.ekf.x)
    np.testing.assert_array_equal(est0.ekf.P, est.ekf.P)


def test_the_gap_integral_lowers_the_target_force_for_a_gap_below_s_nom():
    """A gap held 0.05 mm low (ds < 0) for T_i moves the targets' force by about the magnet's
    force slope times 0.05 mm, downwards (less current, a larger gap), and no further than its
    bound."""
    from maglev.control.estimation import GapIntegral

    load, s_nom = PARAMS.vehicle.load, PARAMS.vehicle.s_nom
    gi = GapIntegral(load, s_nom, time_constant=2.0, delta=1e-3, limit=0.025 * load)
    for _ in range(2000):
        F = gi(-5e-5)
    assert F == pytest.approx(-2.0 * load / s_nom * 5e-5, rel=1e-9)
    for _ in range(20000):
        F = gi(-5e-5)
    assert F == -0.025 * load
    gi.reset()
    assert gi(0.0) == 0.0


def test_each_accelerometer_carries_its_own_model_error():
    """The magnet's and the car body's acceleration each add their own model error to their
    sensor's noise; the other sensors keep theirs, and C1M's filter, which reads no body
    accelerometer, does not depend on the body's."""
    e = PARAMS.estimation
    s = PARAMS.sensors
    R = _estimator("C2M").ekf.R
    noise = np.array([sn.noise_std**2 + sn.resolution**2 / 12.0 for sn in s.by_signal()])
    model = {"z1ddot": e.acceleration_model_std, "z2ddot": e.body_acceleration_model_std}
    assert e.body_acceleration_model_std != e.acceleration_model_std  # the test can tell them apart
    for i, name in enumerate(s.SIGNALS):
        np.testing.assert_allclose(R[i], noise[i] + model.get(name, 0.0) ** 2, rtol=1e-12)
    other = with_overrides(PARAMS, {"estimation.body_acceleration_model_std": 1.0})
    np.testing.assert_array_equal(_estimator("C1M", other).ekf.R, _estimator("C1M").ekf.R)
    assert _estimator("C2M", other).ekf.R[4] > R[4]


def test_trusting_the_body_accelerometer_more_pins_its_bias():
    """At rest, 3 s of noisy readings: with the body accelerometer's model error 0.03 instead of
    0.3 m/s^2 the filter tells the sensor's bias from the body's motion. Over the last 2 s the
    bias estimate's error (its wander, what C2M's body feedback acts on at low frequency) is
    3.6 times smaller (seed 11: 1.1 against 3.9 mm/s^2; asserted at 2x), its own std smaller,
    and the gap and the magnet's velocity as before (within 5 %). The model form, where that
    reading is the body's only acceleration information beside the model."""
    def settled(body_std: float) -> tuple[np.ndarray, np.ndarray]:
        params = with_overrides(_form("model"),
                                {"estimation.body_acceleration_model_std": body_std})
        est = _estimator("C2M", params)
        ekf, aug = est.ekf, est.ekf.aug
        h = ca.Function("h", [aug._xa, aug._U], [aug.h])
        truth = aug.nominal()
        y_true = np.asarray(h(truth, est.model.U_nom), float).ravel()
        ekf.start(truth)
        rng = np.random.default_rng(11)
        err = []
        for k in range(3000):
            ekf.update(y_true + np.sqrt(ekf.R) * rng.standard_normal(aug.m), est.model.U_nom)
            if k >= 1000:
                err.append(ekf.x - truth)
        rows = [aug.index[n] for n in ("b2", "ds", "z1dot")]
        return np.std(err, axis=0)[rows], np.sqrt(np.diag(ekf.P))[rows]

    (err_t, sd_t), (err_l, sd_l) = settled(0.03), settled(0.3)
    assert err_t[0] < 0.5 * err_l[0]
    assert sd_t[0] < 0.9 * sd_l[0]
    np.testing.assert_allclose(err_t[1:], err_l[1:], rtol=0.05)
