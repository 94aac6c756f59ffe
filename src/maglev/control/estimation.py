"""State and disturbance estimation of one control unit from its sensors: an extended Kalman filter
on the controller's own model, augmented with the guideway and the disturbances.

What a unit measures (``MEASURED``, SI, absolute values):

    s           gap sensor [m]
    z1ddot      magnet (chassis) accelerometer [m/s^2], z down, gravity removed
    I           coil current [A]
    deflection  secondary-suspension deflection z2 - z1 [m] (air-spring height sensor)
    z2ddot      car-body accelerometer above the unit [m/s^2]

A single-mass controller (C1M) has no car body in its model and uses the first three.

The filter's state is the control model's x (mechanical states, electrical states) followed by

    d_gw, d_gw_dot   the guideway at the magnet [m, m/s] (the controller's p[0:2])
    F_d              an unknown downward force on the magnet [N]: a load mismatch, a force error of
                     the magnet model, (single mass) the suspension's dynamic force
    b1 (, b2, b3)    the biases of the magnet (and car-body) accelerometer [m/s^2] (and of the
                     deflection sensor [m])

with the model's own dynamics for x (F_d entering the magnet's equation as in
``maglev.vehicle.two_mass``) and, for the rest, stochastic models in continuous time:

    d_gw'     = d_gw_dot
    d_gw_dot' = -omega_g^2 d_gw - 2 zeta_g omega_g d_gw_dot + w_g,   E[w_g w_g] = q_g delta(t)
    F_d'      = w_F,                                              q_F
    b_i'      = w_b,                                              q_b

The guideway is a stationary band process (a damped oscillator driven by white noise, std
sqrt(q_g / (4 zeta_g omega_g^3))), which is what makes the filter detectable: a vehicle drifting
up at constant speed over a guideway that drifts along reads the same on every sensor (only
relative positions and accelerations are measured), and only the guideway's boundedness (it is
fixed to the ground) tells the two apart. A leaky random walk of the rate alone (first order) was
too weak for that: it left a constant 14 mm/s error on every velocity after 2 s of the ride.

Consider covariance: the gap sensor's offset bs is observable by nothing (the controllers hold
the measured gap), the current sensor's bI only weakly (through the coil's voltage equation).
Neither is a state: estimated, bI ran away in the 48-unit vehicle's start-up transient (-6.7 A in
30 ms, levitation lost); as Schmidt consider states (covariance carried, gain rows zero) the
estimated force F_d became unbiased while the estimated current stayed 0.05 A high, which gave
the controller's model a 150 N force excess and the gap a +20 um offset. The filter therefore
ignores them, as before (its F_d absorbs bI's force, consistently with the current it reads),
and carries beside its own covariance P the true error covariance of this filter when the
readings carry constant offsets of std ``consider_std`` (a consider analysis): the state
[truth - estimate; bs; bI], propagated with [A, 0; 0, I] and corrected with the filter's own
gain [K; 0] and the measurement matrix [H, D] (D puts bs on the gap row, bI on the current row),
Joseph form (exact for any gain). The estimate and the gain are the filter's; only this covariance differs
from P, and the NEES against the truth is taken with it (``consider=False``: with P).

Accelerometers as inputs (``FilterTuning.magnet_acceleration_psd``, ``body_acceleration_psd``;
``[estimation] magnet_motion``, ``body_motion``): in the model form the magnet's and the body's
velocities follow the control model's force balance (white ``velocity_psd`` for what it misses),
and each accelerometer reads that model's acceleration. An accelerometer then corrects the
states the force balance depends on, never the model's own error, so the velocities' random
walk is held only by positions: the deflection sensor's (z2 - z1) and the gap's. On the 48-unit
vehicle that made the deflection sensor's noise (0.05 mm) the largest part of every unit's
voltage between 5 and 500 Hz, through the estimated magnet and body velocities, whatever the
process noise (``benchmarks/estimator_noise_paths.py``). As inputs, the readings drive the
velocities directly (z1dot' = z1ddot_meas - b1, z2dot' = z2ddot_meas - b2; whatever moves the
magnet or the body: the magnet's vibration on its chassis, the other units through the shared
body), so above a few hertz position follows from the accelerometers, and the deflection and gap
only correct the slow drift and the biases. Each reading stays a measurement of the force
balance as well (with its ``acceleration_model_std``): that is what still estimates F_d and ties
the body's height to its spring (without it dz2 and the deflection sensor's bias b3 are one
unobservable sum). The reading's noise then enters twice; the filter ignores that correlation,
which is the sensor's variance against the model error's (0.24 % of the magnet row's variance,
2 % of the body's at the defaults).

Discretisation: the applied voltage is held over the sample, RK4 with the control model's step
limit (the fast coil mode of the eddy-current magnet needs 2 steps per 1 ms), the Jacobian by
algorithmic differentiation of that RK4 map, the process noise Q_d by Van Loan's block exponential
at the equilibrium (constant). Measurement noise R from the sensors' noise and resolution.
Correction in Joseph form. The whole step (prediction, Jacobians, covariance, correction) is one
CasADi function compiled to C (``maglev._util.native``): a few tens of microseconds per sample.

Offset-free control (``OffsetFreeTarget``): for the estimated F_d the steady state with the gap at
s_nom needs the coil current I_s that carries (m1 + m2) g + F_d; the controller's cost references
move to it (p[3:5] = [I_s - I_nom, R I_s - U_nom]) and its model carries F_d (p[2]), so a constant
load mismatch leaves no steady gap error.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.linalg import expm, solve_discrete_are

from maglev._util.native import compile_function
from maglev._util.rk4 import rk4_step
from maglev.config import SensorsParams
from maglev.control.observer import AppliedVoltage, baseline_state
from maglev.vehicle import ControlModel
from maglev.vehicle.control_model import OFFSET_FREE_PARAMETERS, PARAMETER_LABELS

MEASURED = SensorsParams.SIGNALS
"""What a control unit measures, in this order (the columns of ``maglev.sim.sensors``)."""

MEASURED_KEYS = SensorsParams.KEYS
"""The loops' names of the sensed signals (beside the true ones in the measurement)."""

CONSIDER_LABELS = ("bs", "bI")
"""The sensor offsets of the consider covariance (gap [m], current [A]): in
``ExtendedKalmanFilter.P_consider`` after the filter's states, never in its estimate."""

_INPUT_STATES = {"z1ddot": ("z1dot", "b1"), "z2ddot": ("z2dot", "b2")}
"""An accelerometer read as an input: the velocity it drives and the bias it carries."""

NEES_LABELS = ("ds", "dz2", "z1dot", "z2dot", "dI", "d_gw_dot")
"""States whose truth a simulation knows in the controller's coordinates: the NEES is taken over
these (the eddy state, F_d and the biases have no plant counterpart of the same definition)."""


@dataclass(frozen=True)
class FilterTuning:
    """Process-noise model of the filter (continuous-time spectral densities, SI).

    Attributes
    ----------
    guideway_accel_psd : float
        q_g of the white noise driving the guideway rate [m^2/s^3].
    guideway_frequency : float
        omega_g / (2 pi) of the guideway model [Hz].
    guideway_damping : float
        zeta_g of the guideway model [-].
    force_psd : float
        q_F of the disturbance force's random walk [N^2/s].
    bias_psd : float
        q_b of the accelerometer biases' random walk [m^2/s^5].
    deflection_bias_psd : float
        The same for the deflection sensor's bias [m^2/s].
    velocity_psd : float
        Model error on the velocities z1dot (and z2dot) [m^2/s^3].
    current_psd : float
        Model error on the coil current [A^2/s]; a second electrical state (eddy current or flux)
        gets the same relative density, scaled by its equilibrium value over I_nom.
    magnet_acceleration_psd, body_acceleration_psd : float or None
        None (default): the magnet (the car body) moves by the control model's force balance,
        with ``velocity_psd`` on its velocity. A value: its acceleration is its accelerometer's
        reading, an input of the prediction (z1dot' = z1ddot_meas - b1, z2dot' = z2ddot_meas -
        b2), and this is the white-noise density on its velocity [m^2/s^3] (the accelerometer's
        noise variance times the sampling period). The reading stays a measurement of the
        force balance too (see the module's "Accelerometers as inputs"). The body's is ignored
        for a single-mass model.
    """

    guideway_accel_psd: float
    guideway_frequency: float
    guideway_damping: float
    force_psd: float
    bias_psd: float
    deflection_bias_psd: float
    velocity_psd: float
    current_psd: float
    magnet_acceleration_psd: float | None = None
    body_acceleration_psd: float | None = None


class AugmentedModel:
    """The filter's model: the control model's x, the guideway, the disturbance force, the biases.

    Parameters
    ----------
    model : ControlModel
        The controller's model (single or two mass, any electrical form).
    tuning : FilterTuning
    delta : float
        Sampling period [s].

    Attributes
    ----------
    labels, units : tuple of str
        The filter's state, ``model.x_labels`` + (d_gw, d_gw_dot, F_d, b1[, b2, b3]).
    measured : tuple of str
        The sensors it corrects with (``MEASURED``, without the car body's for a single-mass
        model).
    inputs : tuple of str
        The accelerometers (of ``measured``) the prediction also reads as inputs:
        ``z1ddot`` with ``tuning.magnet_acceleration_psd``, ``z2ddot`` with
        ``tuning.body_acceleration_psd``; per sample the readings at its start and at its end,
        linear in between.
    n, m : int
        State and measurement dimensions.
    consider_matrix : numpy.ndarray, shape (m, len(CONSIDER_LABELS))
        D: how the sensor offsets of ``CONSIDER_LABELS`` enter the readings (1 on the gap and the
        current rows).
    """

    def __init__(self, model: ControlModel, tuning: FilterTuning, delta: float) -> None:
        self.model = model
        self.tuning = tuning
        self.delta = float(delta)
        two_mass = "dz2" in model.x_labels
        self.two_mass = two_mass
        nx = model.nx
        self.nx = nx
        extra = ("d_gw", "d_gw_dot", "F_d", "b1") + (("b2", "b3") if two_mass else ())
        self.labels = tuple(model.x_labels) + extra
        self.units = (tuple(model.x_units) + ("m", "m/s", "N", "m/s^2")
                      + (("m/s^2", "m") if two_mass else ()))
        body_input = two_mass and tuning.body_acceleration_psd is not None
        magnet_input = tuning.magnet_acceleration_psd is not None
        self.inputs = (("z1ddot",) if magnet_input else ()) + (("z2ddot",) if body_input else ())
        self.measured = MEASURED if two_mass else MEASURED[:3]
        self.n, self.m = len(self.labels), len(self.measured)
        self.index = {name: i for i, name in enumerate(self.labels)}
        sym = type(model.x)
        self.symbol_type = sym
        xa, U, a = sym.sym("xa", self.n), sym.sym("U"), sym.sym("a", len(self.inputs))
        self._xa, self._U, self._a = xa, U, a
        fm = ca.Function("f", [model.x, model.u, model.p], [model.f_expl, model.y])
        given = {"d_gw": xa[nx], "d_gw_dot": xa[nx + 1], "F_d": xa[nx + 2]}  # the rest: zero
        p = ca.vertcat(*[given.get(name, 0.0) for name in PARAMETER_LABELS])
        xdot, y = fm(xa[:nx], U - model.U_nom, p)
        if self.inputs:  # the accelerations as the accelerometers read them, less their biases
            rows = [xdot[i] for i in range(nx)]
            for k, name in enumerate(self.inputs):
                velocity, bias = _INPUT_STATES[name]
                rows[self.index[velocity]] = a[k] - xa[self.index[bias]]
            xdot = ca.vertcat(*rows)
        t = tuning
        w_g = 2.0 * np.pi * t.guideway_frequency
        g_dot = xa[nx + 1]
        g_ddot = -w_g**2 * xa[nx] - 2.0 * t.guideway_damping * w_g * xa[nx + 1]
        self.f = ca.vertcat(xdot, g_dot, g_ddot, ca.DM.zeros(self.n - nx - 2))
        yl = {name: y[i] for i, name in enumerate(model.y_labels)}
        b1 = xa[self.index["b1"]]
        h = [yl["s"], yl["z1ddot"] + b1, yl["I"]]
        if two_mass:
            h += [yl["dz2"] - yl["s"] + xa[self.index["b3"]], yl["z2ddot"] + xa[self.index["b2"]]]
        self.h = ca.vertcat(*h)
        D = np.zeros((self.m, len(CONSIDER_LABELS)))
        D[self.measured.index("s"), 0] = 1.0
        D[self.measured.index("I"), 1] = 1.0
        self.consider_matrix = D
        # continuous process-noise intensities per state
        q = np.zeros(self.n)
        for name in ("z1dot", "z2dot"):
            if name in self.index:
                q[self.index[name]] = t.velocity_psd
        if magnet_input:
            q[self.index["z1dot"]] = t.magnet_acceleration_psd
        if body_input:
            q[self.index["z2dot"]] = t.body_acceleration_psd
        n_mech = nx - model.info["electrical"].n_states
        self.n_mech = n_mech
        q[n_mech:nx] = t.current_psd * self.electrical_scale() ** 2
        q[self.index["d_gw_dot"]] = t.guideway_accel_psd
        q[self.index["F_d"]] = t.force_psd
        q[self.index["b1"]] = t.bias_psd
        if two_mass:
            q[self.index["b2"]] = t.bias_psd
            q[self.index["b3"]] = t.deflection_bias_psd
        self.q = q
        self.rk4_steps = max(1, int(np.ceil(self.delta / model.max_rk4_step - 1e-9)))

    def electrical_scale(self) -> np.ndarray:
        """Each electrical state's equilibrium value over I_nom (1 for the coil current), shape
        (n_electrical,): the factor that carries a current's uncertainty over to it."""
        xm_nom = np.asarray(self.model.info["xm_nom"], float)
        return np.abs(xm_nom) / float(self.model.I_nom)

    def transition(self) -> tuple[ca.SX | ca.MX, ca.SX | ca.MX, ca.SX | ca.MX]:
        """Phi(xa, U, a_start, a_end) over one sample (RK4, the voltage held, the ``inputs``
        linear from their reading at the sample's start to the one at its end), its Jacobian
        dPhi/dxa, and the symbol of [a_start, a_end] (2 len(inputs),)."""
        f = ca.Function("fa", [self._xa, self._U, self._a], [self.f])
        k = len(self.inputs)
        ends = self.symbol_type.sym("a_ends", 2 * k)
        h = self.delta / self.rk4_steps
        x = self._xa

        def a_at(frac: float):  # noqa: ANN202
            return (1.0 - frac) * ends[:k] + frac * ends[k:]

        for j in range(self.rk4_steps):
            f0, f1 = j / self.rk4_steps, (j + 1) / self.rk4_steps
            x = rk4_step(f, x, h, (self._U, a_at(f0)), (self._U, a_at(0.5 * (f0 + f1))),
                         (self._U, a_at(f1)))
        return x, ca.jacobian(x, self._xa), ends

    def linearised(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The sample map at the equilibrium (voltage U_nom, input readings zero):
        A = dPhi/dxa (n, n), G = dPhi/d[a_start, a_end] (n, 2 len(inputs)) and the
        measurement's H = dh/dxa (m, n)."""
        phi, A, ends = self.transition()
        f = ca.Function("lin", [self._xa, self._U, ends],
                        [A, ca.jacobian(phi, ends), ca.jacobian(self.h, self._xa)])
        return tuple(np.asarray(v, float) for v in f(self.nominal(), self.model.U_nom,
                                                      np.zeros(ends.numel())))

    def nominal(self) -> np.ndarray:
        """The filter state at the model's equilibrium (guideway and disturbances zero), (n,)."""
        return np.concatenate([self.model.x_nom, np.zeros(self.n - self.nx)])

    def discrete_process_noise(self) -> np.ndarray:
        """Q_d (n, n) of one sample, Van Loan's block exponential at the equilibrium."""
        A = np.asarray(ca.Function("A", [self._xa, self._U, self._a],
                                   [ca.jacobian(self.f, self._xa)])(
            self.nominal(), self.model.U_nom, np.zeros(len(self.inputs))), float)
        n = self.n
        M = np.zeros((2 * n, 2 * n))
        M[:n, :n] = -A
        M[:n, n:] = np.diag(self.q)
        M[n:, n:] = A.T
        E = expm(M * self.delta)
        Phi = E[n:, n:].T
        Qd = Phi @ E[:n, n:]
        return 0.5 * (Qd + Qd.T)


R_FLOOR = 1e-18
"""Smallest measurement noise variance [SI^2] of the filter."""


class ExtendedKalmanFilter:
    """The EKF of an ``AugmentedModel``, one compiled C function per sample.

    Parameters
    ----------
    aug : AugmentedModel
    R : numpy.ndarray, shape (m,)
        Measurement noise variances of ``aug.measured`` [SI^2] (at least ``R_FLOOR``).
    P0 : numpy.ndarray, shape (n,)
        Initial standard deviations of the filter state [SI].
    consider_std : numpy.ndarray, shape (len(CONSIDER_LABELS),), optional
        Standard deviations of the sensor offsets the filter ignores (gap [m], current [A]) for
        its consider covariance (default zeros: ``P_consider`` is P with zero rows appended).

    Attributes
    ----------
    x : numpy.ndarray, shape (n,)
        The estimate after the last correction (None before the first).
    P : numpy.ndarray, shape (n, n)
        Its covariance (a view of the flat, column-major buffer the compiled step works on).
    P_consider : numpy.ndarray, shape (n + 2, n + 2)
        The covariance of [truth - estimate; bs; bI] when the readings carry the offsets of
        ``consider_std`` (the module's "consider covariance").
    nis : float
        Normalised innovation squared of the last correction.
    """

    def __init__(self, aug: AugmentedModel, R: np.ndarray, P0: np.ndarray,
                 consider_std: np.ndarray | None = None) -> None:
        self.aug = aug
        n, m = aug.n, aug.m
        nc = len(CONSIDER_LABELS)
        # a perfect sensor (no noise, no quantisation) still gets a variance of (1e-9 SI)^2, so
        # that the innovation covariance stays invertible
        self.R = np.maximum(np.asarray(R, float).reshape(m), R_FLOOR)
        self.P0 = np.diag(np.asarray(P0, float).reshape(n) ** 2)
        self.Qd = aug.discrete_process_noise()
        c_std = np.zeros(nc) if consider_std is None else np.asarray(consider_std, float).reshape(nc)
        self.consider_std = c_std
        self.Pc0 = np.zeros((n + nc, n + nc))
        self.Pc0[:n, :n] = self.P0
        self.Pc0[n:, n:] = np.diag(c_std**2)
        sym = aug.symbol_type
        x, U = aug._xa, aug._U
        P = sym.sym("P", n, n)
        Pc = sym.sym("Pc", n + nc, n + nc)
        y, mask = sym.sym("y", m), sym.sym("mask", m)
        phi, A, a_ends = aug.transition()
        # prediction, then the correction at the predicted state
        Pp = A @ P @ A.T + ca.DM(self.Qd)
        hf = ca.Function("h", [x, U], [aug.h, ca.jacobian(aug.h, x)])
        hp, H = hf(phi, U)
        # a missing sample (mask 0) gets a zero row of H: its gain column is exactly zero
        H = ca.diag(mask) @ H
        R_eff = ca.diag(ca.DM(self.R) + (1.0 - mask))
        innov = mask * (y - hp)
        S = H @ Pp @ H.T + R_eff
        K = ca.solve(S, H @ Pp).T
        IKH = ca.DM.eye(n) - K @ H
        Pu = IKH @ Pp @ IKH.T + K @ R_eff @ K.T
        Pu = 0.5 * (Pu + Pu.T)
        xu = phi + K @ innov
        nis = ca.dot(innov, ca.solve(S, innov))
        # consider covariance: [x error; offsets] with the filter's own gain (Joseph form)
        Ac = ca.diagcat(A, ca.DM.eye(nc))
        Qc = ca.DM.zeros(n + nc, n + nc)
        Qc[:n, :n] = ca.DM(self.Qd)
        Pcp = Ac @ Pc @ Ac.T + Qc
        Hc = ca.horzcat(H, ca.diag(mask) @ ca.DM(aug.consider_matrix))
        Kc = ca.vertcat(K, ca.DM.zeros(nc, m))
        IKHc = ca.DM.eye(n + nc) - Kc @ Hc
        Pcu = IKHc @ Pcp @ IKHc.T + Kc @ R_eff @ Kc.T
        Pcu = 0.5 * (Pcu + Pcu.T)
        step = ca.Function("ekf_step", [x, P, Pc, y, mask, U, a_ends], [xu, Pu, Pcu, nis, innov])
        self._step = compile_function(step, folder="estimators")
        self.reset()

    def reset(self) -> None:
        """Forget the estimate: the next ``update`` starts from its measurement."""
        self.x: np.ndarray | None = None
        self._P = self.P0.ravel(order="F").copy()
        self._Pc = self.Pc0.ravel(order="F").copy()
        self.nis = float("nan")
        self.innovation = np.full(self.aug.m, np.nan)

    @property
    def P(self) -> np.ndarray:
        """Covariance of the estimate, shape (n, n)."""
        n = self.aug.n
        return self._P.reshape(n, n, order="F")

    @property
    def P_consider(self) -> np.ndarray:
        """Consider covariance of [truth - estimate; bs; bI], shape (n + 2, n + 2)."""
        k = self.aug.n + len(CONSIDER_LABELS)
        return self._Pc.reshape(k, k, order="F")

    def stationary(self) -> tuple[np.ndarray, np.ndarray]:
        """The gain K (n, m) and the corrected covariance P (n, n) this filter converges to at
        the equilibrium with every reading present (the discrete algebraic Riccati equation of
        ``aug.linearised()``, Qd and R)."""
        A, _, H = self.aug.linearised()
        R = np.diag(self.R)
        Pp = solve_discrete_are(A.T, H.T, self.Qd, R)
        K = np.linalg.solve(H @ Pp @ H.T + R, H @ Pp).T
        IKH = np.eye(self.aug.n) - K @ H
        return K, IKH @ Pp @ IKH.T + K @ R @ K.T

    def start(self, x0: np.ndarray) -> None:
        """Set the estimate to ``x0`` (n,) with the initial covariance."""
        self.x = np.asarray(x0, float).copy()
        self._P = self.P0.ravel(order="F").copy()
        self._Pc = self.Pc0.ravel(order="F").copy()

    def update(self, y: np.ndarray, U_prev: float, a_ends: np.ndarray | None = None
               ) -> np.ndarray:
        """Predict over the last sample (voltage ``U_prev`` [V] held; the model's ``inputs``
        ``a_ends`` = [readings at the sample's start, at its end] (2 len(inputs),), SI) and
        correct with ``y`` (m,); NaN entries of ``y`` are treated as missing. Returns the
        estimate (n,)."""
        y = np.asarray(y, float)
        mask = np.isfinite(y).astype(float)
        a_ends = np.zeros(2 * len(self.aug.inputs)) if a_ends is None else a_ends
        x, P, Pc, nis, innov = self._step(self.x, self._P, self._Pc, np.where(mask > 0, y, 0.0),
                                          mask, U_prev, a_ends)
        self.x, self._P, self._Pc = x, P, Pc
        self.nis, self.innovation = float(nis[0]), innov
        return x


class OffsetFreeTarget:
    """Steady-state targets for an estimated disturbance force F_d on the magnet.

    The coil current I_s that holds (m1 + m2) g + F_d at the nominal gap (the model's static
    characteristic, tabulated once over +-60 % of the load and interpolated), and the voltage
    R I_s that keeps it.

    Parameters
    ----------
    model : ControlModel
    load : float
        Static load (m1 + m2) g of the model [N].
    s_nom : float
        Nominal gap [m].
    """

    def __init__(self, model: ControlModel, load: float, s_nom: float, points: int = 121) -> None:
        el = model.info["electrical"]
        self.F = np.linspace(-0.6, 0.6, points) * load
        self.I = np.array([el.nominal_current(s_nom, load + f) for f in self.F])
        self.I_nom, self.U_nom, self.R = float(model.I_nom), float(model.U_nom), float(el.resistance)
        self._out = np.zeros(3)

    def __call__(self, F_d: float) -> np.ndarray:
        """[F_d, dI_ref, du_ref] (3,) [N, A, V] for disturbance ``F_d`` [N] (clipped to the table)."""
        I_s = float(np.interp(F_d, self.F, self.I))
        out = self._out
        out[0], out[1], out[2] = F_d, I_s - self.I_nom, self.R * I_s - self.U_nom
        return out


class GapIntegral:
    """Slow integral action on the estimated gap error, added to the force the targets are for.

    The disturbance force F_d makes a constant load mismatch offset-free at a steady state. A
    magnet that never comes to rest (the guideway keeps its gap oscillating, 0.3 mm rms in the
    48-unit vehicle) has no steady state: its mean force balances at a mean gap that the
    nonlinear force and the controller's trade-offs set a few hundredths of a millimetre off
    s_nom, unit by unit, and F_d, which explains accelerations, does not see it. This integral
    does: each sample

        F_i <- clip(F_i + delta * K ds_est / T_i, -limit, +limit),   K = 2 load / s_nom

    (K: the magnet's force per metre of gap at the working point), and the controller gets
    F_d + F_i in its model and its targets, so a mean gap error below s_nom (ds < 0) lowers
    the current until the mean estimated gap is s_nom.

    Parameters
    ----------
    load : float
        Static load (m1 + m2) g of the model [N].
    s_nom : float
        Nominal gap [m].
    time_constant : float
        T_i [s], > 0.
    delta : float
        Sampling period [s].
    limit : float
        Bound on |F_i| [N] (anti-windup for the start-up transient).
    """

    def __init__(self, load: float, s_nom: float, time_constant: float, delta: float,
                 limit: float) -> None:
        if not time_constant > 0.0:
            raise ValueError(f"time_constant must be > 0, got {time_constant}")
        self.gain = float(delta) * 2.0 * float(load) / float(s_nom) / float(time_constant)
        self.limit = float(limit)
        self.reset()

    def reset(self) -> None:
        """Back to zero."""
        self.force = 0.0

    def __call__(self, ds: float) -> float:
        """F_i [N] after this sample's estimated gap deviation ``ds`` [m]."""
        self.force = min(max(self.force + self.gain * ds, -self.limit), self.limit)
        return self.force


class KalmanEstimator:
    """What a control unit knows, from its sensors: the controller's state, the guideway and the
    disturbance, each sample (the estimator behind ``NmpcController``'s ``estimator``).

    Parameters
    ----------
    model : ControlModel
        The controller's model.
    ekf : ExtendedKalmanFilter
        Its filter (on ``AugmentedModel(model, ...)``).
    target : OffsetFreeTarget or None
        Offset-free targets from the estimated F_d; None: F_d is estimated but not used (the
        controller's parameters F_d, dI_ref, du_ref stay zero).
    rate_in_horizon : bool
        Hand the estimated guideway rate to the controller (held over the horizon); False (the
        paper's assumption): the controller sees d_gw_dot = 0.
    delay_samples : {0, 1}
        One-sample computation delay (the voltage applied is the previous sample's).
    integral : GapIntegral or None
        Integral action on the estimated gap added to F_d for the targets (needs ``target``).

    Attributes
    ----------
    measured_labels : tuple of str
        The loop's names of the sensed signals this estimator reads (``MEASURED_KEYS``).
    estimate_labels : tuple of str
        Names of ``estimate`` (the filter's state).
    """

    def __init__(self, model: ControlModel, ekf: ExtendedKalmanFilter, *,
                 target: OffsetFreeTarget | None = None, rate_in_horizon: bool = False,
                 delay_samples: int = 0, integral: GapIntegral | None = None) -> None:
        aug = ekf.aug
        self.model, self.ekf, self.target = model, ekf, target
        self.integral = integral if target is not None else None
        self.rate_in_horizon = bool(rate_in_horizon)
        self.measured_labels = MEASURED_KEYS[: aug.m]
        self._i_in = [aug.measured.index(n) for n in aug.inputs]
        self.estimate_labels = aug.labels
        self._applied = AppliedVoltage(delay_samples)
        self._nx = model.nx
        self._i = aug.index
        self._s_nom = float(model.y_ref[0])
        self._xm_nom = np.asarray(model.info["xm_nom"], float)
        self._el = model.info["electrical"]
        self._n_mech = model.nx - self._el.n_states
        self._offsets = np.zeros(len(OFFSET_FREE_PARAMETERS))
        self._gw = np.zeros(2)
        self.reset()

    def reset(self) -> None:
        """Forget the estimate (the next sample starts from its measurement)."""
        self.ekf.reset()
        self._applied.reset()
        if self.integral is not None:
            self.integral.reset()
        self._U_prev: float | None = None
        self._a_prev = np.zeros(len(self._i_in))
        self._offsets[:] = 0.0
        self._gw[:] = 0.0

    def _start(self, y: np.ndarray) -> np.ndarray:
        """A filter state from the first measurement: at rest, gap and current as measured."""
        aug = self.ekf.aug
        x0 = aug.nominal()
        s = y[0] if np.isfinite(y[0]) else self._s_nom
        I = y[2] if np.isfinite(y[2]) else self.model.I_nom
        x0[self._i["ds"]] = s - self._s_nom
        if aug.two_mass and np.isfinite(y[3]):
            x0[self._i["dz2"]] = y[3] + s
        xm = np.asarray(self._el.equilibrium(np.array([s]), np.array([I])), float)[:, 0]
        x0[self._n_mech:self._nx] = xm[len(xm) - self._el.n_states:] - self._xm_nom
        return x0

    def state(self, y_meas: np.ndarray, p: np.ndarray) -> np.ndarray:
        """The controller's state (nx,) from this sample's sensors ``y_meas`` (``measured_labels``,
        SI, absolute). ``p`` (the loop's guideway) is not used: the guideway is estimated. An
        accelerometer read as an input whose reading is missing (NaN) holds its last reading in
        the prediction."""
        y = np.asarray(y_meas, float)
        a = y[self._i_in]
        a = np.where(np.isfinite(a), a, self._a_prev)  # a missing input reading: the last one
        if self.ekf.x is None or self._U_prev is None:
            self.ekf.start(self._start(y))
            xa = self.ekf.x
        else:
            xa = self.ekf.update(y, self._U_prev, np.concatenate([self._a_prev, a]))
        self._a_prev = a
        i = self._i
        self._gw[0] = xa[i["d_gw"]]
        self._gw[1] = xa[i["d_gw_dot"]] if self.rate_in_horizon else 0.0
        if self.target is not None:
            F = float(xa[i["F_d"]])
            if self.integral is not None:
                F += self.integral(float(xa[i["ds"]]))
            self._offsets[:] = self.target(F)
        return xa[: self._nx].copy()

    def guideway(self) -> np.ndarray:
        """[d_gw, d_gw_dot] (2,) the controller is told: the estimate (the rate only with
        ``rate_in_horizon``)."""
        return self._gw

    def offset_parameters(self) -> np.ndarray:
        """[F_d, dI_ref, du_ref] (3,) for the controller's parameters (zeros without a target)."""
        return self._offsets

    def applied(self, U: float) -> None:
        """The voltage [V] just computed (see ``AppliedVoltage`` for the computation delay)."""
        self._U_prev = self._applied(U)

    @property
    def nees_labels(self) -> tuple[str, ...]:
        """The states the NEES of ``report`` is taken over (``NEES_LABELS`` the filter has)."""
        return tuple(n for n in NEES_LABELS if n in self._i)

    @property
    def estimate(self) -> np.ndarray:
        """The filter's state (``estimate_labels``), NaN before the first sample."""
        x = self.ekf.x
        return np.full(self.ekf.aug.n, np.nan) if x is None else x

    def baseline_input(self, x: np.ndarray) -> np.ndarray:
        """The LQR baseline's state at model state ``x`` (``maglev.control.observer.baseline_state``)."""
        return baseline_state(self.model, x)

    def report(self, truth: Mapping[str, float]) -> dict[str, float]:
        """This sample's estimates as results variables (``maglev.sim.results.ESTIMATION_VARIABLES``)
        and the NEES over ``NEES_LABELS`` against ``truth`` (the loop's true values by label).

        Parameters
        ----------
        truth : mapping of str to float
            True ``ds``, ``dz2``, ``z1dot``, ``z2dot``, ``dI``, ``d_gw_dot`` (SI deviations as in
            the controller's state; those missing are left out of the NEES).
        """
        x = self.estimate
        i = self._i
        out = {f"est_{name}": float(x[i[name]]) if name in i else float("nan")
               for name in ("dz2", "z1dot", "z2dot", "d_gw", "d_gw_dot", "F_d", "b1", "b2", "b3")}
        out["est_gap_error"] = float(x[i["ds"]])
        out["est_current"] = float(self.model.I_nom + x[i["dI"]]) if "dI" in i else float("nan")
        out["nees"] = self.nees(truth)
        out["nis"] = self.ekf.nis
        return out

    def nees(self, truth: Mapping[str, float], *, consider: bool = True) -> float:
        """Normalised estimation error squared over the ``nees_labels`` that ``truth`` holds
        (NaN when it holds none, or for a diverged filter's singular covariance), with the
        consider covariance (the sensors' offsets in it; ``consider=False``: the filter's own
        covariance P)."""
        x, i = self.estimate, self._i
        names = [n for n in self.nees_labels if n in truth]
        if not names:
            return float("nan")
        rows = [i[n] for n in names]
        err = np.array([x[i[n]] - truth[n] for n in names])
        try:
            P = self.ekf.P_consider if consider else self.ekf.P
            return float(err @ np.linalg.solve(P[np.ix_(rows, rows)], err))
        except np.linalg.LinAlgError:
            return float("nan")
