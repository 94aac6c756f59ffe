"""Where recorded rides lie against the best any controller could do with the whole guideway known.

    python benchmarks/preview_ceiling.py NONE.nc [PREVIEW.nc ...] [--settle 0.5] [--t1 T]

For each results file: its gap-error RMS and car-body RMS acceleration (two-mass: the body; the
multibody vehicle: the RMS over the three section centres), and on the frontier of
``maglev.analysis.ceiling.frontier`` for the ride's own recorded guideway (the multibody
vehicle: with its car bodies shared by the units, ``body_shapes``) the lowest body RMS at that
gap error and the lowest gap error at that body RMS. The first file is the reference: the
frontier's lowest body RMS at 0.7 of its gap error is printed beside 0.8 of its body RMS (the
preview targets: gap -30 %, bodies -20 %). Prints one JSON object; SI units.
"""

from __future__ import annotations

import argparse
import json
import tomllib

import numpy as np
import xarray as xr

from maglev.analysis.ceiling import frontier
from maglev.analysis.multibody.metrics import settled_multibody
from maglev.config import params_from_dict
from maglev.vehicle.multibody.layout import body_shapes, vehicle_layout


def ride_frontier(ds: xr.Dataset) -> dict:
    """The frontier of the ride in ``ds`` (its guideway, its vehicle parameters)."""
    params, _ = params_from_dict(tomllib.loads(ds.attrs["params_toml"]), "results file")
    v = params.vehicle
    d = np.asarray(ds["d_gw"].values, dtype=float)
    kw = {}
    if d.ndim == 2:
        lay = vehicle_layout(v, params.magnet, params.multibody)
        coupling = params.multibody.coupling
        kw = {"shapes": body_shapes(lay, coupling),
              "centres": body_shapes(lay, coupling, lay.x_section)}
    return frontier(d, 1.0 / float(np.median(np.diff(ds["time"].values))), v.m2, v.c_k, v.c_d,
                    **kw)


def _on_frontier(fr: dict, gap: float, body: float) -> dict:
    g, b = fr["gap_rms"], fr["body_rms"]  # gap rises and body falls with the weight
    return {"body_at_this_gap": float(np.interp(gap, g, b)),
            "gap_at_this_body": float(np.interp(-body, -b, g))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--settle", type=float, default=0.5, help="skip the first seconds [s]")
    ap.add_argument("--t1", type=float, default=None, help="end of the window [s]")
    a = ap.parse_args()
    out = {}
    for k, path in enumerate(a.files):
        ds = xr.open_dataset(path)
        ds = settled_multibody(ds.isel(time=np.flatnonzero(ds["time"].values < (a.t1 or np.inf))),
                               a.settle)
        gap = float(np.sqrt(np.mean(np.asarray(ds["gap_error"].values, float) ** 2)))
        body = float(np.sqrt(np.mean(np.asarray(ds["z2ddot"].values, float) ** 2)))
        fr = ride_frontier(ds)
        row = {"gap_rms": gap, "body_rms": body, **_on_frontier(fr, gap, body),
               "follow_body_rms": fr["follow_body_rms"], "still_gap_rms": fr["still_gap_rms"]}
        if k == 0:
            row["target"] = {"gap_rms": 0.7 * gap, "body_rms": 0.8 * body,
                             "frontier_body_at_target_gap": _on_frontier(fr, 0.7 * gap, body)[
                                 "body_at_this_gap"]}
        out[path] = row
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
