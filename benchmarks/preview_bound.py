"""What a perfect preview would give the multibody study, against the vehicle preview and none.

    python benchmarks/preview_bound.py [--duration 2] [--preset C2M-RTI] [--workers 2]
        [--rides vehicle,replay] [--set KEY=VALUE ...]

Rides of the multibody study (48 units, flexible girders, 600 km/h), same preset and weights, on
the shipped parameters (the EKF estimates each unit's state and guideway):

* ``none`` (always first): the guideway held constant over the horizon (the paper);
* ``vehicle``: the guideway learnt from the units ahead (``controller.preview = "vehicle"``);
* ``vehicle+span``: the same with the span correction (``preview.vehicle_span_correction``);
* ``replay``: every unit's horizon is the guideway it will really meet, replayed from the
  ``none`` ride's record of its own d_gw (the girders deflect almost the same under either
  controller; the replay is anchored at the unit's current d_gw, so only the increments ahead are
  replayed). No vehicle can know this; it bounds what the vehicle preview could reach;
* any of them with ``:front``, ``:middle``, ``:rear`` or a ``+``-joined list (``vehicle:front+rear``):
  that preview on those sections' units only, the others on the constant guideway: which units'
  previews move which car body;
* ``vehicle*0.5`` (or any gain): the vehicle preview's increments ahead scaled by that gain.

Prints one JSON line per ride: gap RMSE per unit [mm] and car-body RMS acceleration per section
[m/s^2] after the first 0.5 s, the ratios to ``none``, and the vehicle preview's prediction error
(RMS over the settled ride of the horizon's d_gw against the d_gw the unit then met, at nodes 10,
25 and 50 [um], per unit, the store told what the units' controllers used: their estimates with
the default ``[estimation] method = "ekf"``) next to that of the constant guideway.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from maglev.config import load_params, with_overrides
from maglev.guideway.preview import VehiclePreview, stage_parameters
from maglev.sim.multibody.control import controller_bank
from maglev.sim.multibody.loop import run_multibody_loop
from maglev.studies.run import build_multibody_plant, preview_source
from maglev.studies.study import STUDIES
from maglev.vehicle.multibody.layout import body_shapes

SETTLE_S = 0.5


class Replay:
    """Each unit's horizon from a record of the guideway it met (``d_gw`` of shape (time, unit))."""

    def __init__(self, d_gw: np.ndarray, node_times: np.ndarray, delta: float) -> None:
        self.d = np.asarray(d_gw, float)
        self.tau = np.asarray(node_times, float)
        self.offsets = np.rint(self.tau / delta).astype(int)
        self.k = 0

    def reset(self) -> None:
        self.k = 0

    def horizon(self, X: np.ndarray, d_anchor: np.ndarray) -> np.ndarray:
        idx = np.minimum(self.k + self.offsets, self.d.shape[0] - 1)
        self.k += 1
        ahead = self.d[idx].T  # (n_units, N + 1)
        return stage_parameters(np.asarray(d_anchor)[:, None] + ahead - ahead[:, :1], self.tau)

    def report(self, X: np.ndarray, d_used: np.ndarray, guideway: np.ndarray | None = None
               ) -> None:
        """The replay learns nothing."""


class Masked:
    """A preview for some units only: the others get the paper's constant guideway."""

    def __init__(self, inner, units: np.ndarray) -> None:  # noqa: ANN001
        self.inner, self.units = inner, np.asarray(units)
        self.reports = getattr(inner, "reports", "position")  # what the loop tells it

    def reset(self) -> None:
        self.inner.reset()

    def horizon(self, X: np.ndarray, d_anchor: np.ndarray) -> np.ndarray:
        P = self.inner.horizon(X, d_anchor)
        off = np.setdiff1d(np.arange(P.shape[0]), self.units)
        P[off, :, 0] = np.asarray(d_anchor)[off, None]
        P[off, :, 1:4] = 0.0  # no rate and no local part of a shared body (the gap offset stays)
        return P

    def report(self, X: np.ndarray, d_used: np.ndarray, guideway: np.ndarray | None = None
               ) -> None:
        self.inner.report(X, d_used, guideway)


class Scaled:
    """A preview whose increments ahead are scaled by ``gain`` (0: the constant guideway)."""

    def __init__(self, inner, gain: float) -> None:  # noqa: ANN001
        self.inner, self.gain = inner, float(gain)
        self.reports = getattr(inner, "reports", "position")  # what the loop tells it

    def reset(self) -> None:
        self.inner.reset()

    def horizon(self, X: np.ndarray, d_anchor: np.ndarray) -> np.ndarray:
        P = self.inner.horizon(X, d_anchor)
        d0 = np.asarray(d_anchor)[:, None]
        P[:, :, 0] = d0 + self.gain * (P[:, :, 0] - d0)
        P[:, :, 1:4] *= self.gain  # the rate and a shared body's local part (increments too)
        return P

    def report(self, X: np.ndarray, d_used: np.ndarray, guideway: np.ndarray | None = None
               ) -> None:
        self.inner.report(X, d_used, guideway)


SECTION_UNITS = {"front": np.arange(0, 16), "middle": np.arange(16, 32),
                 "rear": np.arange(32, 48)}


def units_of(spec: str) -> np.ndarray:
    """Units of a ``+``-joined list of sections (``front+rear``)."""
    return np.concatenate([SECTION_UNITS[name] for name in spec.split("+")])


def ride(params, preset: str, preview, workers: int) -> dict:  # noqa: ANN001
    study = STUDIES["multibody"]
    plant = build_multibody_plant(params, study)
    bank = controller_bank(params, [preset] * plant.n_units, study.weights, n_workers=workers)
    try:
        if isinstance(preview, str) and preview.startswith("vehicle"):
            name, _, only = preview.partition(":")
            name, _, gain = name.partition("*")
            over = {"controller.preview": "vehicle",
                    "preview.vehicle_span_correction": name == "vehicle+span"}
            lay = plant.vehicle.layout
            x = lay.x_magnet
            preview = preview_source(with_overrides(params, over), bank.node_times, profile=None,
                                     flexible=True, n_units=plant.n_units,
                                     extent=float(x.max() - x.min()),
                                     body_shapes=body_shapes(lay, params.multibody.coupling))
            if gain:
                preview = Scaled(preview, float(gain))
            if only:
                preview = Masked(preview, units_of(only))
        elif preview == "none":
            preview = None
        elif callable(preview):
            preview = preview(bank.node_times)
        rec, outcome, _ = run_multibody_loop(plant, bank, params.scenario.duration,
                                             preview=preview)
    finally:
        bank.close()
    n = rec.n
    t = np.arange(n) * plant.delta
    keep = t >= SETTLE_S
    err = rec.unit["gap_error"][:n][keep]
    z2 = rec.section["z2ddot"][:n][keep]
    return {"outcome": outcome.reason, "gap_rmse_mm": np.sqrt(np.mean(err**2, axis=0)) * 1e3,
            "z2ddot_rms": np.sqrt(np.mean(z2**2, axis=0)), "d_gw": rec.unit["d_gw"][:n].copy(),
            "reported": np.where(np.isnan(rec.unit["est_d_gw"][:n]), rec.unit["d_gw"][:n],
                                 rec.unit["est_d_gw"][:n]).astype(float),
            "x": plant.vehicle.layout.x_magnet, "speed": plant.speed}


def prediction_error(d_gw: np.ndarray, x: np.ndarray, speed: float, tau: np.ndarray,
                     delta: float, reported: np.ndarray | None = None) -> dict:
    """RMS error [um] of the vehicle preview and of the constant guideway at nodes 10, 25, 50,
    replayed over a record ``d_gw`` (time, unit) of the true guideway, the store told
    ``reported`` (time, unit; the units' estimates, default the truth). The horizon is anchored
    at the true d_gw: the error is that of the increments ahead, which is what the controller
    uses (its model takes only the rates)."""
    prev = VehiclePreview(tau, speed)
    offs = np.rint(tau / delta).astype(int)
    reported = d_gw if reported is None else reported
    errs, const = [], []
    for k in range(d_gw.shape[0] - offs[-1]):
        X = x + speed * k * delta
        P = prev.horizon(X, d_gw[k])
        prev.report(X, reported[k])
        if k * delta < SETTLE_S:
            continue
        met = d_gw[k + offs].T
        errs.append(P[:, :, 0] - met)
        const.append(d_gw[k][:, None] - met)
    e, c = np.array(errs), np.array(const)
    return {f"node{j}": {"vehicle_um": (np.sqrt(np.mean(e[:, :, j] ** 2, axis=0)) * 1e6).round(1).tolist(),
                         "constant_um": (np.sqrt(np.mean(c[:, :, j] ** 2, axis=0)) * 1e6).round(1).tolist()}
            for j in (10, 25, 50)}


def _weights(params, q: str | None):  # noqa: ANN001, ANN202
    """``params`` with the ``multibody-study`` weights' Q replaced by ``q`` ("q1,q2,q3,q4,q5")."""
    if not q:
        return params
    Q = [float(v) for v in q.split(",")]
    w = params.controller.weights["multibody-study"]
    return with_overrides(params, {"controller.weights.multibody-study.Q": Q,
                                   "controller.weights.multibody-study.R": w.R})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--preset", default="C2M-RTI")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rides", default="vehicle,replay",
                    help="after none, comma-separated: vehicle, vehicle+span (the span "
                    "correction), replay, each optionally ':front+rear' etc. (the preview on "
                    "those sections' units only)")
    ap.add_argument("--q", default=None, help="Q of the multibody-study weights for every ride, "
                    "q1,q2,q3,q4,q5 (default the parameter set's)")
    ap.add_argument("--preview-q", default=None, help="Q for the rides after none only")
    ap.add_argument("--base-from", default=None, help="a JSON-lines output of this script whose "
                    "none ride (same duration, preset and --q) to compare with, instead of riding "
                    "it again (not with replay rides)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a parameter override for every ride (JSON value, else a string), e.g. "
                    "estimation.method=perfect; repeatable")
    a = ap.parse_args()
    over = {"scenario.duration": a.duration}
    for item in a.set:
        key, _, value = item.partition("=")
        try:
            over[key] = json.loads(value)
        except json.JSONDecodeError:
            over[key] = value
    params = _weights(with_overrides(load_params(), over), a.q)
    delta = params.controller.delta
    if a.base_from:
        row = next(r for r in map(json.loads, open(a.base_from)) if r["ride"] == "none")
        base = {"gap_rmse_mm": np.array(row["gap_rmse_mm"]),
                "z2ddot_rms": np.array(row["z2ddot_rms_sections"])}
    else:
        base = ride(params, a.preset, "none", a.workers)
        _print("none", base, base, a)
    params = _weights(params, a.preview_q)
    for name in a.rides.split(","):
        kind, _, only = name.partition(":")
        if kind == "replay":
            src = (lambda tau: Replay(base["d_gw"], tau, delta)) if not only else (
                lambda tau, only=only: Masked(Replay(base["d_gw"], tau, delta), units_of(only)))
            _print(name, ride(params, a.preset, src, a.workers), base, a)
        else:
            _print(name, ride(params, a.preset, name, a.workers), base, a)


def _print(name: str, r: dict, base: dict, a) -> None:  # noqa: ANN001
    """One JSON line: the ride's gap RMSE and car-body RMS, their ratios to ``base``; for the
    plain vehicle preview its prediction error replayed over ``base``."""
    row = {"ride": name, "preset": a.preset, "duration_s": a.duration, "outcome": r["outcome"],
           "gap_rmse_mm": r["gap_rmse_mm"].round(4).tolist(),
           "gap_rmse_ratio": (r["gap_rmse_mm"] / base["gap_rmse_mm"]).round(3).tolist(),
           "z2ddot_rms_sections": r["z2ddot_rms"].tolist(),
           "z2ddot_rms_ratio": (r["z2ddot_rms"] / base["z2ddot_rms"]).round(3).tolist()}
    row["q"], row["preview_q"] = a.q, None if name == "none" else a.preview_q
    if name == "vehicle" and a.preset.startswith("C2M") and "reported" in base:
        delta = 1e-3
        row["prediction_error"] = prediction_error(base["d_gw"], base["x"], base["speed"],
                                                   np.arange(51) * delta, delta, base["reported"])
    print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
