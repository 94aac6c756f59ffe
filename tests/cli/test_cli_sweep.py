"""``maglev sweep``: a bad spec is exit 2 naming file and key; a sweep writes its table and a rerun
skips what is done; a sweep stopped by SIGTERM keeps the rows that came in."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from cli_runner import run_cli

from maglev.studies.sweep import read_table

SPEC = """
scenario = "two-mass"
controllers = ["C1M"]
duration = 0.2
[set]
"magnet.kind" = "ideal"
[list]
"scenario.seed" = [4]
"""


def test_a_bad_spec_exits_2_naming_file_and_key(tmp_path):
    spec = tmp_path / "bad.toml"
    spec.write_text(SPEC.replace('"scenario.seed"', '"scenario.sead"'))
    code, out = run_cli("sweep", spec, "--out", tmp_path / "out")
    assert code == 2, out
    assert "bad.toml" in out and "scenario.sead" in out and "Traceback" not in out
    code, out = run_cli("sweep", tmp_path / "missing.toml", "--out", tmp_path / "out")
    assert code == 2 and "missing.toml" in out, out


@pytest.mark.acados
def test_sweep_on_a_local_cluster_writes_the_table_and_a_rerun_skips_it(tmp_path):
    spec = tmp_path / "sweep.toml"
    spec.write_text(SPEC)
    code, out = run_cli("sweep", spec, "--out", tmp_path / "out", "--workers", "1")
    assert code == 0, out
    assert "ETA" in out and "points.parquet" in out
    table = read_table(tmp_path / "out" / "points.parquet")
    assert list(table["status"]) == ["ok"] and list(table["scenario.seed"]) == [4]
    assert list(table["paper_weights"]) == ["two-mass-study-C1M"], "C1M's own two-mass weights"
    assert "Pareto" in (tmp_path / "out" / "report.html").read_text()
    code, out = run_cli("sweep", spec, "--out", tmp_path / "out", "--workers", "1")
    assert code == 0 and "ran 0, skipped 1" in out, out


@pytest.mark.acados
def test_reproduce_on_two_workers_writes_the_files_of_one_after_the_other(tmp_path):
    import numpy as np
    import xarray as xr

    params = tmp_path / "ideal.toml"
    params.write_text('[magnet]\nkind = "ideal"\n')
    common = ("reproduce", "two-mass", "--controllers", "C1M,C2M", "--duration", "0.2",
              "--params", params)
    code, out = run_cli(*common, "--out", tmp_path / "par", "--workers", "2")
    assert code == 0, out
    assert "in parallel on 2 worker processes" in out
    code, out = run_cli(*common, "--out", tmp_path / "seq")
    assert code == 0, out
    for name in ("C1M", "C2M"):
        with xr.open_dataset(tmp_path / "par" / f"two-mass_{name}.nc", engine="h5netcdf") as a, \
                xr.open_dataset(tmp_path / "seq" / f"two-mass_{name}.nc", engine="h5netcdf") as b:
            for var in ("gap", "voltage", "z2ddot"):
                np.testing.assert_array_equal(a[var].values, b[var].values)
            assert a.attrs["weights"] == b.attrs["weights"]
    assert "data:image/png" in (tmp_path / "par" / "report.html").read_text()
    # an existing results file is refused before anything runs, as without --workers
    code, out = run_cli(*common, "--out", tmp_path / "par", "--workers", "2")
    assert code == 2 and "exists" in out, out


@pytest.mark.acados
def test_a_sweep_stopped_by_sigterm_keeps_its_rows_and_a_rerun_runs_only_the_rest(tmp_path):
    spec = tmp_path / "sweep.toml"
    spec.write_text(SPEC.replace('"scenario.seed" = [4]', '"scenario.seed" = [1, 2, 3, 4, 5, 6, 7, 8]')
                    .replace("duration = 0.2", "duration = 0.4"))
    table_file = tmp_path / "out" / "points.parquet"
    proc = subprocess.Popen([sys.executable, "-m", "maglev.cli", "sweep", str(spec), "--out",
                             str(tmp_path / "out"), "--workers", "1"], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=dict(os.environ))
    try:
        deadline = time.monotonic() + 300
        while not table_file.exists() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.2)  # the table is first written when the first row arrives
        assert table_file.exists() and proc.poll() is None, "no row arrived before the sweep ended"
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, out
    assert "stopped:" in out and "Traceback" not in out, out
    kept = read_table(table_file)
    assert 1 <= len(kept) < 8 and set(kept["status"]) == {"ok"}, kept
    code, out = run_cli("sweep", spec, "--out", tmp_path / "out", "--workers", "1")
    assert code == 0, out
    assert f"ran {8 - len(kept)}, skipped {len(kept)}" in out, out
    assert sorted(read_table(table_file)["scenario.seed"]) == list(range(1, 9))
