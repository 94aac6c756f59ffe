"""``build``: a finished ``ControllerDescription`` -> a ready NMPC controller (solver from the cache);
``build_controller(name, params)`` = ``build(describe(name, params))``."""

from __future__ import annotations

import numpy as np

from maglev.config import ParameterSet, load_params
from maglev.control.acados_env import build_solver
from maglev.control.baseline import LqrBaseline
from maglev.control.estimation import (
    AugmentedModel,
    ExtendedKalmanFilter,
    FilterTuning,
    GapIntegral,
    KalmanEstimator,
    OffsetFreeTarget,
)
from maglev.control.nmpc.controller import NmpcController
from maglev.control.nmpc.description import ControllerDescription, describe, weight_set
from maglev.control.nmpc.ocp import OcpSpec, build_acados_ocp
from maglev.control.nmpc.rti import RtiController
from maglev.control.observer import baseline_labels
from maglev.magnet.base import MagnetModel
from maglev.magnet.factory import controller_magnet
from maglev.vehicle import ControlModel, single_mass_model


def state_box(model: ControlModel, magnet: MagnetModel, s_nom: float) -> tuple[np.ndarray, np.ndarray]:
    """Validity box of the control model's state: the magnet's ``validity_box`` (its tables' or
    clamping range) when it has one, else gap in [0.1, 3] s_nom and current in [0, 4] I_nom;
    other states unbounded. Returns (lower, upper), shape (nx,) each."""
    box = magnet.validity_box
    s_rng, i_rng = box if box is not None else ((0.1 * s_nom, 3.0 * s_nom), (0.0, 4.0 * model.I_nom))
    lo = np.full(model.nx, -np.inf)
    hi = np.full(model.nx, np.inf)
    i_s = model.x_labels.index("ds")
    lo[i_s], hi[i_s] = s_rng[0] - s_nom, s_rng[1] - s_nom
    if "dI" in model.x_labels:
        i_I = model.x_labels.index("dI")
        lo[i_I], hi[i_I] = i_rng[0] - model.I_nom, i_rng[1] - model.I_nom
    return lo, hi


def build_estimator(model: ControlModel, params: ParameterSet):  # noqa: ANN201
    """What turns the loop's measurement into the model's state, by ``[estimation] method``:

    - ``ekf``: a ``KalmanEstimator`` (extended Kalman filter on the model augmented with the
      guideway, the disturbance force and the accelerometer biases) reading the sensors;
    - ``perfect``: the true states, with the unmeasured eddy-current state reconstructed by an
      ``EddyObserver`` (``ControllerState``), or None when every state of the model is measured.
    """
    from maglev.control.observer import ControllerState, EddyObserver

    if params.estimation.method == "ekf":
        return kalman_estimator(model, params)
    el = model.info.get("electrical")
    if el is None or el.state_labels == ("dI",):
        return None
    full = el.unreduced() if hasattr(el, "unreduced") else el
    observer = EddyObserver(full, params.vehicle.s_nom, model.I_nom, params.controller.delta,
                            pole=params.controller.observer_pole)
    return ControllerState(model, observer, delay_samples=int(params.scenario.computation_delay))


def filter_tuning(params: ParameterSet, single_mass: bool) -> FilterTuning:
    """The EKF's process-noise model from ``[estimation]`` (the single-mass force density for a
    single-mass model). An accelerometer read as an input (``magnet_motion``, ``body_motion`` =
    "accelerometer") puts its own noise on its velocity: the reading's variance (noise and
    quantisation) times the sampling period."""
    e, sensors, delta = params.estimation, params.sensors, params.controller.delta

    def input_psd(motion: str, sensor) -> float | None:  # noqa: ANN001
        return sensor.reading_variance * delta if motion == "accelerometer" else None

    return FilterTuning(
        guideway_accel_psd=e.guideway_accel_psd, guideway_frequency=e.guideway_frequency,
        guideway_damping=e.guideway_damping,
        force_psd=e.force_psd_single_mass if single_mass else e.force_psd, bias_psd=e.bias_psd,
        deflection_bias_psd=e.deflection_bias_psd,
        velocity_psd=e.velocity_psd, current_psd=e.current_psd,
        magnet_acceleration_psd=input_psd(e.magnet_motion, sensors.magnet_accelerometer),
        body_acceleration_psd=input_psd(e.body_motion, sensors.body_accelerometer))


def kalman_estimator(model: ControlModel, params: ParameterSet) -> KalmanEstimator:
    """The ``KalmanEstimator`` of ``model`` on the sensors of ``params``.

    Measurement noise: each sensor's noise variance plus its quantisation's, resolution^2 / 12;
    the accelerometers' also the model's own acceleration error (``acceleration_model_std`` for
    the magnet's, ``body_acceleration_model_std`` for the car body's).
    Initial uncertainty: the gap to 3x its sensor's noise, the electrical states 0.5 A (2 % of
    I_nom) and alike, the rest at the scale of a ride (velocities 0.05 m/s, body position,
    guideway 1 mm and 0.05 m/s, force 10 % of the load, accelerometer biases 0.1 m/s^2,
    deflection bias 1 mm). The consider covariance carries the gap and current sensors'
    offsets at ``gap_offset_std``, ``current_offset_std``.
    """
    aug = AugmentedModel(model, filter_tuning(params, "dz2" not in model.x_labels),
                         params.controller.delta)
    sensors = params.sensors.by_signal()[: aug.m]
    R = np.array([sn.reading_variance for sn in sensors])
    model_std = {"z1ddot": params.estimation.acceleration_model_std,
                 "z2ddot": params.estimation.body_acceleration_model_std}
    for i, name in enumerate(aug.measured):
        R[i] += model_std.get(name, 0.0) ** 2
    scale = {"ds": 3.0 * np.sqrt(R[0]), "dz2": 1e-3, "z1dot": 0.05, "z2dot": 0.05,
             "d_gw": 1e-3, "d_gw_dot": 0.05, "F_d": 0.1 * params.vehicle.load, "b1": 0.1,
             "b2": 0.1, "b3": 1e-3}
    P0 = np.array([scale.get(name, 0.0) for name in aug.labels])
    P0[aug.n_mech:model.nx] = 0.5 * aug.electrical_scale()  # 0.5 A (2 % of I_nom) and alike
    ekf = ExtendedKalmanFilter(aug, R, P0, consider_std=[params.estimation.gap_offset_std,
                                                         params.estimation.current_offset_std])
    e, v = params.estimation, params.vehicle
    target = OffsetFreeTarget(model, v.load, v.s_nom) if e.offset_free else None
    # the integral's bound: 2.5 % of the load, 0.1 mm of gap at the magnet's force slope
    integral = (GapIntegral(v.load, v.s_nom, e.gap_integral_time, params.controller.delta,
                            0.025 * v.load)
                if e.offset_free and e.gap_integral_time > 0.0 else None)
    return KalmanEstimator(model, ekf, target=target, rate_in_horizon=e.guideway_rate_in_horizon,
                           delay_samples=int(params.scenario.computation_delay),
                           integral=integral)


def build_spec(name: str = "C2M", params: ParameterSet | None = None, *,
               weights: str | tuple = "two-mass-study") -> OcpSpec:
    """The ``OcpSpec`` of preset ``name`` (``describe(name, params, weights=weights).spec``)."""
    return describe(name, params, weights=weights).spec


def build_baseline(params: ParameterSet | None = None, *, weights: str | tuple = "two-mass-study",
                   magnet: MagnetModel | None = None, state_labels: tuple[str, ...] | None = None
                   ) -> LqrBaseline:
    """The LQR baseline (C1M's weights, linearised single-mass model) for states ``state_labels``."""
    params = load_params() if params is None else params
    magnet = controller_magnet(params) if magnet is None else magnet
    sm = single_mass_model(params.vehicle, magnet)  # the paper's one-state form: LQR on [ds, s', dI]
    Q, R, _ = weight_set(params, weights)
    c = params.controller
    return LqrBaseline(sm, Q, R, c.delta, (c.U_min, c.U_max), state_labels=state_labels)


def build(desc: ControllerDescription, *, cache_dir: str | None = None,
          verbose: bool = False) -> NmpcController:
    """Build (or load from the cache) the controller of a finished description.

    Parameters
    ----------
    desc : ControllerDescription
        From ``describe``, edited as needed (``desc.edit(nlp_tol=...)``).
    cache_dir : str, optional
        Code-generation cache root (default ``cache_root("acados")`` of ``maglev._util.cache``).
    verbose : bool
        Show code generation and compiler output.
    """
    spec, params = desc.spec, desc.params
    ocp = build_acados_ocp(spec)
    solver, info = build_solver(ocp, prefix=desc.name.lower().replace("-", "_"),
                                cache_dir=cache_dir, verbose=verbose)
    estimator = build_estimator(spec.model, params)
    labels = spec.model.x_labels if estimator is None else baseline_labels(spec.model)
    baseline = build_baseline(params, weights=(desc.Q, desc.R), magnet=desc.magnet,
                              state_labels=labels)
    cls = RtiController if spec.solver_options.get("nlp_solver_type") == "SQP_RTI" else NmpcController
    return cls(
        desc.name, spec, solver, baseline, delta=params.controller.delta,
        fallback_after=desc.fallback_after,
        state_box=state_box(spec.model, desc.magnet, params.vehicle.s_nom),
        compile_seconds=info.seconds if info.compiled else 0.0, build_info=info,
        estimator=estimator, body_reference=params.preview.body_reference,
        gap_reference=params.preview.vehicle_gap_reference,
    )


def build_controller(name: str = "C2M", params: ParameterSet | None = None, *,
                     weights: str | tuple = "two-mass-study", cache_dir: str | None = None,
                     verbose: bool = False) -> NmpcController:
    """Build (or load from the cache) the NMPC controller of preset ``name``:
    ``build(describe(name, params, weights=weights))``. To change anything else (tolerances,
    solver options, the magnet, the failure policy), edit the description and ``build`` it.

    Parameters
    ----------
    name : {"C1M", "C2M", "C2ML", "C2ML-NU", "C1M-RTI", "C2M-RTI", "C2ML-NU-RTI"}
        Preset (model, horizon, grid, SQP or SQP_RTI); see ``presets.py``.
    params : ParameterSet, optional
        Parameter set; default the shipped transrapid-like set.
    weights : str or (Q, R)
        Name of a ``[controller.weights]`` preset or explicit (Q, R) (see ``describe``).
    cache_dir : str, optional
        Code-generation cache root.
    verbose : bool
        Show code generation and compiler output.
    """
    return build(describe(name, params, weights=weights), cache_dir=cache_dir, verbose=verbose)
