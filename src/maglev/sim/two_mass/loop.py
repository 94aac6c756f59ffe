"""The sampled-data closed loop: plant step (fine) -- measurement -- controller at delta.

The plant starts at rest at its own equilibrium (gap s_nom, the current that holds its own load).
At each sample t_k = k delta the controller gets the plant's state in the controller model's
coordinates (the paper assumes full state measurement), returns a voltage, and the plant is
integrated over [t_k, t_k + delta) with that voltage held. Option: a one-sample computation delay
(the input computed at t_k is applied at t_{k+1}).

Sensors: every sample the unit's sensors (``maglev.sim.sensors``, ``LoopOptions.sensors``, seeded
from ``LoopOptions.seed``) read gap, magnet acceleration, current, suspension deflection and
car-body acceleration; the readings are in the measurement as ``meas_s``, ``meas_z1ddot``,
``meas_I``, ``meas_deflection``, ``meas_z2ddot`` beside the true signals. A controller (or an
observer) that reads the ``meas_*`` names gets the sensed values; the paper's perfect-state
controllers read ``ds``, ``dz2``, ``z1dot``, ``z2dot``, ``dI`` and see no sensor.

The controller's parameters are p = [d_gw, d_gw_dot]. By default the loop passes
p = [d_gw(t_k), 0]: the paper's controller assumes the guideway disturbance constant over the
horizon (d_gw_dot = 0 in the prediction) while the measured z1dot is the magnet's absolute
velocity. ``LoopOptions.guideway_rate_known = True`` passes the plant's true d_gw_dot(t_k) instead
(held over the horizon), a variant with a guideway-rate measurement.

With a guideway preview (``preview``: ``maglev.guideway.preview.MapPreview``, a stored map of the
line) the controller gets the guideway per shooting node instead: the loop hands the preview the
unit's track position x = v t and its guideway estimate d_gw(t_k) and passes the stage-wise
parameters it returns as ``controller.step(t, x, p, preview=P)``, P of shape (N + 1, 2).

Each sample the observer (``maglev.sim.loop.Observer``; default ``Identity``, full state
measurement) turns the plant's measurement, a mapping of every signal the plant exposes, into the
controller's state. Lost levitation and Ctrl-C stop the run and keep what it has; why it stopped is
a ``StopReason`` (``maglev.sim.loop``, the stop policy shared with the multibody loop).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from maglev.config import SensorsParams
from maglev.sim.loop import (
    Identity,
    LoopOutcome,
    Observer,
    finished,
    levitation_lost,
    state_not_finite,
    stopped_by,
)
from maglev.sim.results import Recorder
from maglev.sim.sensors import SENSOR_KEYS, Sensors
from maglev.sim.two_mass.plant import SIGNALS, TwoMassPlant


class Controller(Protocol):
    """What the loop needs of a controller (``preview`` only when the loop is given one)."""

    state_labels: tuple[str, ...]

    def step(self, t: float, x: np.ndarray, p: np.ndarray) -> float:
        """Voltage [V] for measured state ``x`` (controller coordinates) and p = [d_gw, d_gw_dot];
        with a preview, ``step(t, x, p, preview=P)``, P (N + 1, 2) the guideway per node."""

    @property
    def last_stats(self) -> dict:
        """``status``, ``sqp_iter``, ``time_tot`` [s], ``wall`` [s], ``fallback`` of the last step."""


class Preview(Protocol):
    """A guideway preview source (``maglev.guideway.preview``)."""

    def reset(self) -> None:
        """Forget the past (called before a run)."""

    def step(self, X: np.ndarray, d_est: np.ndarray) -> np.ndarray:
        """Stage parameters (n, N + 1, 2) for units at track positions ``X`` [m] (n,) with
        guideway estimates ``d_est`` [m] (n,)."""


class GuidewayInTime(Protocol):
    """A rigid guideway profile seen in time."""

    def at_time(self, t: np.ndarray, speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """d_gw [m], d_gw_dot [m/s], d_gw_ddot [m/s^2] at times ``t`` [s]."""


@dataclass
class LoopOptions:
    """Closed-loop options (all SI)."""

    duration: float
    speed: float
    s_nom: float
    I_nom: float
    """The controller's nominal current [A] (``dI`` = I - I_nom); the plant starts at its own
    equilibrium current (``TwoMassPlant.holding_current``), which differs under a load change."""
    computation_delay: bool = False
    seed: int = 0
    """Seed of the sensor noise (its own stream of it, ``maglev.sim.sensors``)."""
    guideway_rate_known: bool = False
    """Pass the true d_gw_dot(t_k) to the controller (default: 0, the paper's assumption)."""
    sensors: SensorsParams = field(default_factory=SensorsParams)
    """The unit's sensor models (``[sensors]``; default: the schema's defaults)."""


def measurement(plant: TwoMassPlant, X: np.ndarray, d_gw: float, d_gw_dot: float,
                options: LoopOptions, sensors: Sensors | None = None,
                ) -> tuple[np.ndarray, dict[str, float]]:
    """The plant's outputs ``y`` (``SIGNALS``) and the measurement the observer gets.

    The measurement holds every output (``s``, ``dz2``, ``z1ddot``, ``z2ddot``, ``I``, ``force``,
    ``z1dot``, ``z2dot``), the deviations ``ds`` = s - s_nom and ``dI`` = I - I_nom, the
    suspension deflection ``deflection`` = z2 - z1 (m2 g / c_k at rest), the guideway ``d_gw``,
    ``d_gw_dot`` and the plant's state (``z1``, ``z2``, electrical states ``xm0``, ...); with
    ``sensors`` also the sensed values ``meas_s``, ``meas_z1ddot``, ``meas_I``,
    ``meas_deflection``, ``meas_z2ddot`` (one reading: the sensors advance by one sample). SI
    units. Outputs do not depend on the voltage (the force follows the electrical state).

    Parameters
    ----------
    plant : TwoMassPlant
    X : numpy.ndarray, shape (nx,)
        Plant state.
    d_gw, d_gw_dot : float
        Guideway position [m] and rate [m/s] at the instant.
    options : LoopOptions
        ``s_nom``, ``I_nom`` of the deviations.
    sensors : Sensors, optional
        The unit's sensors (one unit); None: no sensed values.
    """
    y = plant.outputs(X, 0.0, d_gw, d_gw_dot)
    meas = {name: float(v) for name, v in zip(SIGNALS, y, strict=True)}
    meas.update(ds=meas["s"] - options.s_nom, dI=meas["I"] - options.I_nom, d_gw=d_gw,
                d_gw_dot=d_gw_dot, z1=float(X[0]), z2=float(X[2]), deflection=float(X[2] - X[0]))
    meas.update({f"xm{i}": float(v) for i, v in enumerate(X[4:])})
    if sensors is not None:
        meas.update(zip(SENSOR_KEYS, map(float, sensors.measure(meas)[0]), strict=True))
    return y, meas


def estimation_record(estimator, meas: Mapping[str, float],  # noqa: ANN001
                      sensors: SensorsParams) -> dict[str, float]:
    """An estimator's ``report`` against the true state, and its ``nees`` once more against the truth
    shifted by the sensors' constant offsets (``nees_offsets_removed``): the gap sensor's, which
    nothing can observe, and the current sensor's, which the filter does not estimate. The first is
    taken with the consider covariance (the offsets in it), the second with the filter's own: it
    says whether that covariance describes the errors the filter can know."""
    out = estimator.report(meas)
    shifted = dict(meas)
    shifted["ds"] = meas["ds"] + sensors.gap.bias
    shifted["dI"] = meas["dI"] + sensors.current.bias
    out["nees_offsets_removed"] = estimator.nees(shifted, consider=False)
    return out


def run_closed_loop(plant: TwoMassPlant, controller: Controller, guideway: GuidewayInTime,
                    options: LoopOptions, recorder: Recorder | None = None,
                    progress: Callable[[int, int, float], None] | None = None, *,
                    observer: Observer | None = None, throw: bool = True,
                    preview: Preview | None = None) -> tuple[Recorder, LoopOutcome]:
    """Run the loop for ``options.duration`` seconds.

    Parameters
    ----------
    plant : TwoMassPlant
    controller : Controller
    guideway : GuidewayInTime
        The rigid profile seen by the magnet.
    options : LoopOptions
    recorder : Recorder, optional
        Where samples go (created if not given).
    progress : callable, optional
        ``progress(k, n, wall_s)`` called every 100 samples.
    observer : Observer, optional
        Measurement -> controller state; default ``Identity(controller.state_labels)``.
    throw : bool
        Re-raise an exception other than Ctrl-C (default); with False the run ends with
        ``StopReason.ERROR`` and the exception in ``outcome.error``.
    preview : Preview, optional
        Guideway per shooting node for the controller (its horizon from track position v t_k on);
        None: the controller holds p over the horizon (the paper).

    Returns
    -------
    recorder : Recorder
    outcome : LoopOutcome
    """
    delta = plant.delta
    n = int(round(options.duration / delta))
    estimator = getattr(controller, "estimator", None)
    estimating = hasattr(estimator, "report")  # a state estimator's per-sample results
    rec = recorder or Recorder(n, delta, estimation=estimating)
    sensors = Sensors(options.sensors, delta, 1, options.seed)
    index = {name: i for i, name in enumerate(SIGNALS)}

    # guideway at every RK4 stage time of the run, and at the sample instants
    stage = plant.stage_times(0.0)
    t_all = (np.arange(n)[:, None] * delta + stage[None, :]).ravel()
    d_all, dd_all, _ = guideway.at_time(t_all, options.speed)
    d_all = d_all.reshape(n, -1)
    dd_all = dd_all.reshape(n, -1)

    observer = observer or Identity(controller.state_labels)
    observer.reset()
    if preview is not None:
        preview.reset()
    X = plant.equilibrium(options.s_nom, d_gw=float(d_all[0, 0]))  # the plant's own current
    U_prev: float | None = None
    start = time.perf_counter()
    outcome = None
    try:
        for k in range(n):
            t = k * delta
            d, dd = float(d_all[k, 0]), float(dd_all[k, 0])
            y, meas = measurement(plant, X, d, dd, options, sensors)
            x_meas = observer.observe(t, meas)
            p = np.array([d, dd if options.guideway_rate_known else 0.0])
            if preview is None:
                U_new = float(controller.step(t, x_meas, p))
            else:
                P = preview.step(np.array([options.speed * t]), np.array([d]))[0]
                U_new = float(controller.step(t, x_meas, p, preview=P))
            U = U_prev if (options.computation_delay and U_prev is not None) else U_new
            stats = controller.last_stats
            rec.append(
                gap=y[index["s"]], gap_error=y[index["s"]] - options.s_nom, dz2=y[index["dz2"]],
                z1ddot=y[index["z1ddot"]], z2ddot=y[index["z2ddot"]], current=y[index["I"]],
                voltage=U, d_gw=d, solve_time=stats.get("time_tot", np.nan),
                wall_time=stats.get("wall", np.nan), solver_status=stats.get("status", 0),
                sqp_iter=stats.get("sqp_iter", 0), fallback=int(bool(stats.get("fallback", False))),
                z1dot=meas["z1dot"], z2dot=meas["z2dot"], d_gw_dot=dd,
                **(estimation_record(estimator, meas, options.sensors) if estimating else {}),
            )
            X = plant.step(X, U, d_all[k], dd_all[k])
            U_prev = U_new
            outcome = (state_not_finite(X, t + delta, rec.n)
                       or levitation_lost(X[0] - d_all[k, -1], t + delta, rec.n))
            if outcome is not None:
                break
            if progress is not None and (k + 1) % 100 == 0:
                progress(k + 1, n, time.perf_counter() - start)
    except (KeyboardInterrupt, Exception) as exc:  # noqa: BLE001 - the stop policy decides
        outcome = stopped_by(exc, rec.n, throw=throw)
    return rec, finished(outcome, rec.n, time.perf_counter() - start)
