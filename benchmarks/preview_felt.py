"""What the car bodies of a recorded 48-unit ride feel: the magnets' and the guideway's fit at the
body centres, per frequency band.

    python benchmarks/preview_felt.py RUN.nc [RUN.nc ...] [--t0 1.0] [--t1 T]

A car body rides on the rigid-body fit of its units' magnet motions
(``maglev.vehicle.multibody.layout.body_shapes``). For each results file and each body centre
(front, middle, rear): the amplitude [um] in the bands 0.5-1.5 Hz (the bodies' suspension mode),
1.5-5, 6-7.5 (the girder-passing line at 600 km/h), 12-15 (its second harmonic) of

* ``magnets``: the fit of the magnets' positions z1 = d_gw + gap error, what the body feels;
* ``guideway``: the fit of the guideway under the magnets, what it would feel if every magnet
  followed its guideway;
* ``estimate_error``: the fit of the filters' guideway error (``est_d_gw - d_gw``; absent under
  perfect measurement), what a gap reference computed from the estimates would carry.

And per unit [um RMS]: ``felt_at_units``, the fit of the guideway at each unit above 2 Hz (the
part of its guideway a unit's gap must take up if the bodies are to feel none of it: the gap
offsets of ``[preview] vehicle_felt_mean`` pass the girder band and hold back the slow part),
and ``gap_error`` (the ride's own). On a ride without preview their ratio bounds the gap gain
of a unit whose gap takes up what the bodies would feel.

Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import tomllib

import numpy as np
import xarray as xr
from scipy import signal

from maglev.config import params_from_dict
from maglev.guideway.preview import SharedBody
from maglev.vehicle.multibody.layout import body_shapes, vehicle_layout

BANDS_HZ = ((0.5, 1.5), (1.5, 5.0), (6.0, 7.5), (12.0, 15.0))


def band_amplitudes(x: np.ndarray, fs: float) -> dict[str, list[float]]:
    """Amplitude [um] of each column of ``x`` (time, n) [m] in each of ``BANDS_HZ`` (Welch, 4 s
    segments)."""
    f, p = signal.welch(x, fs=fs, nperseg=min(4 * int(fs), x.shape[0]), axis=0)
    df = f[1] - f[0]
    return {f"{a:g}-{b:g} Hz": (1e6 * np.sqrt(p[(f >= a) & (f < b)].sum(axis=0) * df)).round(1)
            .tolist() for a, b in BANDS_HZ}


def felt(ds: xr.Dataset, t0: float, t1: float | None) -> dict:
    """The band amplitudes of one multibody results file, from ``t0`` to ``t1`` [s]."""
    params, _ = params_from_dict(tomllib.loads(ds.attrs["params_toml"]), "results file")
    lay = vehicle_layout(params.vehicle, params.magnet, params.multibody)
    coupling = params.multibody.coupling
    B = body_shapes(lay, coupling)
    to_centres = body_shapes(lay, coupling, lay.x_section) @ np.linalg.pinv(B)  # (3, n_units)
    t = ds["time"].values
    keep = (t >= t0) & (t < (np.inf if t1 is None else t1))
    fs = 1.0 / float(np.median(np.diff(t)))
    d = np.asarray(ds["d_gw"].values[keep], dtype=float)
    z1 = d + np.asarray(ds["gap_error"].values[keep], dtype=float)
    out = {"magnets": band_amplitudes(z1 @ to_centres.T, fs),
           "guideway": band_amplitudes(d @ to_centres.T, fs)}
    body = SharedBody(B)
    at_units = signal.sosfiltfilt(signal.butter(2, 2.0, "high", fs=fs, output="sos"),
                                  np.array([body.felt(row) for row in d]), axis=0)
    out["felt_at_units"] = (1e6 * np.sqrt(np.mean(at_units**2, axis=0))).round(1).tolist()
    out["gap_error"] = (1e6 * np.sqrt(np.mean((z1 - d) ** 2, axis=0))).round(1).tolist()
    est = np.asarray(ds["est_d_gw"].values[keep], dtype=float)
    if np.all(np.isfinite(est)):
        out["estimate_error"] = band_amplitudes((est - d) @ to_centres.T, fs)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--t0", type=float, default=1.0, help="start of the window [s]")
    ap.add_argument("--t1", type=float, default=None, help="end of the window [s]")
    a = ap.parse_args()
    result = {"centres": ["front", "middle", "rear"]}
    for path in a.runs:
        with xr.open_dataset(path) as ds:
            result[path] = felt(ds, a.t0, a.t1)
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
