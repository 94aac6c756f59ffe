"""Which sensor's noise reaches the car bodies of the 48-unit vehicle.

    python benchmarks/sensor_noise_paths.py [--duration 3] [--controller C2M-RTI]
        [--preview vehicle] [--params FILE] [--quiet gap,deflection,...] [--out DIR]

Rides the multibody study once with the sensors of the parameter file, then once per sensor
named in ``--quiet`` (default: all five) with that sensor's noise taken out of the readings only
(``maglev.studies.run``'s ``plant_sensors``). The filters keep the measurement noise of the
parameter file: ``[sensors]`` sets both the readings and the filters' noise model, and a filter
told that its deflection sensor is noise-free trusts it so far that the gaps swung by 4.9 mm RMS
in a trial. Every ride draws the same noise for the other sensors (``maglev.sim.sensors``).

Prints one JSON object: per ride the car bodies' acceleration (front, middle, rear) per band
``BANDS_HZ`` [1e-4 m/s^2] after ``--t0`` (the record's periodogram) and the gap RMSE over all units
[mm]. The results files go to ``--out`` (default a temporary folder).
"""

from __future__ import annotations

import argparse
import json
import logging
import tempfile
from pathlib import Path

import numpy as np

from maglev.analysis import band_rms
from maglev.config import ParameterSet, SensorsParams, load_params, with_overrides
from maglev.studies import run

BANDS_HZ = ((0.0, 5.0), (6.0, 7.5), (7.5, 12.5), (12.5, 14.5), (14.5, 60.0), (60.0, 500.0))
"""Below the girder-passing line, the line at 600 km/h, between it and its second harmonic,
that harmonic, the band of the sensors' noise through C2M's feedback, above it [Hz]."""


def body_bands(z2ddot: np.ndarray, fs: float) -> list[list[float]]:
    """RMS [1e-4 m/s^2] of each section's body acceleration ``z2ddot`` (time, 3) [m/s^2] per
    band of ``BANDS_HZ`` (``maglev.analysis.band_rms``), shape (3, len(BANDS_HZ))."""
    return [[1e4 * band_rms(z2ddot[:, j], fs, a, b) for a, b in BANDS_HZ]
            for j in range(z2ddot.shape[1])]


def quiet(params: ParameterSet, name: str) -> SensorsParams:
    """The sensors of ``params`` with the noise of sensor ``name`` (``SensorsParams.NAMES``) zero."""
    return with_overrides(params, {f"sensors.{name}.noise_std": 0.0}).sensors


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3.0, help="simulated time [s]")
    ap.add_argument("--controller", default="C2M-RTI")
    ap.add_argument("--preview", default="vehicle", choices=("none", "vehicle"))
    ap.add_argument("--params", type=Path, default=None, help="parameter file (TOML)")
    ap.add_argument("--quiet", default=",".join(SensorsParams.NAMES),
                    help="comma-separated sensors to ride without their noise, one ride each")
    ap.add_argument("--t0", type=float, default=0.5, help="start of the analysis [s]")
    ap.add_argument("--out", type=Path, default=None, help="folder for the results files")
    args = ap.parse_args()
    logging.basicConfig(level=logging.WARNING)
    params = with_overrides(load_params(args.params), {"scenario.duration": args.duration})
    names = [n for n in args.quiet.split(",") if n]
    unknown = sorted(set(names) - set(SensorsParams.NAMES))
    if unknown:
        ap.error(f"--quiet: unknown sensors {unknown}; allowed: {', '.join(SensorsParams.NAMES)}")
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label in ["as in the file", *names]:
            folder = (args.out or Path(tmp)) / label.replace(" ", "_")
            sensors = None if label == "as in the file" else quiet(params, label)
            res = run("multibody", args.controller, params, out_dir=folder, preview=args.preview,
                      plant_sensors=sensors, throw=False)
            ds = res.dataset
            keep = ds.time.values >= args.t0
            z = ds["z2ddot"].values[keep]
            gap = ds["gap_error"].values[keep]
            out[label if sensors is None else f"{label} noise off"] = {
                "complete": bool(res.outcome.complete),
                "body_bands_1e-4": dict(zip(("front", "middle", "rear"),
                                            body_bands(z, 1.0 / params.controller.delta),
                                            strict=True)),
                "gap_rmse_mm": float(1e3 * np.sqrt(np.mean(gap**2)))}
    print(json.dumps({"bands_hz": BANDS_HZ, "duration_s": args.duration,
                      "controller": args.controller, "preview": args.preview, "rides": out},
                     indent=1))


if __name__ == "__main__":
    main()
