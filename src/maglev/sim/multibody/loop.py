"""The sampled-data loop of the detailed vehicle: one plant, 48 controllers, all at delta.

Per sample t_k: measure every unit (``MultibodyPlant.measure``) and read its sensors
(``maglev.sim.sensors``: gap, magnet acceleration, current, deflection, body acceleration; from
``plant.params.sensors``, seeded from ``scenario.noise_seed``), give each controller only its own
unit's signals (``unit_signals``), gather the 48 voltages, integrate the plant over the sample
with them held. With a guideway preview (``maglev.guideway.preview.VehiclePreview``)
every unit gets its horizon from what the units ahead reported up to the previous sample
(``bank.step(t, meas, p, P)``, P of shape (n_units, N + 1, 2), or 4 columns with a shared car
body's local part, 5 with its gap offsets), then reports at its track
position the guideway its controller used (its estimator's estimate, or, under perfect
measurement, the true d_gw of p), or, for a preview of rates, its guideway rate (``_reported``).
Time is accounted separately for the plant, the controllers (the bank's
call: solves plus, for a ``ProcessBank``, the pipe round trip) and the rest (measurement,
recording: Python overhead). A Ctrl-C, a lost gap or a non-finite state stops the run and keeps
what was recorded; the stop policy and ``StopReason`` are those of ``maglev.sim.loop``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from maglev.sim.loop import LoopOutcome, finished, levitation_lost, state_not_finite, stopped_by
from maglev.sim.multibody.control import ESTIMATE_LABELS, MEAS_LABELS, STAT_LABELS, STATE_LABELS
from maglev.sim.multibody.plant import UNIT_SIGNALS, Measurement, MultibodyPlant
from maglev.sim.multibody.results import MultibodyRecorder
from maglev.sim.sensors import SENSOR_KEYS, Sensors


@dataclass
class LoopTiming:
    """Wall time [s] by part: plant integration, controllers, everything else."""

    plant: float = 0.0
    controllers: float = 0.0
    other: float = 0.0
    per_sample: dict = field(default_factory=dict)

    def as_dict(self, samples: int) -> dict:
        """Totals [s] and per-sample means [ms] over ``samples`` samples (JSON-serialisable)."""
        total = self.plant + self.controllers + self.other
        per = 1e3 / max(samples, 1)
        return {"plant_s": self.plant, "controllers_s": self.controllers, "other_s": self.other,
                "total_s": total, "plant_ms_per_sample": self.plant * per,
                "controllers_ms_per_sample": self.controllers * per,
                "other_ms_per_sample": self.other * per}


def unit_signals(m: Measurement, s_nom: float, I_nom: np.ndarray, dz2_offset: np.ndarray,
                 sensors: Sensors | None = None) -> dict[str, np.ndarray]:
    """Every per-unit signal of the measurement, shape (n_units,) each, SI.

    The plant's ``UNIT_SIGNALS``; the deviations the controllers use: ``ds`` = s - s_nom,
    ``dI`` = I - I_nom and ``dz2`` (see ``unit_measurements``); the secondary-suspension deflection
    ``deflection`` = z2 - z1 - dz2_offset with z1 = s + d_gw (the body above the magnet relative to
    the magnet, zeroed like dz2 so that it reads the two-mass model's m2 g / c_k at the static
    equilibrium); with ``sensors`` also the sensed values ``meas_s``, ``meas_z1ddot``, ``meas_I``,
    ``meas_deflection``, ``meas_z2ddot`` (one reading: the sensors advance by one sample).

    Parameters
    ----------
    m : Measurement
    s_nom : float
        Nominal gap [m].
    I_nom : ndarray, shape (n_units,)
        The controllers' nominal currents [A].
    dz2_offset : ndarray, shape (n_units,)
        Calibration of the body-position sensors [m] (``MultibodyPlant.dz2_offset``).
    sensors : Sensors, optional
        The units' sensors (``n_units`` units); None: no sensed values.
    """
    out = {name: m[name] for name in UNIT_SIGNALS}
    dz2 = m["z2"] - m["d_gw"] - dz2_offset
    out.update(ds=m["s"] - s_nom, dz2=dz2, dI=m["I"] - I_nom, deflection=dz2 - m["s"])
    if sensors is not None:
        out.update(zip(SENSOR_KEYS, sensors.measure(out).T, strict=True))
    return out


class UnitIdentity:
    """Full state measurement of every unit: the columns ``labels`` of the unit signals.

    Parameters
    ----------
    labels : sequence of str
        Signal names, one column each (default ``MEAS_LABELS``, what the controller bank takes:
        the perfect state and the sensor readings).
    """

    def __init__(self, labels: tuple[str, ...] = MEAS_LABELS) -> None:
        self.labels = tuple(labels)

    def reset(self) -> None:
        """Nothing to forget."""

    def observe(self, t: float, measurement: dict[str, np.ndarray]) -> np.ndarray:
        """The units' controller inputs, shape (n_units, len(labels))."""
        return np.stack([measurement[name] for name in self.labels], axis=1)


def unit_measurements(m: Measurement, s_nom: float, I_nom: np.ndarray, dz2_offset: np.ndarray,
                      guideway_rate_known: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Each unit's controller input: [ds, dz2, z1dot, z2dot, dI] (n_units, 5), p (n_units, 2).

    dz2 = z2_i - d_gw_i - dz2_offset_i: the car body straight above magnet i relative to the
    guideway at that magnet, with the sensor zeroed so that it reads the two-mass model's nominal
    value at the static equilibrium (``MultibodyPlant.dz2_offset``, 0.07 mm: the stiff primary in
    series). z1dot, z2dot are the absolute vertical velocities of the magnet and of the body above
    it; p = [d_gw_i, 0] at the magnet: the paper's controller holds the guideway constant over the
    horizon, as in the two-mass loop (``closed_loop.py``; holding the true rate over the horizon
    lost levitation there). ``guideway_rate_known`` passes the true d_gw_dot_i instead.
    """
    meas = UnitIdentity(STATE_LABELS).observe(0.0, unit_signals(m, s_nom, I_nom, dz2_offset))
    rate = m["d_gw_dot"] if guideway_rate_known else np.zeros_like(m["d_gw"])
    p = np.stack([m["d_gw"], rate], axis=1)
    return meas, p


def _reported(preview, stats: np.ndarray, i_st: dict[str, int], m: Measurement,  # noqa: ANN001
              perfect: bool) -> np.ndarray:
    """What each unit tells a vehicle preview (n_units,): the guideway its controller used [m]
    (its estimator's estimate, or p), or with ``preview.reports == "rate"`` its guideway rate
    [m/s]: the estimator's, or under perfect measurement (``perfect``) the true one. A NaN (a
    filter that failed) is passed on: the store skips it, no truth stands in for an estimate."""
    if getattr(preview, "reports", "position") != "rate":
        return stats[:, i_st["guideway"]]
    return m["d_gw_dot"] if perfect else stats[:, i_st["est_d_gw_dot"]]


def run_multibody_loop(plant: MultibodyPlant, bank, duration: float, *,  # noqa: ANN001
                       recorder: MultibodyRecorder | None = None,
                       progress: Callable[[int, int, float], None] | None = None,
                       progress_every: int = 100, throw: bool = True, observer=None,  # noqa: ANN001
                       preview=None,  # noqa: ANN001
                       sensors: Sensors | None = None,
                       ) -> tuple[MultibodyRecorder, LoopOutcome, LoopTiming]:
    """Run the 48-unit closed loop for ``duration`` seconds from the plant's initial state.

    Parameters
    ----------
    plant : MultibodyPlant
    bank : LocalBank or ProcessBank
        The units' controllers (``step(t, meas, p) -> (U, stats)``, ``I_nom``).
    duration : float
        Simulated time [s].
    recorder : MultibodyRecorder, optional
    progress : callable, optional
        ``progress(k, n, wall_s)`` every ``progress_every`` samples; may raise KeyboardInterrupt.
    progress_every : int
        Samples between two ``progress`` calls.
    throw : bool
        Re-raise an exception other than Ctrl-C (default); with False the run ends with
        ``StopReason.ERROR`` and the exception in ``outcome.error``.
    observer : optional
        ``observe(t, signals) -> (n_units, len(MEAS_LABELS))``: the units' signals (``unit_signals``)
        -> the bank's controller inputs; default ``UnitIdentity`` (full state measurement and the
        sensor readings).
    preview : optional
        ``reset()``, ``horizon(X, d) -> (n_units, N + 1, 2, 4 or 5)`` and ``report(X, d_used,
        guideway=...)``
        (``VehiclePreview``): given the magnets' track positions ``X`` [m] and the d_gw of p, the
        stage-wise guideway of every unit; after the bank's step, the guideway each unit's
        controller used (``STAT_LABELS`` ``guideway``: the estimator's where one runs), or, for a
        preview with ``reports = "rate"``, each unit's guideway rate (``_reported``), and as
        ``guideway`` the guideway each controller used (for the gap offsets of
        ``VehiclePreview.felt_mean``). None: p
        held over the horizon. Its time counts as "other".
    sensors : Sensors, optional
        The units' sensors; default from ``plant.params.sensors`` seeded with
        ``plant.params.scenario.noise_seed``.

    Returns
    -------
    recorder, outcome, timing
    """
    delta = plant.delta
    n = int(round(duration / delta))
    rec = recorder or MultibodyRecorder(n, delta, plant.n_units, len(plant.vehicle.P_body_section))
    s_nom = plant.s_nom
    I_nom = np.asarray(bank.I_nom, dtype=float)
    X = plant.initial_state()
    observer = observer or UnitIdentity()
    observer.reset()
    if preview is not None:
        preview.reset()
    P = None
    if sensors is None:
        sensors = Sensors(plant.params.sensors, delta, plant.n_units,
                          plant.params.scenario.noise_seed)
    sensors.reset()
    timing = LoopTiming()
    i_st = {k: i for i, k in enumerate(STAT_LABELS)}
    perfect = plant.params.estimation.method == "perfect"
    start = time.perf_counter()
    outcome = None
    try:
        for k in range(n):
            t = k * delta
            t0 = time.perf_counter()
            m = plant.measure(X, t)
            signals = unit_signals(m, s_nom, I_nom, plant.dz2_offset, sensors)
            meas = observer.observe(t, signals)
            p = np.stack([m["d_gw"], np.zeros_like(m["d_gw"])], axis=1)
            if preview is not None:
                X_track = plant.track_positions(t)
                P = preview.horizon(X_track, p[:, 0])
            t1 = time.perf_counter()
            U, stats = bank.step(t, meas, p) if P is None else bank.step(t, meas, p, P)
            t2 = time.perf_counter()
            if preview is not None:
                preview.report(X_track, _reported(preview, stats, i_st, m, perfect),
                               guideway=stats[:, i_st["guideway"]])
            rec.append(gap=m["s"], gap_error=m["s"] - s_nom, z1ddot=m["z1ddot"], dz2=signals["dz2"],
                       current=m["I"], voltage=U, d_gw=m["d_gw"],
                       solve_time=stats[:, i_st["time_tot"]], wall_time=stats[:, i_st["wall"]],
                       solver_status=stats[:, i_st["status"]], sqp_iter=stats[:, i_st["sqp_iter"]],
                       fallback=stats[:, i_st["fallback"]], z2ddot=m.section_z2ddot,
                       z2=m.section_z2, **{k: stats[:, i_st[k]] for k in ESTIMATE_LABELS})
            t3 = time.perf_counter()
            X = plant.step(X, U, t)
            t4 = time.perf_counter()
            timing.plant += t4 - t3
            timing.controllers += t2 - t1
            timing.other += (t1 - t0) + (t3 - t2)
            outcome = state_not_finite(X, t + delta, rec.n) or levitation_lost(m["s"], t, rec.n)
            if outcome is not None:
                break
            if progress is not None and (k + 1) % progress_every == 0:
                progress(k + 1, n, time.perf_counter() - start)
    except (KeyboardInterrupt, Exception) as exc:  # noqa: BLE001 - the stop policy decides
        outcome = stopped_by(exc, rec.n, throw=throw)
    return rec, finished(outcome, rec.n, time.perf_counter() - start), timing
