"""Real-time iterations (SQP_RTI) with the preparation phase off the critical path.

One Gauss-Newton SQP iteration per sample, split as acados does it (``rti_phase``):

* **preparation** (``rti_phase = 1``): linearise dynamics and cost at the warm start (the last plan
  moved on by one sample) with the guideway parameters predicted for the next sample; builds the QP
  matrices. It needs nothing of the next measurement, so it runs after the input of the current
  sample has been applied, in the idle time up to the next sample.
* **feedback** (``rti_phase = 2``): set the measured initial state, solve the prepared QP, return
  u_0. Only this phase is on the critical path between measurement and input.

``RtiController.step`` does the feedback; ``prepare`` does the preparation for the next sample.
A loop may call ``prepare()`` right after ``step`` returns; if it does not (``maglev.sim`` calls
``step`` only), the next ``step`` runs it first, timed separately from the feedback, and feeds it
only what was known after the previous sample (predicted state and parameters), so the result is
the same as with a separate call. ``last_stats["wall"]`` and ``time_tot`` are those of the
feedback; the preparation's are ``last_stats["prep_wall"]`` and ``prep_time_tot`` and are kept in
``history()`` too.

The parameters (guideway) enter the QP at the preparation: it uses p predicted one sample ahead,
p_pred = [d_gw + delta d_gw_dot, d_gw_dot]; the controller model uses only d_gw_dot, which changes
little within a sample. With a stage-wise guideway (``step(..., preview=P)``) the preparation
uses the horizon moved on by one sample (``advance`` of ``guideway.preview``: on the uniform grid
the rows of P moved up by one, the last position held; a shared car body's local part taken
from the moved horizon's start, where it is zero).
"""

from __future__ import annotations

import time
from ctypes import byref, c_char_p, c_int, c_void_p

import numpy as np

from maglev.control.nmpc.controller import NmpcController
from maglev.guideway import advance

_PREP_KEYS = ("prep_time_tot", "prep_wall")


class RtiController(NmpcController):
    """NMPC with one real-time iteration per sample (same constructor as ``NmpcController``).

    The solver must be built with ``nlp_solver_type = "SQP_RTI"``.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        if self.spec.solver_options.get("nlp_solver_type") != "SQP_RTI":
            raise ValueError(f"{self.name}: RtiController needs an SQP_RTI solver")
        fn = self.solver.shared_lib["ocp_nlp_solver_opts_set"]  # own handle: own argtypes
        fn.argtypes = [c_void_p, c_void_p, c_char_p, c_void_p]
        cfg, opts = self.solver.nlp_config, self.solver.nlp_opts
        phases = {1: c_int(1), 2: c_int(2)}
        refs = {k: byref(v) for k, v in phases.items()}

        def set_phase(_field: str, value: int) -> None:
            fn(cfg, opts, b"rti_phase", refs[value])

        self._phases = phases  # keep the ints alive
        self._set_phase = set_phase

    def reset(self, x0: np.ndarray | None = None) -> None:
        """Forget the history; the next ``step`` prepares from rest at ``x0``."""
        super().reset(x0)
        self._prepared = False
        self._pending_read = False
        self._p_pred = np.zeros(self.n_p)
        self._P_now: np.ndarray | None = None
        self._P_pred: np.ndarray | None = None
        self._prep_hist = {k: [] for k in _PREP_KEYS}
        self.last_stats.update(prep_time_tot=0.0, prep_wall=0.0)

    # ------------------------------------------------------------------ preparation
    def prepare(self, shift: bool = True) -> None:
        """Preparation phase for the next sample (off the critical path).

        Parameters
        ----------
        shift : bool
            Move the last plan on by the samples since it was computed (normal use). False keeps
            it in place: repeated ``prepare(False)``/``step`` at a fixed state are SQP iterations
            on one OCP (used to check that RTI converges to the SQP solution).
        """
        t0 = time.perf_counter()
        io = self.io
        if self._pending_read:
            io.read_solution()
            self._X_plan[:] = io.X
            self._U_plan[:] = io.U
            self._pending_read = False
        age = self._age if shift else 0
        io.X_init[:] = self._shifted(self._X_plan, age)
        io.U_init[:] = self._shifted(self._U_plan, age)
        io.write_guess()
        if self._P_now is not None:  # the last feedback's horizon, moved on by one sample
            P_pred, self._P_now = self._P_now, None
            if shift:
                P_pred[:, self._i_gw] = advance(P_pred[:, self._i_gw], self.node_times, self.delta)
                if self._i_local is not None:  # increments from the moved horizon's start
                    local = advance(P_pred[:, self._i_local], self.node_times, self.delta)
                    local[:, 0] -= local[0, 0]
                    P_pred[:, self._i_local] = local
                self._shape_references(P_pred)
            self._P_pred = P_pred
        self._send_parameters(self._p_pred, self._P_pred)
        self._set_phase("rti_phase", 1)
        io.solve()
        self._prep_time_tot = io.stat(b"time_tot")
        self._prepared = True
        if not shift:
            self._age = 0
        self._prep_wall = time.perf_counter() - t0

    # ------------------------------------------------------------------ feedback
    def step(self, t: float, x_meas: np.ndarray, p: np.ndarray,
             preview: np.ndarray | None = None) -> float:
        """Coil voltage U [V] from the feedback phase (see ``NmpcController.step`` for the
        arguments). Runs ``prepare()`` first, timed separately, if the loop did not."""
        if not self._prepared:
            self.prepare()
        t0 = time.perf_counter()
        p = self._sanitise_params(t, p)
        x = self._model_state(x_meas, p)
        full = self._parameters(p)
        return self._control(t, t0, x, full, self._stages(t, full, preview))

    def _control(self, t: float, t0: float, x: np.ndarray, p: np.ndarray,
                 P: np.ndarray | None = None) -> float:
        """The feedback phase at model state ``x`` (``step_state`` without a preparation runs
        ``prepare()`` first, timed separately). The parameters ``p`` (or stage-wise ``P``) are
        those of this sample: they enter the next preparation, moved on by one sample."""
        if not self._prepared:
            self.prepare()
            t0 = time.perf_counter()
        io = self.io
        x = self._sanitise(t, x)
        self.last_state[:] = x
        io.set_x0(x)
        self._set_phase("rti_phase", 2)
        status = io.solve()
        age = self._age
        if status == 0:
            u, mode = io.read_u0(), "nmpc"
            self._pending_read = True
            self._age = 1
            self._have_plan = True
            self.log.solver_ok(t)
        else:
            u, mode = self._after_failure(t, status, x, p, age)
        self._prepared = False
        self._p_pred[:] = p
        self._p_pred[0] = p[0] + self.delta * p[1]
        # this sample's horizon; ``prepare`` moves it on by one sample (off the critical path)
        self._P_now = None if P is None else P.copy()
        if P is None:
            self._P_pred = None
        U = self._apply(self.U_nom + u)
        self._record(t, t0, U, status, mode)
        st = self.last_stats
        st["prep_time_tot"] = getattr(self, "_prep_time_tot", 0.0)
        st["prep_wall"] = getattr(self, "_prep_wall", 0.0)
        for key in _PREP_KEYS:
            self._prep_hist[key].append(st[key])
        return U

    def history(self) -> dict[str, np.ndarray]:
        """As ``NmpcController.history`` plus ``prep_time_tot`` and ``prep_wall`` [s]: the
        preparation that preceded each feedback."""
        out = super().history()
        out.update({k: np.asarray(v) for k, v in self._prep_hist.items()})
        return out

    def predicted_trajectory(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The last plan (read from the solver if the preparation has not yet done so)."""
        if self._pending_read:
            self.io.read_solution()
            self._X_plan[:] = self.io.X
            self._U_plan[:] = self.io.U
            self._pending_read = False
        return super().predicted_trajectory()
