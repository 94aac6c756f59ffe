"""48 independent levitation controllers, in this process or split over worker processes.

Every unit has its own NMPC controller (its own acados solver instance: each ``AcadosOcpSolver``
owns its memory; units with the same model share the compiled library, checked by
``tests/sim/multibody/test_multibody_loop.py``), built for the unit's m1 and m2, and sees only its own
unit's measurements:

    meas[i] = [ds, dz2, z1dot, z2dot, dI,   (MEAS_LABELS; a C1M unit uses ds, z1dot, dI)
               meas_s, meas_z1ddot, meas_I, meas_deflection, meas_z2ddot]   (its sensors)
    p[i]    = [d_gw, d_gw_dot]              (guideway at its own magnet)
    P[i]    = [[d_gw_k, d_gw_dot_k]]        (optional: the guideway per shooting node, (N + 1, 2),
                                             from a preview; ``node_times`` is the units' grid;
                                             (N + 1, 4) with a shared body's local part)

and returns per unit the voltage and ``STAT_LABELS``: the solver statistics, the guideway the
controller used (p[i][0], or its estimator's estimate: what a vehicle preview's store is told),
and the estimator's results.

Each controller picks the columns named by its ``state_labels``: the paper's controllers the
perfect state, a controller that reads ``meas_*`` its unit's sensor readings.

``LocalBank`` runs the controllers one after another in this process. ``ProcessBank`` splits the
units over ``n_workers`` processes (spawned, each owning a ``LocalBank``), sends each its block of
measurements per sample through a pipe and gathers the voltages: the solves of one sample are
independent, so they run in parallel; the plant waits meanwhile. Real-time-iteration units
(``*-RTI``) run their preparation phase right after the voltages are sent, in parallel with the
plant integration, so only the feedback phase is between measurement and voltage. Workers
ignore SIGINT so Ctrl-C reaches only the main process, which then shuts them down. A worker that
ends during a run (killed, out of memory) raises ``WorkerLostError`` naming it, its units and how it
ended: the run stops there with ``StopReason.WORKER_LOST`` and its file is written.
"""

from __future__ import annotations

import multiprocessing as mp
import signal
import time
from collections.abc import Sequence

import numpy as np

from maglev._util import c_output
from maglev.config import ParameterSet, with_overrides
from maglev.sim.loop import WorkerLostError
from maglev.sim.sensors import SENSOR_KEYS

STATE_LABELS = ("ds", "dz2", "z1dot", "z2dot", "dI")
"""The perfect state of a unit in the two-mass controller's coordinates."""
MEAS_LABELS = STATE_LABELS + SENSOR_KEYS
"""The columns the bank ships per unit: the perfect state, then the sensor readings."""
ESTIMATE_LABELS = ("est_gap_error", "est_d_gw", "est_d_gw_dot", "est_F_d", "nees")
"""Per-unit estimation results (a state estimator's ``report``; NaN without one)."""
STEP_LABELS = ("status", "sqp_iter", "time_tot", "wall", "fallback", "guideway")
"""Per-unit results of the step: solver statistics and ``guideway``, the d_gw [m] at the magnet
the controller used (the loop's, or its estimator's: what a vehicle preview learns)."""
STAT_LABELS = STEP_LABELS + ESTIMATE_LABELS


def unit_params(params: ParameterSet, m1: float, m2: float) -> ParameterSet:
    """The parameter set of one unit's controller: ``vehicle.m1``, ``vehicle.m2`` replaced."""
    if m1 == params.vehicle.m1 and m2 == params.vehicle.m2:
        return params
    return with_overrides(params, {"vehicle.m1": m1, "vehicle.m2": m2})


class LocalBank:
    """Controllers of some units, stepped one after another in this process.

    Parameters
    ----------
    params : ParameterSet
    names : sequence of str
        Controller preset of each unit of the bank (``C1M``/``C2M``/``C2ML``).
    weights : str
        Weight preset.
    masses : sequence of (m1, m2), optional
        Each unit's equivalent masses [kg] (default the parameter set's).

    Attributes
    ----------
    node_times : numpy.ndarray, shape (N + 1,), or None
        The shooting-node times [s] every unit shares (what a preview fills), None if they differ.
    """

    def __init__(self, params: ParameterSet, names: Sequence[str], weights: str,
                 masses: Sequence[tuple[float, float]] | None = None) -> None:
        from maglev.control import build_controller

        masses = masses or [(params.vehicle.m1, params.vehicle.m2)] * len(names)
        self.controllers = []
        self.compile_seconds = 0.0
        t0 = time.perf_counter()
        for name, (m1, m2) in zip(names, masses, strict=True):
            c = build_controller(name, unit_params(params, m1, m2), weights=weights)
            self.compile_seconds += c.compile_seconds
            self.controllers.append(c)
        self.build_seconds = time.perf_counter() - t0
        self.n = len(self.controllers)
        self._cols = [np.array([MEAS_LABELS.index(lab) for lab in c.state_labels])
                      for c in self.controllers]
        self.I_nom = np.array([c.spec.model.I_nom for c in self.controllers])
        self.U_nom = np.array([c.U_nom for c in self.controllers])
        self.node_times = shared_node_times(self.controllers)
        self._preparing = [c for c in self.controllers if hasattr(c, "prepare")]
        self._reports = [getattr(c.estimator, "report", None) for c in self.controllers]

    def configs(self, weights: str) -> list[dict]:
        """Per-unit controller configuration (JSON-serialisable)."""
        from maglev.control.nmpc.describe import controller_config

        return [controller_config(c, weights) for c in self.controllers]

    def reset(self) -> None:
        """Reset every controller (warm start, counters) before a run."""
        for c in self.controllers:
            c.reset()

    def step(self, t: float, meas: np.ndarray, p: np.ndarray, preview: np.ndarray | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
        """Voltages [V] (n,) and stats (n, len(STAT_LABELS)) for measurements
        (n, len(MEAS_LABELS)), p (n, 2) and, optionally, each unit's guideway per shooting node
        ``preview`` (n, N + 1, 2 or 4)."""
        U = np.empty(self.n)
        stats = np.empty((self.n, len(STAT_LABELS)))
        k = len(STEP_LABELS)
        for i, c in enumerate(self.controllers):
            if preview is None:
                U[i] = c.step(t, meas[i, self._cols[i]], p[i])
            else:
                U[i] = c.step(t, meas[i, self._cols[i]], p[i], preview=preview[i])
            st = c.last_stats
            stats[i, :k] = (st["status"], st["sqp_iter"], st["time_tot"], st["wall"],
                            float(st["fallback"]), c.guideway)
            report = self._reports[i]
            if report is None:
                stats[i, k:] = np.nan
            else:  # the unit's true states are in its row (MEAS_LABELS): the NEES needs them
                rep = report(dict(zip(MEAS_LABELS, meas[i], strict=True)))
                stats[i, k:] = [rep[name] for name in ESTIMATE_LABELS]
        return U, stats

    def prepare(self) -> None:
        """Preparation phase of every real-time-iteration controller for the next sample (the
        others have none). A worker calls it right after sending the voltages, so it overlaps
        the plant integration; results are the same as letting ``step`` prepare first."""
        for c in self._preparing:
            c.prepare()

    def close(self) -> None:
        """Nothing to release (kept for the bank interface)."""


def shared_node_times(controllers: Sequence) -> np.ndarray | None:
    """The shooting-node times [s] (N + 1,) all ``controllers`` share, None if they differ (a
    preview needs one grid) or have none."""
    grids = [np.asarray(c.spec.node_times(), float) for c in controllers
             if hasattr(getattr(c, "spec", None), "node_times")]
    if not grids or len(grids) < len(controllers):
        return None
    first = grids[0]
    return first if all(g.shape == first.shape and np.array_equal(g, first) for g in grids) else None


def _pack(t: float, meas: np.ndarray, p: np.ndarray, preview: np.ndarray | None) -> bytes:
    """One sample's message to a worker: [t, p columns, preview nodes, preview columns, meas
    columns, meas, p, preview] (meas: every column the loop sends, ``MEAS_LABELS`` or its first
    few)."""
    nodes, cols = (0, 0) if preview is None else preview.shape[1:]
    parts = [[t, p.shape[1], nodes, cols, meas.shape[1]], meas.ravel(), p.ravel()]
    if preview is not None:
        parts.append(preview.ravel())
    return np.concatenate(parts).tobytes()


def _unpack(a: np.ndarray, n: int) -> tuple[float, np.ndarray, np.ndarray, np.ndarray | None]:
    """``_pack`` undone for a bank of ``n`` units: t, meas (n, n_meas), p (n, n_p), preview
    (n, nodes, columns) or None."""
    n_p, nodes, cols, n_meas = int(a[1]), int(a[2]), int(a[3]), int(a[4])
    i = 5 + n_meas * n
    meas = a[5:i].reshape(n, n_meas)
    p = a[i:i + n_p * n].reshape(n, n_p)
    preview = a[i + n_p * n:].reshape(n, nodes, cols) if nodes else None
    return float(a[0]), meas, p, preview


def _worker(conn, params: ParameterSet, names: list[str], weights: str,  # noqa: ANN001
            masses: list[tuple[float, float]], solver_log: str | None = None) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if solver_log is not None:  # the parent's log file (``c_output.to_file``) for its C output
        c_output.set_sink(solver_log)
    try:
        bank = LocalBank(params, names, weights, masses)
        conn.send(("ready", bank.I_nom, bank.U_nom, bank.compile_seconds, bank.build_seconds,
                   bank.configs(weights), bank.node_times))
    except Exception as exc:  # noqa: BLE001 - reported to the main process
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
        return
    n = bank.n
    while True:
        msg = conn.recv_bytes()
        if not msg:
            break
        a = np.frombuffer(msg, dtype=float)
        if np.isnan(a[0]):
            bank.reset()
            conn.send_bytes(b"ok")
            continue
        t, meas, p, preview = _unpack(a, n)
        U, stats = bank.step(t, meas, p, preview)
        conn.send_bytes(np.concatenate([U, stats.ravel()]).tobytes())
        bank.prepare()  # off the critical path: the main process integrates the plant meanwhile
    c_output.forward()
    conn.close()


class ProcessBank:
    """The units' controllers split over worker processes (contiguous blocks of units).

    Parameters
    ----------
    params, names, weights, masses
        As for ``LocalBank`` (``names`` and ``masses`` for all units).
    n_workers : int
        Worker processes (>= 1; 2 on a 2-core machine).

    Attributes
    ----------
    node_times : numpy.ndarray, shape (N + 1,), or None
        As ``LocalBank.node_times``, over all workers.
    """

    def __init__(self, params: ParameterSet, names: Sequence[str], weights: str,
                 masses: Sequence[tuple[float, float]] | None = None, n_workers: int = 2) -> None:
        if n_workers < 1:
            raise ValueError(f"n_workers must be >= 1, got {n_workers}")
        n = len(names)
        masses = list(masses or [(params.vehicle.m1, params.vehicle.m2)] * n)
        edges = np.linspace(0, n, n_workers + 1).round().astype(int)
        self.blocks = [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:], strict=True)
                       if b > a]
        ctx = mp.get_context("spawn")
        self.conns, self.procs = [], []
        t0 = time.perf_counter()
        for blk in self.blocks:
            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_worker, args=(child, params, list(names[blk]), weights,
                                                     masses[blk], c_output.sink_path()),
                               daemon=True)
            proc.start()
            child.close()
            self.conns.append(parent)
            self.procs.append(proc)
        self.n = n
        self.I_nom = np.empty(n)
        self.U_nom = np.empty(n)
        self.compile_seconds = 0.0
        self._configs: list[dict] = []
        grids = []
        try:
            for blk, conn in zip(self.blocks, self.conns, strict=True):
                msg = conn.recv()
                if msg[0] != "ready":
                    raise RuntimeError(f"controller worker failed: {msg[1]}")
                self.I_nom[blk], self.U_nom[blk] = msg[1], msg[2]
                self.compile_seconds += msg[3]
                self._configs += msg[5]
                grids.append(msg[6])
        except BaseException:
            self.close()
            raise
        self.build_seconds = time.perf_counter() - t0
        same = all(g is not None and np.array_equal(g, grids[0]) for g in grids)
        self.node_times = grids[0] if grids and same else None

    def configs(self, weights: str) -> list[dict]:
        """Per-unit controller configuration (gathered from the workers)."""
        return list(self._configs)

    def reset(self) -> None:
        """Reset every worker's controllers before a run."""
        for i, conn in enumerate(self.conns):
            self._send(i, conn, np.array([np.nan]).tobytes())
        for i, conn in enumerate(self.conns):
            self._recv(i, conn)

    def _send(self, i: int, conn, data: bytes) -> None:  # noqa: ANN001
        try:
            conn.send_bytes(data)
        except (OSError, ValueError):
            raise self._lost(i) from None

    def _recv(self, i: int, conn) -> bytes:  # noqa: ANN001
        try:
            return conn.recv_bytes()
        except (EOFError, OSError):
            raise self._lost(i) from None

    def _lost(self, i: int) -> WorkerLostError:
        """The error for worker ``i``, whose pipe broke: which units, which process, its end."""
        proc, blk = self.procs[i], self.blocks[i]
        proc.join(timeout=1.0)
        code = proc.exitcode
        if code is None:
            end = "its pipe closed while it still runs"
        elif code < 0:
            end = f"killed by {signal.Signals(-code).name}"
        else:
            end = f"exit code {code}"
        return WorkerLostError(f"controller worker {i + 1} of {len(self.procs)} (units {blk.start}-"
                          f"{blk.stop - 1}, pid {proc.pid}) ended during the run ({end})")

    def step(self, t: float, meas: np.ndarray, p: np.ndarray, preview: np.ndarray | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
        """As ``LocalBank.step`` for all units; the blocks solve in parallel."""
        for i, (blk, conn) in enumerate(zip(self.blocks, self.conns, strict=True)):
            self._send(i, conn, _pack(t, meas[blk], p[blk],
                                      None if preview is None else preview[blk]))
        U = np.empty(self.n)
        stats = np.empty((self.n, len(STAT_LABELS)))
        k = len(STAT_LABELS)
        for i, (blk, conn) in enumerate(zip(self.blocks, self.conns, strict=True)):
            a = np.frombuffer(self._recv(i, conn), dtype=float)
            m = blk.stop - blk.start
            U[blk] = a[:m]
            stats[blk] = a[m:].reshape(m, k)
        return U, stats

    def close(self) -> None:
        """Stop the workers (idempotent)."""
        for conn in self.conns:
            try:
                conn.send_bytes(b"")
            except (OSError, ValueError):
                pass
        for proc in self.procs:
            proc.join(timeout=5)
            if proc.is_alive():
                proc.terminate()
        for conn in self.conns:
            conn.close()
        self.conns, self.procs = [], []


def controller_bank(params: ParameterSet, names: Sequence[str], weights: str, *,
                    masses: Sequence[tuple[float, float]] | None = None,
                    n_workers: int = 2) -> LocalBank | ProcessBank:
    """``LocalBank`` for ``n_workers = 0``, else a ``ProcessBank`` with that many workers."""
    if n_workers == 0:
        return LocalBank(params, names, weights, masses)
    return ProcessBank(params, names, weights, masses, n_workers=n_workers)
