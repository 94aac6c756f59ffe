"""How well the vehicle preview predicts the guideway, replayed over a recorded multibody ride.

    python benchmarks/preview_error.py RUN.nc [--t0 0.5] [--t1 5] [--told truth|estimate]

Replays the preview's store over the record of a ride (no controller runs): every sample each unit
reads its horizon (C2M's 50 nodes of 1 ms), then reports ``d_gw`` (``--told truth``) or its
recorded estimate ``est_d_gw`` (``--told estimate``, what the loop tells the store with the EKF);
the horizon's guideway at nodes 10, 25 and 50 is compared with the true ``d_gw`` the unit met that
much later. Printed per unit (RMS over ``[t0, t1]`` [um]): the constant guideway (the paper), the
plain vehicle preview, and the vehicle preview with the span correction (``VehiclePreview`` with
``span``). Horizons are anchored at the true d_gw, so the error is that of the increments ahead,
which is what a controller uses (its model takes only the rates).

The ride's controllers did not see these previews; the girders deflect under the vehicle almost the
same under any of them, so this measures the prediction, not its effect on the ride.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import xarray as xr

from maglev.guideway.preview import VehiclePreview

NODES = (10, 25, 50)


def replay(d_gw: np.ndarray, told: np.ndarray, x: np.ndarray, speed: float, delta: float,
           span: float | None, k0: int, k1: int, one_source: bool = False) -> np.ndarray:
    """Prediction errors [m] of shape (samples, units, len(NODES)) over samples k0 .. k1."""
    tau = np.arange(51) * delta
    prev = VehiclePreview(tau, speed, span=span, one_source=one_source)
    offs = np.array(NODES)
    out = []
    for k in range(min(k1, d_gw.shape[0] - offs[-1])):
        X = x + speed * k * delta
        P = prev.horizon(X, d_gw[k])
        prev.report(X, told[k])
        if k >= k0:
            out.append(P[:, offs, 0] - d_gw[k + offs].T)
    return np.array(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run")
    ap.add_argument("--t0", type=float, default=0.5)
    ap.add_argument("--t1", type=float, default=5.0)
    ap.add_argument("--told", choices=("truth", "estimate"), default="truth")
    a = ap.parse_args()
    ds = xr.open_dataset(a.run)
    delta = float(ds.time.values[1] - ds.time.values[0])
    speed, span = float(ds.attrs["speed_mps"]), float(ds.attrs["girder_span_m"])
    k1 = min(int(round(a.t1 / delta)), ds.sizes["time"])
    d_gw = ds["d_gw"].values[:k1 + 60].astype(float)
    told = d_gw if a.told == "truth" else ds["est_d_gw"].values[:k1 + 60].astype(float)
    x = ds["unit_x"].values.astype(float)
    k0 = int(round(a.t0 / delta))
    offs = np.array(NODES)
    const = np.array([d_gw[k][:, None] - d_gw[k + offs].T
                      for k in range(k0, min(k1, d_gw.shape[0] - offs[-1]))])
    rows = {"constant": const,
            "vehicle": replay(d_gw, told, x, speed, delta, None, k0, k1),
            "vehicle+span": replay(d_gw, told, x, speed, delta, span, k0, k1),
            "one-source": replay(d_gw, told, x, speed, delta, None, k0, k1, True),
            "one-source+span": replay(d_gw, told, x, speed, delta, span, k0, k1, True)}
    for name, e in rows.items():
        rms = np.sqrt(np.nanmean(e**2, axis=0)) * 1e6  # (units, nodes)
        print(json.dumps({"preview": name, "told": a.told, "t0": a.t0, "t1": a.t1,
                          **{f"node{n}_um": rms[:, j].round(1).tolist()
                             for j, n in enumerate(NODES)}}), flush=True)


if __name__ == "__main__":
    main()
