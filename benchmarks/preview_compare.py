"""Two multibody results files side by side, over the time both cover: a preview against none.

    python benchmarks/preview_compare.py NONE.nc PREVIEW.nc [--settle 0.5] [--plots DIR]

For runs of different lengths (one stopped early) both are cut to the shorter one. Prints one
JSON object: per file the gap RMSE per unit [mm], the car-body RMS, its 1-5 Hz band RMS and its
ISO 2631 Wk-weighted RMS per section [m/s^2], failed solves, the voltage at a bound and above
250 Hz, the gaps' range and mean offsets, the voltage around the vehicle's 50 Hz primary mode of a
front, a middle and a rear unit per 5 s (an oscillation handed back along the vehicle grows
there); and the ratios preview / none (gap RMSE per unit and its
range over the units with at least 50 ms of the vehicle ahead, units 6-47, and over units 7-47).
With ``--plots`` it draws, for a front, a middle and a rear unit, the voltage, current and gap
of both runs (whole ride and a 50 ms window) and their spectra.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import xarray as xr

from maglev.analysis.comfort import wk_rms
from maglev.analysis.metrics import sample_rate, voltage_bounds, voltage_chatter
from maglev.analysis.multibody.metrics import summarize_multibody

UNITS_PLOTTED = (7, 24, 40)
UNITS_ALONG = (10, 25, 46)
"""Units in the front, middle and rear section whose voltage at the primary mode is followed."""
PRIMARY_BAND_HZ = (45.0, 56.0)
"""Around the vehicle's 50 Hz magnet-on-chassis mode, which a preview can hand on unit to unit."""


def primary_mode_growth(ds: xr.Dataset, window_s: float = 5.0) -> dict:
    """RMS of the voltage in ``PRIMARY_BAND_HZ`` [V] of the units ``UNITS_ALONG``, per window of
    ``window_s`` from 0: a value that grows window by window and unit by unit toward the rear is
    an oscillation handed back along the vehicle."""
    from scipy import signal

    t = ds["time"].values
    sos = signal.butter(4, PRIMARY_BAND_HZ, btype="band", fs=1.0 / float(t[1] - t[0]),
                        output="sos")
    u = signal.sosfiltfilt(sos, np.asarray(ds["voltage"].values, float), axis=0)
    starts = np.arange(0.0, t[-1] - window_s / 2, window_s)
    return {f"unit{j}": [round(float(np.sqrt(np.mean(u[(t >= a) & (t < a + window_s), j] ** 2))),
                               1) for a in starts] for j in UNITS_ALONG}


def signal_check(ds: xr.Dataset, settle_s: float) -> dict:
    """Per-unit voltage and gap health after ``settle_s`` (``voltage_chatter`` of each unit): the
    largest share of samples at a bound and of the voltage variance above ``CHATTER_HZ`` over the
    units, the median voltage step of all units [V], the gap error's mean per unit (min, max)
    [mm] and the gaps' range [mm]."""
    w = ds.sel(time=slice(settle_s, None))
    u = np.asarray(w["voltage"].values, float)
    fs, bounds = sample_rate(ds), voltage_bounds(ds)
    per_unit = [voltage_chatter(u[:, j], fs, bounds) for j in range(u.shape[1])]
    at = np.array([c["voltage_at_bound_frac"] for c in per_unit])
    hf = np.array([c["voltage_hf_frac"] for c in per_unit])
    e = np.asarray(w["gap_error"].values, float)
    gap = np.asarray(w["gap"].values, float)
    return {"voltage_range_V": [float(np.min(u)), float(np.max(u))], "at_bound_max": float(at.max()),
            "above_250Hz_max": float(hf.max()), "above_250Hz_median": float(np.median(hf)),
            "median_step_V": voltage_chatter(u, fs, bounds)["voltage_step_median_V"],
            "gap_error_mean_mm": [float(e.mean(axis=0).min() * 1e3),
                                  float(e.mean(axis=0).max() * 1e3)],
            "gap_mm": [float(gap.min() * 1e3), float(gap.max() * 1e3)]}


def summary(ds: xr.Dataset, settle_s: float) -> dict:
    """The numbers of one (cut) run."""
    s = summarize_multibody(ds, settle_s=settle_s)
    z2 = ds["z2ddot"].sel(time=slice(settle_s, None))
    wk = {str(sec): wk_rms(np.asarray(z2.sel(section=sec).values, float), 1e3)
          for sec in ds["section"].values}
    return {"duration_s": float(ds["time"].values[-1] + 1e-3),
            "gap_rmse_mm": [round(v * 1e3, 4) for v in s["gap_rmse"]],
            "sections": {k: {**v, "wk_rms": wk[k]} for k, v in s["sections"].items()},
            "solver_failures": s["solver_failures"], "fallback_steps": s["fallback_steps"],
            "signals": signal_check(ds, settle_s),
            "primary_mode_voltage_rms_per_5s": primary_mode_growth(ds)}


def plots(runs: dict[str, xr.Dataset], out: Path) -> None:
    """Voltage, current and gap of each run (whole, 50 ms window) and their spectra."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    for unit in UNITS_PLOTTED:
        fig, ax = plt.subplots(3, 3, figsize=(15, 9))
        for name, ds in runs.items():
            t = ds["time"].values
            for row, (var, scale, label) in enumerate((("voltage", 1.0, "U [V]"),
                                                       ("current", 1.0, "I [A]"),
                                                       ("gap", 1e3, "s [mm]"))):
                y = np.asarray(ds[var].values[:, unit], float) * scale
                ax[row, 0].plot(t, y, lw=0.4, label=name)
                k = (t >= t[-1] - 0.05)
                ax[row, 1].plot(t[k], y[k], lw=0.8, label=name)
                z = y[t >= 0.5] - y[t >= 0.5].mean()
                f = np.fft.rfftfreq(z.size, 1e-3)
                ax[row, 2].semilogy(f[1:], np.abs(np.fft.rfft(z))[1:] / z.size, lw=0.5,
                                    label=name)
                ax[row, 0].set_ylabel(label)
        ax[0, 0].set_title(f"unit {unit}: whole ride")
        ax[0, 1].set_title("last 50 ms")
        ax[0, 2].set_title("amplitude spectrum (from 0.5 s)")
        for a in ax[2]:
            a.set_xlabel("t [s]" if a is not ax[2, 2] else "f [Hz]")
        ax[0, 0].legend()
        fig.tight_layout()
        fig.savefig(out / f"unit{unit}.png", dpi=80)
        plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("none")
    ap.add_argument("preview")
    ap.add_argument("--settle", type=float, default=0.5)
    ap.add_argument("--plots", default=None)
    a = ap.parse_args()
    runs = {"none": xr.open_dataset(a.none), "preview": xr.open_dataset(a.preview)}
    n = min(ds.sizes["time"] for ds in runs.values())
    runs = {k: ds.isel(time=slice(0, n)).load() for k, ds in runs.items()}
    out = {k: summary(ds, a.settle) for k, ds in runs.items()}
    g0, g1 = (np.array(out[k]["gap_rmse_mm"]) for k in ("none", "preview"))
    r = g1 / g0
    out["ratio"] = {"gap_rmse_per_unit": r.round(3).tolist(),
                    "gap_rmse_units_6_47": [float(r[6:].min()), float(r[6:].max())],
                    "gap_rmse_units_7_47": [float(r[7:].min()), float(r[7:].max())],
                    "gap_rmse_mean": float(g1.mean() / g0.mean()),
                    **{f"{sec}_{q}": out["preview"]["sections"][sec][q]
                       / out["none"]["sections"][sec][q]
                       for sec in out["none"]["sections"]
                       for q in ("z2ddot_rms", "z2ddot_band_1_5hz_rms", "wk_rms")}}
    print(json.dumps(out))
    if a.plots:
        plots(runs, Path(a.plots))


if __name__ == "__main__":
    main()
