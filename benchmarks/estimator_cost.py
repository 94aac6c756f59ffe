"""Cost of one unit's Kalman filter per sample, beside its controller's solve (one run, same load).

    .venv/bin/python benchmarks/estimator_cost.py [--samples 3000]

For C1M and C2M on the shipped parameters, each with the accelerometers read as measurements
only (``[estimation] magnet_motion = body_motion = "model"``) and as inputs too
(``"accelerometer"``, shipped), rows interleaved: the wall time of ``KalmanEstimator.state`` (the
compiled prediction-correction step plus its Python around it) and of the compiled step alone,
median / p99 / max [ms], with noisy sensor readings around the equilibrium. Compare the ratio to
the controller's solve time from ``maglev bench realtime`` measured at the same time: absolute
times drift with the machine's load.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from maglev.config import load_params, with_overrides
from maglev.control.nmpc.builder import kalman_estimator
from maglev.control.nmpc.description import describe


def measure(name: str, samples: int, form: str) -> dict[str, float]:
    """Wall-time statistics [ms] of the estimator of preset ``name`` in ``form``."""
    params = with_overrides(load_params(), {"estimation.method": "ekf",
                                            "estimation.magnet_motion": form,
                                            "estimation.body_motion": form})
    est = kalman_estimator(describe(name, params).spec.model, params)
    ekf, m = est.ekf, est.model
    v = params.vehicle
    # at rest: gap, no acceleration, nominal current, static deflection (C1M reads the first three)
    y0 = np.array([v.s_nom, 0.0, m.I_nom, v.m2 * v.g / v.c_k, 0.0])[: ekf.aug.m]
    sd = np.sqrt(ekf.R)
    rng = np.random.default_rng(0)
    est.state(y0, np.zeros(2))
    est.applied(m.U_nom)
    full, step = [], []
    a_ends = np.zeros(2 * len(ekf.aug.inputs))  # the accelerometers' readings at rest
    for _ in range(samples):
        y = y0 + sd * rng.standard_normal(y0.size)
        t0 = time.perf_counter()
        est.state(y, np.zeros(2))
        full.append(time.perf_counter() - t0)
        est.applied(m.U_nom)
        t0 = time.perf_counter()
        ekf._step(ekf.x, ekf._P, ekf._Pc, y, np.ones(y.size), m.U_nom, a_ends)
        step.append(time.perf_counter() - t0)
    out = {"states": ekf.aug.n, "measurements": ekf.aug.m}
    for key, v in (("state", full), ("compiled_step", step)):
        a = np.asarray(v) * 1e3
        out.update({f"{key}_median_ms": float(np.median(a)),
                    f"{key}_p99_ms": float(np.percentile(a, 99)), f"{key}_max_ms": float(a.max())})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=3000)
    args = ap.parse_args()
    for name in ("C1M", "C2M"):
        for form in ("model", "accelerometer"):
            r = measure(name, args.samples, form)
            print(f"{name}, {form}: {r['states']} states, {r['measurements']} measurements; "
                  f"estimator median {r['state_median_ms']:.4f} p99 {r['state_p99_ms']:.4f} "
                  f"max {r['state_max_ms']:.3f} ms; compiled step median "
                  f"{r['compiled_step_median_ms']:.4f} ms")


if __name__ == "__main__":
    main()
