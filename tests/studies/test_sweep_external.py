"""Sweeps on a cluster started the way a user starts one: ``dask scheduler`` and two ``dask worker``
processes from the shell (real processes, no mocks), and a worker killed in the middle of a sweep.

The workers run without a nanny, so a killed worker stays dead and the sweep has to finish on the
one that is left. Short rides (0.3 s) with the ideal magnet and C1M keep every point to about a
second of wall time, long enough that the worker is killed in the middle of a point.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from maglev.studies.sweep import run_sweep, spec_from_dict

pytestmark = pytest.mark.acados

DASK = str(Path(sys.executable).with_name("dask"))
"""The ``dask`` command of this environment (installed with dask[distributed])."""
NOT_COMPARED = ("wall", "time", "build", "worker", "reused")
"""Columns that differ between two runs of the same point (timings, which process ran it)."""


@contextlib.contextmanager
def shell_cluster(folder: Path, *, allowed_failures: int | None = None):
    """A scheduler and two single-thread workers as separate ``dask`` processes; yields the address.

    ``allowed_failures`` sets the scheduler's ``distributed.scheduler.allowed-failures`` (how often
    a task may be on a worker that dies before it is given up as ``KilledWorker``).
    """
    env = dict(os.environ)
    if allowed_failures is not None:
        env["DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES"] = str(allowed_failures)
    file = folder / "scheduler.json"
    log = open(folder / "cluster.log", "ab")  # noqa: SIM115 - closed below, after the processes
    procs = [subprocess.Popen([DASK, "scheduler", "--scheduler-file", str(file), "--port", "0",
                               "--no-dashboard"], env=env, stdout=log, stderr=log)]
    try:
        for _ in range(300):
            if file.exists() and file.stat().st_size:
                break
            time.sleep(0.1)
        address = json.loads(file.read_text())["address"]
        procs += [subprocess.Popen([DASK, "worker", address, "--nthreads", "1", "--no-nanny",
                                    "--no-dashboard", "--name", f"shell-{i}"], env=env, stdout=log,
                                   stderr=log) for i in range(2)]
        from dask.distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
        log.close()


def _spec(seeds):
    return spec_from_dict({"scenario": "two-mass", "controllers": ["C1M"], "duration": 0.3,
                           "set": {"magnet.kind": "ideal"}, "grid": {"scenario.seed": list(seeds)}})


def _compared(table):
    columns = [c for c in table.columns if not any(word in c for word in NOT_COMPARED)]
    return table[columns].sort_values("point_id").reset_index(drop=True)


def _kill_the_worker_of_the_first_row():
    """A progress callback that kills (SIGKILL) the worker process of the first row it sees.

    That worker has just taken its next point, so it dies in the middle of one.
    """
    killed: dict[str, int] = {}

    def progress(p):  # noqa: ANN001, ANN202
        if not killed:
            pid = int(p.row["worker"].rsplit(":", 1)[1])
            os.kill(pid, signal.SIGKILL)
            killed["pid"], killed["after"] = pid, p.done

    return progress, killed


def test_a_sweep_on_a_shell_started_cluster_gives_the_table_of_a_local_cluster(tmp_path):
    spec = _spec([1, 2, 3, 4])
    with shell_cluster(tmp_path) as address:
        external = run_sweep(spec, tmp_path / "external", scheduler=address)
    local = run_sweep(spec, tmp_path / "local", workers=2)
    assert external.all_ok and local.all_ok and external.ran == local.ran == 4
    a, b = _compared(external.table), _compared(local.table)
    assert list(a.columns) == list(b.columns) and "gap_error_rms" in a.columns
    # every run is deterministic: the same parameters give the same metrics to the last bit
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_a_killed_worker_costs_only_its_points_and_a_rerun_fills_them_in(tmp_path):
    spec = _spec(range(1, 7))
    with shell_cluster(tmp_path, allowed_failures=0) as address:
        progress, killed = _kill_the_worker_of_the_first_row()
        result = run_sweep(spec, tmp_path / "out", scheduler=address, progress=progress)
        table = result.table
        crashed = table[table["status"] == "crashed"]
        # the killed worker held one point (and at most one more it had been handed to start next)
        assert 1 <= len(crashed) <= 2, table[["point_id", "status", "worker"]]
        assert all("KilledWorker" in reason for reason in crashed["reason"])
        # every other point ran to the end, the ones after the kill on the worker that was left
        assert (table["status"] == "ok").sum() == 6 - len(crashed)
        later = table.iloc[killed["after"]:]
        survivors = set(later.loc[later["status"] == "ok", "worker"])
        assert len(survivors) == 1 and not next(iter(survivors)).endswith(f":{killed['pid']}")
        # a rerun runs exactly the crashed points, on the surviving worker, and replaces their rows
        again = run_sweep(spec, tmp_path / "out", scheduler=address)
    assert again.ran == len(crashed) and again.all_ok and len(again.table) == 6
    assert set(again.table["point_id"]) == {p.point_id for p in spec.points}


def test_with_the_schedulers_retries_a_killed_workers_point_runs_again_on_the_survivor(tmp_path):
    spec = _spec(range(1, 5))
    with shell_cluster(tmp_path) as address:  # dask's default: a task may outlive 3 dead workers
        progress, killed = _kill_the_worker_of_the_first_row()
        result = run_sweep(spec, tmp_path / "out", scheduler=address, progress=progress)
    assert killed and result.ran == 4 and result.all_ok
    later = result.table["worker"].iloc[killed["after"]:]
    assert not any(w.endswith(f":{killed['pid']}") for w in later)
