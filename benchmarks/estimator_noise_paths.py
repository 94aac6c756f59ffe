"""The voltage each sensor's noise makes through one unit's filter and controller, per band.

    python benchmarks/estimator_noise_paths.py [--params FILE] [--controller C2M]
        [--weights multibody-study] [--json FILE]

A linear analysis at the equilibrium, for both forms of the filter (``[estimation]
magnet_motion`` and ``body_motion`` both "model": the accelerometers measure the control model's
force balance; both "accelerometer": they are also the prediction's inputs):

* the filter: its stationary gain K (``ExtendedKalmanFilter.stationary``) and its sample map
  A, G, H (``AugmentedModel.linearised``). The estimation error obeys
  e_k = F e_{k-1} + ... - K v_k with F = (I - K H) A whatever the controller does (separation),
  so reading j's white noise v_j reaches the estimate as (zI - F)^-1 z K e_j; an accelerometer
  read as an input too adds, coherently (the same noise), (zI - F)^-1 (I - K H) (z G_end +
  G_start);
* the controller: its linear feedback du0/dx0 and du0/dd_gw, by finite differences of converged
  SQP solves at the equilibrium (the preset's full-SQP form, e.g. C2M for C2M-RTI).

Each sensor's noise is its own std and resolution (``[sensors]``, white at the sampling rate),
not the filter's R (which adds the model's acceleration error). The table gives the RMS voltage
[V] per band and sensor, and, for the largest, through which estimate. The closed loop shapes
every path alike (the plant's sensitivity), so the table ranks the paths and compares the forms;
the vehicle's vibration needs a ride (``benchmarks/sensor_noise_paths.py``).
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import numpy as np

from maglev.config import ParameterSet, load_params, with_overrides
from maglev.control import build_controller
from maglev.control.nmpc.builder import kalman_estimator

BANDS_HZ = ((0.0, 5.0), (5.0, 14.5), (14.5, 30.0), (30.0, 60.0), (60.0, 500.0))
"""Below the girder-passing line, up to its second harmonic, the sensors' noise band through
C2M's feedback in two halves, above it [Hz]."""

STEPS = {"ds": 1e-6, "dz2": 1e-6, "z1dot": 1e-4, "z2dot": 1e-4, "d_gw": 1e-6}
"""Finite-difference steps of the controller's feedback [SI]; 1e-3 for the electrical states."""


def feedback_gain(controller, labels: tuple[str, ...]) -> np.ndarray:  # noqa: ANN001
    """du0 / d(filter state) (len(labels),) [V per SI] at the equilibrium: the control model's
    states and the guideway d_gw (the controller's parameter), zero for the rest."""
    x0 = np.asarray(controller.spec.model.x_nom, float)

    def u0(x: np.ndarray, d_gw: float = 0.0) -> float:
        controller.reset()
        return controller.step_state(0.0, x, np.array([d_gw, 0.0]))

    base = u0(x0)
    g = np.zeros(len(labels))
    for i, name in enumerate(controller.spec.model.x_labels):
        h = STEPS.get(name, 1e-3)
        x = x0.copy()
        x[i] += h
        g[labels.index(name)] = (u0(x) - base) / h
    g[labels.index("d_gw")] = (u0(x0, STEPS["d_gw"]) - base) / STEPS["d_gw"]
    return g


def noise_paths(params: ParameterSet, model, f: np.ndarray) -> dict:  # noqa: ANN001
    """Per reading of the filter of ``model`` (a ``ControlModel``) on ``params``: its noise std
    [SI] and the estimates' response to it (len(f), n) [SI per SI]."""
    ekf = kalman_estimator(model, params).ekf
    aug = ekf.aug
    K, _ = ekf.stationary()
    A, G, H = aug.linearised()
    IKH = np.eye(aug.n) - K @ H
    F = IKH @ A
    z = np.exp(2j * np.pi * f * aug.delta)
    sensors = dict(zip(aug.measured, params.sensors.by_signal(), strict=False))
    std = {name: float(np.sqrt(sn.reading_variance)) for name, sn in sensors.items()}
    k_in = len(aug.inputs)
    out = {}
    for j, name in enumerate(aug.measured):
        b = z[:, None] * K[:, j][None, :]
        if name in aug.inputs:  # the same reading, also in the prediction
            k = aug.inputs.index(name)
            b = b + (z[:, None] * G[:, k_in + k][None, :] + G[:, k][None, :]) @ IKH.T
        x = np.array([np.linalg.solve(zk * np.eye(aug.n) - F, bk) for zk, bk in zip(z, b, strict=True)])
        out[name] = {"std": std[name], "estimates": x}
    return {"paths": out, "labels": aug.labels, "delta": aug.delta}


def band_table(paths: dict, gain: np.ndarray, labels: tuple[str, ...], f: np.ndarray,
               delta: float) -> dict:
    """RMS voltage [V] per reading and band (``gain``: the feedback, (n,)), and the estimate
    carrying the most of it."""
    df = f[1] - f[0]
    table = {}
    for name, p in paths.items():
        density = p["std"] ** 2 * 2.0 * delta  # one-sided density of white noise [SI^2/Hz]
        voltage = p["estimates"] @ gain
        rows = {}
        for lo, hi in BANDS_HZ:
            k = (f >= lo) & (f < hi)
            total = float(np.sqrt(np.sum(np.abs(voltage[k]) ** 2) * density * df))
            part = np.sqrt(np.sum(np.abs(p["estimates"][k] * gain[None, :]) ** 2, axis=0)
                           * density * df)
            rows[f"{lo:g}-{hi:g}"] = {"rms_V": total, "largest_through": labels[int(part.argmax())]}
        table[name] = rows
    return table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", type=Path, default=None, help="parameter file (TOML)")
    ap.add_argument("--controller", default="C2M", help="a full-SQP preset (its linear feedback)")
    ap.add_argument("--weights", default="multibody-study")
    ap.add_argument("--json", type=Path, default=None, help="write the table here as well")
    args = ap.parse_args()
    logging.basicConfig(level=logging.WARNING)
    base = with_overrides(load_params(args.params), {"estimation.method": "ekf"})
    controller = build_controller(args.controller, base, weights=args.weights)
    f = np.linspace(0.25, 500.0, 2000)
    result = {}
    for form in ("model", "accelerometer"):
        params = with_overrides(base, {"estimation.magnet_motion": form,
                                       "estimation.body_motion": form})
        res = noise_paths(params, controller.spec.model, f)
        gain = feedback_gain(controller, res["labels"])
        result[form] = band_table(res["paths"], gain, res["labels"], f, res["delta"])
    bands = [f"{lo:g}-{hi:g}" for lo, hi in BANDS_HZ]
    print(f"RMS voltage [V] from each sensor's noise ({args.controller}, {args.weights}), "
          f"largest estimate in brackets")
    print(f"{'form':14s}{'sensor':22s}" + "".join(f"{b:>22s}" for b in bands))
    for form, table in result.items():
        for name, rows in table.items():
            cells = "".join(f"{rows[b]['rms_V']:8.2f} ({rows[b]['largest_through']:>9s})"
                            for b in bands)
            print(f"{form:14s}{name:22s}{cells}")
    if args.json is not None:
        args.json.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
