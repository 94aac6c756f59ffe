"""Regenerate ``two_mass_short.json``, the stored summary of short two-mass runs.

Run after a deliberate change of the models, the controllers or the default parameters:
``.venv/bin/python tests/studies/reference/make_two_mass_reference.py``; commit the new JSON together
with the change that explains it.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

from maglev.analysis.metrics import summarize
from maglev.config import load_params, with_overrides
from maglev.studies import run

RUNS = {"C1M": 0.5, "C2M": 0.5, "C2ML": 0.2}
"""Controller -> simulated time [s] of the stored run."""
SETTLE_S = 0.1
KEYS = ("z2ddot_rms", "z2ddot_max", "gap_error_rms", "gap_error_max", "gap_min", "gap_max",
        "voltage_step_median_V")
"""Compared relatively."""
FRACTION_KEYS = ("voltage_at_bound_frac", "voltage_hf_frac")
"""Shares in [0, 1], compared absolutely."""
COUNT_KEYS = ("solver_failures",)
"""Compared exactly."""
SETTINGS = ("controller.electrical", "controller.magnet_eval", "controller.nlp_tol", "magnet.kind",
            "magnet.tau_eddy", "scenario.plant_dt", "scenario.seed", "estimation.method",
            "estimation.gap_integral_time", "estimation.body_acceleration_model_std",
            "estimation.magnet_motion", "estimation.body_motion")
"""Parameters recorded beside the numbers (what the numbers depend on most)."""
OUT = Path(__file__).with_name("two_mass_short.json")


def short_run_summary(controller: str, duration: float, out_dir: Path) -> dict:
    """Summary numbers of a short two-mass run on the default parameters."""
    params = load_params()
    params = with_overrides(params, {"scenario.duration": duration})
    result = run("two-mass", controller, params, out_dir=out_dir)
    outcome, ds = result.outcome, result.dataset
    summary = summarize(ds, settle_s=SETTLE_S)
    return {"complete": outcome.complete,
            **{k: float(summary[k]) for k in KEYS + FRACTION_KEYS},
            **{k: int(summary[k]) for k in COUNT_KEYS}}


def _settings() -> dict:
    params = load_params()
    out = {}
    for key in SETTINGS:
        node = params
        for part in key.split("."):
            node = getattr(node, part)
        out[key] = node
    return out


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).parent, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main() -> None:
    names = sys.argv[1:] or list(RUNS)
    reference = json.loads(OUT.read_text()) if OUT.exists() else {}
    reference["_made_with"] = {"commit": _commit(), "settings": _settings(),
                               "settle_s": SETTLE_S}
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            reference[name] = {"duration_s": RUNS[name],
                               **short_run_summary(name, RUNS[name], Path(tmp))}
            print(name, reference[name])
    OUT.write_text(json.dumps(reference, indent=2) + "\n")


if __name__ == "__main__":
    main()
