"""Two-mass model (paper eq. 1): magnet + chassis m1, car-body share m2, linear suspension.

    m1 z1'' = m1 g - c_k (z1 - z2) - c_d (z1' - z2') - F_mag(s, I) + F_d
    m2 z2'' = m2 g + c_k (z1 - z2) + c_d (z1' - z2')

(With a shared car body, ``[preview] vehicle_body = "shared"``, the suspension acts on z1 less
the local part of the guideway ahead, p ``d_local``: ``control_model.PREVIEW_PARAMETERS``.)

with z1 = s + d_gw and z2 = dz2 + d_gw (z down). State x = [ds, dz2, z1dot, z2dot, dI] as in the
paper: ds = s - s_nom, dz2 = z2 - d_gw is the body position relative to the guideway (its
equilibrium is dz2_nom = s_nom + m2 g / c_k, not zero, which is why the paper's y_ref holds
dz2_nom), dI = I - I_nom. Outputs y = [s, dz2, z1ddot, z2ddot, I]. Parameters p
(``PARAMETER_LABELS``): the guideway [d_gw, d_gw_dot], the estimated disturbance force F_d on the
magnet (zero in the paper), the cost-target shifts [dI_ref, du_ref] of offset-free control and
a preview's [dz2_ref, d_local, d_local_dot, ds_ref] (zero in the paper).

With a two-state magnet (``maglev.magnet.eddy``) the electrical part of x is that magnet's
deviation from its equilibrium (e.g. [dI, dphi]: coil current and gap flux); I in y is always the
coil current.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from maglev.config import VehicleParams
from maglev.magnet.base import MagnetDynamics, MagnetModel
from maglev.vehicle.control_model import (
    PARAMETER_LABELS,
    ControlModel,
    cost_offset,
    electrical_dynamics,
    model_parameters,
)

Y_LABELS = ("s", "dz2", "z1ddot", "z2ddot", "I")


def dz2_nominal(vehicle: VehicleParams) -> float:
    """Equilibrium body position relative to the guideway, s_nom + m2 g / c_k [m]."""
    return vehicle.s_nom + vehicle.m2 * vehicle.g / vehicle.c_k


def two_mass_model(vehicle: VehicleParams, magnet: MagnetModel | MagnetDynamics,
                   name: str = "two_mass") -> ControlModel:
    """Build the two-mass control model.

    Parameters
    ----------
    vehicle : VehicleParams
        Masses, suspension (c_k, c_d from f0 and zeta), nominal gap and gravity.
    magnet : MagnetModel or MagnetDynamics
        Quasi-static magnet (the paper's one-state current dynamics, eq. 3) or electrical
        dynamics with their own states (e.g. ``maglev.magnet.eddy.FluxEddyDynamics``).
    name : str
        Model name.
    """
    el = electrical_dynamics(magnet)
    sym = el.model.symbol_type
    ne = el.n_states
    x = sym.sym("x", 4 + ne)
    u = sym.sym("u", 1)
    p = model_parameters(sym)
    ds, dz2, z1dot, z2dot = x[0], x[1], x[2], x[3]
    d_gw_dot, F_d = p[1], p[2]
    d_local, d_local_dot = p[PARAMETER_LABELS.index("d_local")], p[PARAMETER_LABELS.index("d_local_dot")]
    m1, m2, g, c_k, c_d = vehicle.m1, vehicle.m2, vehicle.g, vehicle.c_k, vehicle.c_d
    I_nom = el.nominal_current(vehicle.s_nom, vehicle.load)
    U_nom = el.resistance * I_nom
    xm_nom = np.asarray(el.equilibrium(np.array([vehicle.s_nom]), np.array([I_nom])), float)[:, 0]

    s = vehicle.s_nom + ds
    xm = x[4:] + xm_nom
    U = U_nom + u[0]
    s_dot = z1dot - d_gw_dot
    # c_k (z1 - z2) + c_d (z1' - z2'), the magnet less the local part of the guideway ahead
    spring = c_k * (s - dz2 - d_local) + c_d * (z1dot - z2dot - d_local_dot)
    z1ddot = (m1 * g - spring - el.force(s, xm) + F_d) / m1
    z2ddot = (m2 * g + spring) / m2
    # common subexpressions once: force, rhs and coil current share the magnet's network
    f = ca.cse(ca.vertcat(s_dot, z2dot - d_gw_dot, z1ddot, z2ddot, el.rhs(s, s_dot, xm, U)))
    y = ca.cse(ca.vertcat(s, dz2, z1ddot, z2ddot, el.coil_current(s, xm, U, s_dot)))
    dz2_nom = dz2_nominal(vehicle)
    return ControlModel(
        name=name, x=x, u=u, p=p, f_expl=f, y=y,
        x_labels=("ds", "dz2", "z1dot", "z2dot") + tuple(el.state_labels),
        x_units=("m", "m", "m/s", "m/s") + tuple(el.state_units),
        y_labels=Y_LABELS, y_units=("m", "m", "m/s^2", "m/s^2", "A"),
        x_nom=np.concatenate([[0.0, dz2_nom, 0.0, 0.0], np.zeros(ne)]),
        y_ref=np.array([vehicle.s_nom, dz2_nom, 0.0, 0.0, I_nom]),
        U_nom=U_nom, I_nom=I_nom, info={"c_k": c_k, "c_d": c_d, "electrical": el, "xm_nom": xm_nom},
        max_rk4_step=float(el.max_rk4_step), y_offset=cost_offset(p, Y_LABELS),
    )
