"""The NMPC controller: one acados solver, warm started by shifting, with failure handling.

Per sample ``step(t, x_meas, p)``:

1. sanitise the measurement (NaN/inf -> the prediction, outside the validity box -> clipped);
2. set the initial-state constraint and the parameters: the guideway (held over the horizon, or,
   with a preview, one value per shooting node: ``step(..., preview=P)``) and, with an estimator
   that gives them, the disturbance force and its offset-free targets (the same at every stage);
3. warm start: the last good plan shifted by the samples since it was computed (on a non-uniform
   grid: interpolated at the node times moved on by the elapsed time);
4. solve (SQP); on success apply u_0, else the next input of the shifted plan, and after
   ``fallback_after`` consecutive failures the baseline (see ``fallback.py``);
5. record status, SQP iterations, time_tot, time_qp, time_lin and the wall time of the call.

Stage-wise guideway (``preview``, shape (N + 1, 2): [d_gw_k, d_gw_dot_k], see
``guideway.preview``, or (N + 1, 4) with the local part [d_local_k, d_local_dot_k] of a shared
car body, or (N + 1, 5) with a gap offset as well): the entries of those labels in stage k's
parameters take row k, the others stay those of ``p``, except the body reference ``dz2_ref``
(``maglev.vehicle.control_model.PREVIEW_PARAMETERS``): with ``body_reference = "held"`` it is
d_gw_0 - d_gw_k, so the cost holds the body where it is relative to the guideway at the horizon's
start instead of asking it to follow the guideway ahead. Only what changed is sent: nothing when
the horizon is the one the solver holds, the changed stages one by one when there are at most
``FEW_STAGES`` of them, else all stages in one C call. A non-finite preview is logged
(``nan_parameter``, detail ``preview``) and the guideway held constant for that sample.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from maglev.control.nmpc.fallback import FailureLog
from maglev.control.nmpc.ocp import OcpSpec
from maglev.control.nmpc.solver_io import SolverIO
from maglev.vehicle.control_model import OFFSET_FREE_PARAMETERS


def used_parameters(model) -> np.ndarray:  # noqa: ANN001
    """Mask (n_p,) of the parameters that the model's dynamics, outputs or cost targets depend on."""
    out = ca.vertcat(model.f_expl, model.y, *([] if model.y_offset is None else [model.y_offset]))
    return np.array([ca.depends_on(out, model.p[i]) for i in range(model.p.shape[0])])


FEW_STAGES = 4
"""Changed stages sent one call each; more than this: one all-stages call."""

_MODES = {"nmpc": 0, "shifted": 1, "baseline": 2}
_STAT_KEYS = ("t", "U", "status", "sqp_iter", "time_tot", "time_qp", "time_lin", "wall", "mode")


class NmpcController:
    """NMPC of the paper's eq. 2 on an acados solver.

    Parameters
    ----------
    name : str
        Preset name (``C1M``, ``C2M``, ``C2ML``).
    spec : OcpSpec
        The OCP the solver was built from.
    solver : AcadosOcpSolver
    baseline : object with ``step(t, x, p) -> U``
        Fallback controller.
    fallback_after : int
        Consecutive solver failures before the baseline acts.
    state_box : tuple of numpy.ndarray, shape (nx,) each
        Lower and upper bound of the validity box of the control model's state.
    compile_seconds : float
        Generation + compilation time of the solver (0 when loaded from the cache) [s].
    delta : float
        Sampling period [s]: the time a plan moves on per sample (used on non-uniform grids; on the
        uniform grid the plan shifts by one interval per sample, as in the paper).
    estimator : object with ``measured_labels``, ``state(x_meas, p)``, ``applied(U)``, ``reset()``
        Turns the measurement into the model's state (e.g. ``maglev.control.observer.ControllerState``
        for the unmeasured eddy-current state); None: the measurement is the model's state.
    body_reference : {"held", "guideway"}
        With a preview, the cost's body-position reference: relative to the guideway at the
        horizon's start (``held``) or at each stage (``guideway``: the body asked to follow the
        guideway ahead). Without a preview the two are the same (the paper's cost).
    gap_reference : {"guideway", "local"}
        With a preview that carries a shared body's local part, the cost's gap reference: the
        nominal gap (``guideway``: the magnet asked to follow all of the guideway ahead) or the
        nominal gap plus what the body feels of the increments ahead (``local``: ds_ref =
        d_local_k - (d_gw_k - d_gw_0), the magnet asked to follow only the local part), plus
        the preview's gap offset where it has a fifth column (``VehiclePreview.felt_mean``: the
        felt part that has already arrived, taken up by the gap).

    Attributes
    ----------
    state_labels : tuple of str
        Order of the measurement ``step`` expects (the control model's x, or the estimator's
        ``measured_labels``).
    U_nom, U_min, U_max : float
        Nominal voltage and bounds [V].
    last_state : numpy.ndarray, shape (nx,)
        The control model's state of the last step (measured or estimated, after sanitising).
    last_stats : dict
        ``status``, ``sqp_iter``, ``time_tot``, ``time_qp``, ``time_lin``, ``wall`` [s], ``fallback``
        (bool), ``mode`` (``nmpc``/``shifted``/``baseline``) of the last step.
    log : FailureLog
        Event counters and list.
    """

    def __init__(self, name: str, spec: OcpSpec, solver, baseline, fallback_after: int,
                 state_box: tuple[np.ndarray, np.ndarray], compile_seconds: float = 0.0,
                 build_info=None, delta: float = 1e-3, estimator=None,
                 body_reference: str = "held", gap_reference: str = "guideway") -> None:
        if body_reference not in ("held", "guideway"):
            raise ValueError(f"body_reference must be 'held' or 'guideway', got {body_reference!r}")
        if gap_reference not in ("guideway", "local"):
            raise ValueError(f"gap_reference must be 'guideway' or 'local', got {gap_reference!r}")
        m = spec.model
        self.name = name
        self.estimator = estimator
        self.spec = spec
        self.solver = solver
        self.build_info = build_info
        self.baseline = baseline
        self.compile_seconds = float(compile_seconds)
        self._x_labels = tuple(m.x_labels)
        self.state_labels = tuple(m.x_labels if estimator is None else estimator.measured_labels)
        self.nx = m.nx
        self.N = spec.intervals
        self.dt = spec.dt
        self.U_nom = float(m.U_nom)
        self.U_min = self.U_nom + spec.u_bounds[0]
        self.U_max = self.U_nom + spec.u_bounds[1]
        self.x_nom = np.asarray(m.x_nom, float)
        self.box_lo, self.box_hi = (np.asarray(b, float) for b in state_box)
        self.n_p = m.n_p
        self.io = SolverIO(solver, m.nx, 1, m.n_p)
        self.log = FailureLog(fallback_after)
        self.delta = float(delta)
        self.node_times = spec.node_times()
        self._uniform = spec.uniform
        self._shift_cache: dict[int, tuple] = {}
        self._X_plan = np.zeros((self.N + 1, self.nx))
        self._U_plan = np.zeros((self.N, 1))
        self._p_last = np.full(m.n_p, np.nan)
        self._p = np.zeros(m.n_p)
        used = used_parameters(m)
        self._p_used_idx = tuple(int(i) for i in np.flatnonzero(used))
        self._p_used = used
        self.p_labels = tuple(m.p_labels)
        self._i_gw = np.array([self.p_labels.index(k) for k in ("d_gw", "d_gw_dot")])
        self._i_offsets = np.array([self.p_labels.index(k) for k in OFFSET_FREE_PARAMETERS])
        self._i_body_ref = (self.p_labels.index("dz2_ref") if body_reference == "held"
                            and "dz2_ref" in self.p_labels else None)
        self._i_local = (np.array([self.p_labels.index(k) for k in ("d_local", "d_local_dot")])
                         if "d_local" in self.p_labels else None)
        self.body_reference = body_reference
        self._i_gap_ref = (self.p_labels.index("ds_ref") if gap_reference == "local"
                           and "ds_ref" in self.p_labels and self._i_local is not None else None)
        self.gap_reference = gap_reference
        self._local_given = False
        self._gap_offset = np.zeros(self.N + 1)
        self._P = np.zeros((self.N + 1, m.n_p))
        self._P_sent = np.full((self.N + 1, m.n_p), np.nan)
        self._stagewise = False
        self._estimated = False
        self.last_state = np.array(self.x_nom)
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self, x0: np.ndarray | None = None) -> None:
        """Forget the history and set the plan to rest at ``x0`` (default the equilibrium)."""
        x0 = self.x_nom if x0 is None else np.asarray(x0, float)
        self.io.reset()
        if self.estimator is not None:
            self.estimator.reset()
        self._X_plan[:] = x0
        self._U_plan[:] = 0.0
        self._age = 0          # samples since the plan was computed
        self._have_plan = False
        self._p_last[:] = np.nan
        self._P_sent[:] = np.nan
        self._stagewise = False
        self._gap_offset[:] = 0.0
        self.log.clear()
        self._hist = {k: [] for k in _STAT_KEYS}
        self.last_stats = {"status": 0, "sqp_iter": 0, "time_tot": 0.0, "time_qp": 0.0,
                           "time_lin": 0.0, "wall": 0.0, "fallback": False, "mode": "nmpc"}

    # ------------------------------------------------------------------ helpers
    def _shift_weights(self, age: int) -> tuple:
        """Interpolation of a non-uniform plan at the node times moved on by ``age`` samples:
        (i, w) for states (x_new[j] = (1 - w_j) x[i_j] + w_j x[i_j + 1]) and the interval index of
        each input (held piecewise constant)."""
        if age not in self._shift_cache:
            tau = self.node_times
            t_new = np.minimum(tau + age * self.delta, tau[-1])
            i = np.clip(np.searchsorted(tau, t_new, side="right") - 1, 0, self.N - 1)
            w = np.clip((t_new - tau[i]) / (tau[i + 1] - tau[i]), 0.0, 1.0)[:, None]
            iu = np.clip(np.searchsorted(tau, t_new[:-1], side="right") - 1, 0, self.N - 1)
            self._shift_cache[age] = (i, w, iu)
        return self._shift_cache[age]

    def _shifted(self, rows: np.ndarray, age: int) -> np.ndarray:
        if age <= 0:
            return rows
        if not self._uniform:
            i, w, iu = self._shift_weights(age)
            if rows.shape[0] == self.N + 1:
                return (1.0 - w) * rows[i] + w * rows[i + 1]
            return rows[iu]
        out = np.empty_like(rows)
        n = rows.shape[0]
        a = min(age, n - 1)
        out[: n - a] = rows[a:]
        out[n - a:] = rows[-1]
        return out

    def _sanitise(self, t: float, x: np.ndarray) -> np.ndarray:
        if np.all((x >= self.box_lo) & (x <= self.box_hi)):  # the usual case; NaN fails it
            return x
        if not np.all(np.isfinite(x)):
            bad = ~np.isfinite(x)
            pred = self._shifted(self._X_plan, self._age)[0]
            x = np.where(bad, pred, x)
            self.log.record(t, "nan_measurement",
                            ", ".join(self._x_labels[i] for i in np.flatnonzero(bad)))
        if np.any(x < self.box_lo) or np.any(x > self.box_hi):
            out = (x < self.box_lo) | (x > self.box_hi)
            self.log.record(t, "clipped_state",
                            ", ".join(f"{self._x_labels[i]}={x[i]:.4g}" for i in np.flatnonzero(out)))
            x = np.clip(x, self.box_lo, self.box_hi)
        return x

    # ------------------------------------------------------------------ the step
    def step(self, t: float, x_meas: np.ndarray, p: np.ndarray,
             preview: np.ndarray | None = None) -> float:
        """Coil voltage U [V] for the measured state and the guideway parameters.

        Parameters
        ----------
        t : float
            Sample time [s].
        x_meas : numpy.ndarray, shape (len(state_labels),)
            Measured state (``state_labels``; SI deviations): the control model's state, or,
            with an estimator, the mechanical states and the coil current.
        p : numpy.ndarray, shape (2,)
            [d_gw, d_gw_dot] [m, m/s], held constant over the horizon.
        preview : numpy.ndarray, shape (N + 1, 2), (N + 1, 4) or (N + 1, 5), optional
            The guideway per shooting node [d_gw_k, d_gw_dot_k] [m, m/s] (the mean rate over
            interval k; ``stage_parameters`` of ``guideway.preview``) in place of ``p`` held
            over the horizon; four columns add the local part of the guideway ahead
            [d_local_k, d_local_dot_k] [m, m/s] (``guideway.preview.SharedBody``: what the
            car body does not feel), zero with two; a fifth the gap offset [m] added to the
            local gap reference (``gap_reference = "local"``; ignored otherwise).
        """
        t0 = time.perf_counter()
        p = self._sanitise_params(t, p)
        x = self._model_state(x_meas, p)
        full = self._parameters(p)
        return self._control(t, t0, x, full, self._stages(t, full, preview))

    def step_state(self, t: float, x: np.ndarray, p: np.ndarray,
                   preview: np.ndarray | None = None) -> float:
        """As ``step``, but given the control model's own state ``x`` (shape (nx,), model
        coordinates): no estimator runs. For loops on the controller's own model (testbeds,
        cross-checks), where the model state is known."""
        t0 = time.perf_counter()
        p = self._sanitise_params(t, p)
        self._estimated = False
        full = self._parameters(p)
        return self._control(t, t0, np.asarray(x, dtype=float).reshape(self.nx), full,
                             self._stages(t, full, preview))

    def _control(self, t: float, t0: float, x: np.ndarray, p: np.ndarray,
                 P: np.ndarray | None = None) -> float:
        """The SQP step at model state ``x`` (sanitised here) and parameters ``p`` (shape (n_p,)),
        or stage-wise parameters ``P`` (shape (N + 1, n_p)) when given."""
        io = self.io
        x = self._sanitise(t, x)
        self.last_state[:] = x
        io.set_x0(x)
        self._send_parameters(p, P)
        age = self._age
        io.X_init[:] = self._shifted(self._X_plan, age)
        io.U_init[:] = self._shifted(self._U_plan, age)
        io.X_init[0] = x
        io.write_guess()
        status = io.solve()
        if status == 0:
            io.read_solution()
            self._X_plan[:] = io.X
            self._U_plan[:] = io.U
            self._age = 1
            self._have_plan = True
            self.log.solver_ok(t)
            u, mode = float(self._U_plan[0, 0]), "nmpc"
        else:
            u, mode = self._after_failure(t, status, x, p, age)
        U = self._apply(self.U_nom + u)
        self._record(t, t0, U, status, mode)
        return U

    # ------------------------------------------------------------------ step helpers
    def _model_state(self, x_meas: np.ndarray, p: np.ndarray) -> np.ndarray:
        """The control model's state from the measurement (``state_labels``): the measurement
        itself, or the estimator's reconstruction of the unmeasured electrical state."""
        x_meas = np.asarray(x_meas, dtype=float).reshape(len(self.state_labels))
        self._estimated = self.estimator is not None
        return x_meas if self.estimator is None else self.estimator.state(x_meas, p)

    def _apply(self, U: float) -> float:
        """``U`` [V] clipped to the bounds, and told to the estimator as the applied voltage."""
        U = min(max(U, self.U_min), self.U_max)
        if self._estimated:
            self.estimator.applied(U)
        return U

    def _parameters(self, p: np.ndarray) -> np.ndarray:
        """The solver's parameters (n_p,): the guideway ``p`` (2,) and zeros, or, with an
        estimator of the guideway and the disturbance (``maglev.control.estimation``), its
        ``guideway()`` and ``offset_parameters()``."""
        full = self._p
        full[self._i_gw] = p
        if self._estimated and hasattr(self.estimator, "offset_parameters"):
            full[self._i_gw] = self.estimator.guideway()
            full[self._i_offsets] = self.estimator.offset_parameters()
        return full

    def _stages(self, t: float, p: np.ndarray, preview: np.ndarray | None) -> np.ndarray | None:
        """Stage-wise parameters (N + 1, n_p): ``p`` in every row, the guideway entries from
        ``preview`` (N + 1, 2), its local part [d_local, d_local_dot] from columns 2-3 when it
        has four or five (the fifth a gap offset, kept for ``_shape_references``), and the
        references it moves (``_shape_references``); None without a preview or for a
        non-finite one (logged as ``nan_parameter``)."""
        if preview is None:
            return None
        pv = np.asarray(preview, dtype=float)
        cols = (2, 4, 5) if self._i_local is not None else (2,)
        if pv.ndim != 2 or pv.shape[0] != self.N + 1 or pv.shape[1] not in cols:
            raise ValueError(f"{self.name}: preview needs shape ({self.N + 1}, "
                             f"{' or '.join(map(str, cols))}), got {pv.shape}")
        if not np.all(np.isfinite(pv)):
            self.log.record(t, "nan_parameter", "preview")
            return None
        P = self._P
        P[:] = p
        P[:, self._i_gw] = pv[:, :2]
        self._local_given = pv.shape[1] >= 4
        if self._local_given:
            P[:, self._i_local] = pv[:, 2:4]
        self._gap_offset[:] = pv[:, 4] if pv.shape[1] == 5 else 0.0
        self._shape_references(P)
        return P

    def _shape_references(self, P: np.ndarray) -> None:
        """The references a preview moves, in the stage-wise parameters ``P`` (N + 1, n_p), in
        place: with ``body_reference = "held"`` dz2_ref = d_gw_0 - d_gw_k; with ``gap_reference
        = "local"`` and a preview that carries the local part, ds_ref = d_local_k - (d_gw_k -
        d_gw_0) plus the preview's gap offset (a preview without a local part, e.g. the map's,
        keeps the nominal gap)."""
        d = P[:, self._i_gw[0]]
        if self._i_body_ref is not None:
            P[:, self._i_body_ref] = d[0] - d
        if self._i_gap_ref is not None and self._local_given:
            P[:, self._i_gap_ref] = P[:, self._i_local[0]] - (d - d[0]) + self._gap_offset

    def _send_parameters(self, p: np.ndarray, P: np.ndarray | None = None) -> None:
        """Send ``p`` to every stage, or the stage-wise ``P``, where it differs from what the
        solver holds in an entry the model uses."""
        if P is None:
            if self._stagewise or self._params_changed(p):
                self.io.set_params(p)
                self._p_last[:] = p
                self._stagewise = False
            return
        if not self._stagewise:
            self.io.set_params(P)
            self._P_sent[:] = P
            self._p_last[:] = np.nan
            self._stagewise = True
            return
        used = self._p_used
        changed = np.flatnonzero((P[:, used] != self._P_sent[:, used]).any(axis=1))
        if changed.size == 0:
            return
        if changed.size <= FEW_STAGES:
            for k in changed:
                self.io.set_stage_params(int(k), P[k])
            self._P_sent[changed] = P[changed]
        else:
            self.io.set_params(P)
            self._P_sent[:] = P

    def invalidate_parameters(self) -> None:
        """Forget which parameters the solver holds: the next solve sends them again (call it
        after writing parameters to the solver directly)."""
        self._p_last[:] = np.nan
        self._P_sent[:] = np.nan
        self._stagewise = False

    def _params_changed(self, p: np.ndarray) -> bool:
        """Whether ``p`` differs from the solver's parameters in an entry the model uses (the
        others, e.g. d_gw of a model that sees only d_gw_dot, are not worth 2 (N + 1) C calls)."""
        last = self._p_last
        return any(p[i] != last[i] for i in self._p_used_idx)

    def _sanitise_params(self, t: float, p: np.ndarray) -> np.ndarray:
        """p as a finite (2,) array; non-finite entries replaced by the last good ones (logged)."""
        p = np.asarray(p, dtype=float).reshape(2)
        if not np.all(np.isfinite(p)):
            self.log.record(t, "nan_parameter")
            p = np.where(np.isfinite(p), p, np.nan_to_num(self._p_last[:2], nan=0.0))
        return p

    def _after_failure(self, t: float, status: int, x: np.ndarray, p: np.ndarray,
                       age: int) -> tuple[float, str]:
        """Input u [V] and mode after a failed solve: the shifted plan's next input, or the
        baseline once ``fallback_after`` failures came in a row."""
        use_baseline = self.log.solver_failed(t, status)
        self.io.reset()
        self._age = age + 1
        if use_baseline:
            x_base = x if self.estimator is None else self.estimator.baseline_input(x)
            return float(self.baseline.step(t, x_base, p)) - self.U_nom, "baseline"
        return float(self._U_plan[min(max(age, 0), self.N - 1), 0]), "shifted"

    def _record(self, t: float, t0: float, U: float, status: int, mode: str) -> None:
        """Fill ``last_stats`` from the solver's statistics and append them to the history."""
        io = self.io
        st = self.last_stats
        st["status"] = status
        st["sqp_iter"] = io.sqp_iter()
        st["time_tot"] = io.stat(b"time_tot")
        st["time_qp"] = io.stat(b"time_qp")
        st["time_lin"] = io.stat(b"time_lin")
        st["fallback"] = mode == "baseline"
        st["mode"] = mode
        st["wall"] = time.perf_counter() - t0
        h = self._hist
        for key, val in (("t", t), ("U", U), ("status", status), ("sqp_iter", st["sqp_iter"]),
                         ("time_tot", st["time_tot"]), ("time_qp", st["time_qp"]),
                         ("time_lin", st["time_lin"]), ("wall", st["wall"]), ("mode", _MODES[mode])):
            h[key].append(val)

    # ------------------------------------------------------------------ results
    def history(self) -> dict[str, np.ndarray]:
        """Per-step records since ``reset`` as arrays: ``t`` [s], ``U`` [V], ``status``, ``sqp_iter``,
        ``time_tot``, ``time_qp``, ``time_lin``, ``wall`` [s], ``mode`` (0 nmpc, 1 shifted plan,
        2 baseline)."""
        return {k: np.asarray(v) for k, v in self._hist.items()}

    @property
    def guideway(self) -> float:
        """d_gw [m] at the magnet the last ``step`` used: the loop's p[0], or its estimator's
        estimate (what a guideway preview learns from this unit)."""
        return float(self._p[0])

    @property
    def counts(self) -> dict[str, int]:
        """Event counters (``solver_failure``, ``fallback_steps``, ``nan_measurement``, ...)."""
        return dict(self.log.counts)

    def predicted_trajectory(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The last good plan: times from its start [s] (N + 1,), states (N + 1, nx), voltages U [V]
        (N,)."""
        t = self.node_times.copy()
        return t, self._X_plan.copy(), self.U_nom + self._U_plan[:, 0].copy()
