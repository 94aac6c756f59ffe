"""How much of the guideway each unit's filter follows, per frequency band, in a recorded ride.

    python benchmarks/guideway_estimate.py RUN.nc [--t0 0.5] [--t1 5]

For the filter's guideway position ``est_d_gw`` (recorded with a vehicle preview) and its rate
``est_d_gw_dot``, against the truth (``d_gw`` and its central difference), each band-passed
(second-order Butterworth, forward and backward): the regression gain of estimate on truth and
their correlation, units averaged (min .. max over units), and the RMS of truth and error. A gain
below 1 with a correlation near 1 is a filter that follows the guideway in phase but too little.
Prints one JSON line per quantity and band.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import xarray as xr
from scipy import signal

BANDS_HZ = ((0.5, 4.0), (4.0, 12.0), (12.0, 40.0), (40.0, 200.0))


def band_fit(true: np.ndarray, est: np.ndarray, band: tuple[float, float], fs: float) -> dict:
    """Gain, correlation and RMS values of ``est`` against ``true`` (time, unit) in ``band``."""
    b, a = signal.butter(2, band, btype="band", fs=fs)
    T = signal.filtfilt(b, a, true, axis=0)
    E = signal.filtfilt(b, a, est, axis=0)
    gain = (E * T).sum(0) / (T * T).sum(0)
    corr = (E * T).sum(0) / np.sqrt((T * T).sum(0) * (E * E).sum(0))
    return {"band_hz": list(band), "gain": round(float(gain.mean()), 3),
            "gain_range": [round(float(gain.min()), 3), round(float(gain.max()), 3)],
            "correlation": round(float(corr.mean()), 4),
            "rms_true": float(np.sqrt((T**2).mean())), "rms_error": float(np.sqrt(((E - T)**2).mean()))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run")
    ap.add_argument("--t0", type=float, default=0.5)
    ap.add_argument("--t1", type=float, default=5.0)
    a = ap.parse_args()
    ds = xr.open_dataset(a.run)
    t = ds.time.values
    delta = float(t[1] - t[0])
    keep = (t >= a.t0) & (t <= a.t1)
    d_gw = ds["d_gw"].values.astype(float)
    pairs = {"rate": (np.gradient(d_gw, delta, axis=0), "est_d_gw_dot"), "position": (d_gw, "est_d_gw")}
    for name, (true, var) in pairs.items():
        if var not in ds:
            continue
        est = ds[var].values.astype(float)
        for band in BANDS_HZ:
            print(json.dumps({"quantity": name, **band_fit(true[keep], est[keep], band, 1.0 / delta)}))


if __name__ == "__main__":
    main()
