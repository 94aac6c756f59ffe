"""A vehicle model as CasADi expressions with labels, units and its equilibrium."""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from maglev.magnet.base import MagnetDynamics, MagnetModel
from maglev.magnet.ideal import QuasiStaticDynamics

GUIDEWAY_PARAMETERS = ("d_gw", "d_gw_dot")
"""The guideway at the magnet as the controller sees it: position [m] and rate [m/s] (p[0:2])."""

OFFSET_FREE_PARAMETERS = ("F_d", "dI_ref", "du_ref")
"""The estimated disturbance and the targets it implies (p[2:5]): an unknown downward force on the
magnet F_d [N] (a load mismatch, a force error of the magnet model), and the shifts of the cost's
current reference dI_ref [A] and input reference du_ref [V] that hold the nominal gap under it
(``maglev.control.estimation.OffsetFreeTarget``). All zero: the paper's controller."""

PREVIEW_PARAMETERS = ("dz2_ref", "d_local", "d_local_dot", "ds_ref")
"""What a preview tells a stage beyond the guideway (p[5:9]).

* ``dz2_ref``: the shift of the cost's body-position reference (output ``dz2``) [m]. dz2 is the
  body relative to the guideway at that stage, so with a guideway given per stage (a preview)
  the paper's cost would ask the body to follow the guideway ahead; with dz2_ref = -(d_gw_k -
  d_gw_0) the body is held where it is relative to the guideway at the horizon's start instead
  (``[preview] body_reference``).
* ``d_local``, ``d_local_dot``: the part of this unit's guideway increment ahead (from node 0)
  that its car body does not feel, and its rate [m, m/s]. On a vehicle whose bodies ride on
  many units, a body moves with the rigid-body fit of all units' motions, not with one unit's
  (``maglev.guideway.preview.SharedBody``); the suspension then acts between the body and
  the magnet less this part (``[preview] vehicle_body = "shared"``).
* ``ds_ref``: the shift of the cost's gap reference (output ``s``) [m]: with a shared body and
  ``[preview] vehicle_gap_reference = "local"``, ds_ref = d_local_k - (d_gw_k - d_gw_0), so the
  magnet is asked to follow only the local part and the gap to take up what the body feels.

All zero: the paper's model and cost (with the guideway held the references agree)."""

PARAMETER_LABELS = GUIDEWAY_PARAMETERS + OFFSET_FREE_PARAMETERS + PREVIEW_PARAMETERS
PARAMETER_UNITS = ("m", "m/s", "N", "A", "V", "m", "m", "m/s", "m")


def model_parameters(symbol_type: type) -> ca.SX | ca.MX:
    """The parameter vector p of a control model, shape (len(PARAMETER_LABELS),)."""
    return symbol_type.sym("p", len(PARAMETER_LABELS))


def full_parameters(p_guideway: np.ndarray, n_p: int = len(PARAMETER_LABELS)) -> np.ndarray:
    """A parameter vector (n_p,) with the guideway ``p_guideway`` = [d_gw, d_gw_dot] and no
    disturbance (the paper's controller: F_d = dI_ref = du_ref = 0)."""
    out = np.zeros(n_p)
    g = np.asarray(p_guideway, dtype=float).ravel()
    out[: g.size] = g
    return out


def cost_offset(p: ca.SX | ca.MX, y_labels: tuple[str, ...]) -> ca.SX | ca.MX:
    """Shift of the cost residual [y; u] by the references in ``p``: dI_ref on the output ``I``,
    dz2_ref on the output ``dz2``, ds_ref on the output ``s``, du_ref on the input, zero
    elsewhere; shape (len(y_labels) + 1,)."""
    i = {name: k for k, name in enumerate(PARAMETER_LABELS)}
    shift = {"I": "dI_ref", "dz2": "dz2_ref", "s": "ds_ref"}
    rows = [p[i[shift[name]]] if name in shift else 0.0 for name in y_labels]
    return ca.vertcat(*rows, p[i["du_ref"]])


def electrical_dynamics(magnet: MagnetModel | MagnetDynamics) -> MagnetDynamics:
    """The electrical dynamics a control model integrates: ``magnet`` itself when it is a
    ``MagnetDynamics`` (e.g. the two-state eddy-current forms), else the paper's one-state form
    (eq. 3) of the quasi-static characteristic."""
    return magnet if isinstance(magnet, MagnetDynamics) else QuasiStaticDynamics(magnet)


@dataclass(frozen=True)
class ControlModel:
    """State-space model x' = f(x, u, p), y = h(x, u, p) of one control unit.

    Attributes
    ----------
    name : str
        Short identifier (``single_mass`` / ``two_mass``).
    x, u, p : casadi.SX or casadi.MX
        State (nx,), input (1,) u = U - U_nom [V], parameters p (``p_labels``): the guideway
        [d_gw, d_gw_dot] [m, m/s], the offset-free entries [F_d, dI_ref, du_ref] [N, A, V] and
        the preview's body reference dz2_ref [m].
    f_expl : casadi expression, shape (nx,)
        Explicit right-hand side.
    y : casadi expression, shape (ny,)
        Outputs (the paper's y: gap, body position, accelerations, current in SI units).
    x_labels, x_units, y_labels, y_units : tuple of str
    x_nom : numpy.ndarray, shape (nx,)
        Equilibrium state on a guideway at rest.
    max_rk4_step : float
        Longest explicit RK4 step [s] for the model's fastest mode (inf: no limit of its own;
        the electrical dynamics set it, e.g. the eddy-current forms' fast coil mode).
    y_ref : numpy.ndarray, shape (ny,)
        Output reference: the outputs at equilibrium.
    U_nom, I_nom : float
        Equilibrium voltage [V] and current [A].
    p_labels : tuple of str
        Names of the parameters (``PARAMETER_LABELS``).
    y_offset : casadi expression, shape (ny + 1,), or None
        Shift of the cost residual [y; u] by parameters (the offset-free targets,
        ``cost_offset``); None: no shift.
    """

    name: str
    x: ca.SX | ca.MX
    u: ca.SX | ca.MX
    p: ca.SX | ca.MX
    f_expl: ca.SX | ca.MX
    y: ca.SX | ca.MX
    x_labels: tuple[str, ...]
    x_units: tuple[str, ...]
    y_labels: tuple[str, ...]
    y_units: tuple[str, ...]
    x_nom: np.ndarray
    y_ref: np.ndarray
    U_nom: float
    I_nom: float
    info: dict = field(default_factory=dict)
    max_rk4_step: float = float("inf")
    p_labels: tuple[str, ...] = PARAMETER_LABELS
    y_offset: ca.SX | ca.MX | None = None

    @property
    def n_p(self) -> int:
        """Number of parameters."""
        return int(self.p.shape[0])

    @property
    def nx(self) -> int:
        """Number of states."""
        return int(self.x.shape[0])

    @property
    def ny(self) -> int:
        """Number of cost outputs."""
        return int(self.y.shape[0])

    def function(self) -> ca.Function:
        """CasADi function ``f(x, u, p) -> (xdot, y)``."""
        return ca.Function(f"{self.name}_f", [self.x, self.u, self.p], [self.f_expl, self.y],
                           ["x", "u", "p"], ["xdot", "y"])

    def linearize(self, x0: np.ndarray | None = None, u0: float = 0.0,
                  p0: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Jacobians A = df/dx, B = df/du at (x0, u0, p0), default the equilibrium.

        Returns
        -------
        A : numpy.ndarray, shape (nx, nx)
        B : numpy.ndarray, shape (nx, 1)
        """
        x0 = self.x_nom if x0 is None else np.asarray(x0, float)
        p0 = np.zeros(self.n_p) if p0 is None else np.asarray(p0, float)
        jac = ca.Function(f"{self.name}_jacobians", [self.x, self.u, self.p],
                          [ca.jacobian(self.f_expl, self.x), ca.jacobian(self.f_expl, self.u)])
        A, B = jac(x0, u0, p0)
        return np.array(A, dtype=float), np.array(B, dtype=float)
