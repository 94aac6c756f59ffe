"""How well the vehicle preview predicts the guideway, replayed over a recorded multibody ride.

    python benchmarks/preview_error.py RUN.nc [--t0 0.5] [--t1 5] [--told truth|estimate]

Replays the preview's store over the record of a ride (no controller runs): every sample each unit
reads its horizon (C2M's 50 nodes of 1 ms), then reports ``d_gw`` (``--told truth``) or its
recorded estimate ``est_d_gw`` (``--told estimate``, what the loop tells the store with the EKF);
the stores that keep rates (``reports = "rate"``) are told the true rate (the central difference
of ``d_gw``) or the recorded ``est_d_gw_dot``;
the horizon's guideway at nodes 10, 25 and 50 is compared with the true ``d_gw`` the unit met that
much later, and the horizon's 50 interval rates with the true ones. Printed per unit (RMS over
``[t0, t1]``, positions [um], rates [mm/s]): the constant guideway (the paper) and the stores of
``variants`` (``VehiclePreview`` options: shared or one source, span correction, smoothing).
Horizons are anchored at the true d_gw, so the error is that of the increments ahead, which is
what a controller uses (its model takes only the rates).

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


def replay(d_gw: np.ndarray, told: dict[str, np.ndarray], x: np.ndarray, speed: float,
           delta: float, k0: int, k1: int, **options) -> tuple[np.ndarray, np.ndarray]:
    """Prediction errors over samples k0 .. k1 of a ``VehiclePreview(**options)`` told
    ``told[options["reports"]]`` (default ``position``): of the positions at ``NODES`` [m],
    shape (samples, units, len(NODES)), and of the 50 interval rates [m/s], shape (samples,
    units, 50)."""
    tau = np.arange(51) * delta
    prev = VehiclePreview(tau, speed, **options)
    told = told[prev.reports]
    offs = np.array(NODES)
    pos, rate = [], []
    for k in range(min(k1, d_gw.shape[0] - offs[-1] - 1)):
        X = x + speed * k * delta
        P = prev.horizon(X, d_gw[k])
        prev.report(X, told[k])
        if k >= k0:
            pos.append(P[:, offs, 0] - d_gw[k + offs].T)
            rate.append(P[:, :50, 1] - (d_gw[k + 1:k + 51] - d_gw[k:k + 50]).T / delta)
    return np.array(pos), np.array(rate)


def variants(span: float) -> dict[str, dict]:
    """The stores compared: name -> ``VehiclePreview`` options."""
    return {"vehicle": {}, "vehicle+span": {"span": span}, "one-source": {"one_source": True},
            "one-source+span": {"one_source": True, "span": span},
            **{f"one-source~{m}": {"one_source": True, "smoothing": m} for m in (10, 20, 40)},
            "one-source+span~20": {"one_source": True, "span": span, "smoothing": 20},
            **{f"rate~{m}": {"one_source": True, "smoothing": m, "reports": "rate"}
               for m in (1, 5, 10, 20)},
            "rate+span~10": {"one_source": True, "span": span, "smoothing": 10, "reports": "rate"}}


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
    if a.told == "truth":
        told = {"position": d_gw, "rate": np.gradient(d_gw, delta, axis=0)}
    else:
        told = {name: ds[var].values[:k1 + 60].astype(float)
                for name, var in (("position", "est_d_gw"), ("rate", "est_d_gw_dot"))}
    x = ds["unit_x"].values.astype(float)
    k0 = int(round(a.t0 / delta))
    offs = np.array(NODES)
    ks = range(k0, min(k1, d_gw.shape[0] - offs[-1] - 1))
    const = (np.array([d_gw[k][:, None] - d_gw[k + offs].T for k in ks]),
             np.array([-(d_gw[k + 1:k + 51] - d_gw[k:k + 50]).T / delta for k in ks]))
    rows = {"constant": const, **{name: replay(d_gw, told, x, speed, delta, k0, k1, **opt)
                                  for name, opt in variants(span).items()}}
    for name, (e, r) in rows.items():
        rms = np.sqrt(np.nanmean(e**2, axis=0)) * 1e6  # (units, nodes)
        rate = np.sqrt(np.nanmean(r**2, axis=(0, 2))) * 1e3  # (units,)
        print(json.dumps({"preview": name, "told": a.told, "t0": a.t0, "t1": a.t1,
                          **{f"node{n}_um": rms[:, j].round(1).tolist()
                             for j, n in enumerate(NODES)},
                          "rate_mm_s": rate.round(1).tolist()}), flush=True)


if __name__ == "__main__":
    main()
