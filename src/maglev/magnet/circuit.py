"""Equivalent magnetic circuit of one half-magnet (reluctance network with saturating iron).

Model
-----
A half-magnet has ``n_poles`` poles of alternating polarity, i.e. ``n_poles / 2`` identical
pole-pair cells in series on one coil (``turns`` turns per pole pair). End effects are neglected,
so one periodic cell describes the whole half-magnet. In a periodic row a pole's flux splits half
to each neighbour; the cell's *effective* iron cross-sections (``core_area``, ``stator_area``)
are therefore those of the U-shaped cell that carries the whole pole flux.

Network of one cell (magnetomotive force Theta = N I)::

    Theta = H_c(B_c) l_c + V_m                  core: two pole bodies + magnet yoke
    V_m   = 2 R_g(s) phi + H_st(B_st) l_st       the two air gaps + guideway stator pack
    phi_l = P_l V_m                              leakage between the pole shoes (links the coil)
    B_c = (phi + phi_l) / A_c,   B_st = phi / A_st

* Air gap with edge fringing: R_g(s) = s / (mu0 A_eff(s)), A_eff = (w + c s)(d + c s), where w is
  the pole width along the track, d = pole_area / w its depth and c = ``fringe_coeff`` (each of
  the four edges widens the face by c s / 2; c = 0 gives the bare face). The Carter effect of the
  stator slots narrows the effective face again; ``fringe_coeff`` is the net value.
* Iron: analytic B-H curve of ``maglev.magnet.bh`` (magnet core and stator pack, same steel).
* Leakage: a constant permeance ``P_l`` between the pole shoes, in parallel with gaps + stator;
  its flux passes the pole bodies (so it helps to saturate them) but not the gaps (no force).
* Coil end-winding leakage in air: a constant inductance L_sigma, added to the flux linkage.

The residual r(phi) = H_c l_c + V_m - Theta is increasing and convex in phi, r(0) = -Theta < 0 and
r(Theta / (2 R_g)) >= 0 (iron drops are non-negative). Newton started at the upper end therefore
decreases monotonically to the root; a bracketing bisection safeguard takes over whenever a step
leaves the bracket or is not finite. Everything is vectorised over arrays of (s, I).

Outputs per half-magnet (``n_pp = n_poles / 2`` cells):

    psi(s, I) = n_pp N (phi + phi_l) + L_sigma I                     flux linkage [Wb]
    F(s, I)   = n_pp phi^2 dR_g/ds                                    force [N], > 0 attracts

F is the co-energy derivative F = -d/ds int_0^I psi dI' at constant I: at equilibrium the
co-energy is stationary in the internal fluxes, so only the explicitly s-dependent branches (the
two gaps, 1/2 phi^2 dR_g/ds each) contribute. psi_I and psi_s follow by implicit differentiation
of r = 0; they satisfy the reciprocity dF/dI = -dpsi/ds (tested).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from maglev.config import MagnetParams
from maglev.magnet.base import MU0, MagnetModel, cached_per_point, is_symbolic
from maglev.magnet.bh import differential_reluctivity, field_strength

_MAX_ITER = 200


@dataclass(frozen=True)
class CircuitSolution:
    """Operating point of the network at arrays (s, I), all of the broadcast shape.

    Attributes
    ----------
    psi, psi_I, psi_s : numpy.ndarray
        Flux linkage [Wb], d psi / d I [H], d psi / d s [Wb/m].
    force : numpy.ndarray
        Attractive force [N].
    phi_gap, phi_leak : numpy.ndarray
        Gap flux and pole-shoe leakage flux of one pole-pair cell [Wb].
    B_gap, B_core, B_stator : numpy.ndarray
        Mean gap flux density over A_eff, core and stator pack flux density [T].
    iterations : int
        Newton/bisection iterations of the slowest point.
    """

    psi: np.ndarray
    psi_I: np.ndarray
    psi_s: np.ndarray
    force: np.ndarray
    phi_gap: np.ndarray
    phi_leak: np.ndarray
    B_gap: np.ndarray
    B_core: np.ndarray
    B_stator: np.ndarray
    iterations: int


class MagnetCircuit(MagnetModel):
    """Saturating reluctance network of one half-magnet, evaluated in numpy.

    Parameters
    ----------
    magnet : MagnetParams
        Geometry, winding, iron and leakage of the half-magnet.

    Notes
    -----
    The methods accept numpy arrays only (the network is solved iteratively); symbolic CasADi
    evaluation goes through the tables (``maglev.magnet.table_magnet.TableMagnet``).
    """

    def __init__(self, magnet: MagnetParams) -> None:
        self.params = magnet
        self.resistance = float(magnet.resistance)
        self.n_pp = magnet.n_poles / 2.0
        self.N = float(magnet.turns)
        self.w = float(magnet.pole_width)
        self.d = float(magnet.pole_area) / self.w
        self.c = float(magnet.fringe_coeff)
        self.l_c, self.A_c = float(magnet.core_length), float(magnet.core_area)
        self.l_st, self.A_st = float(magnet.stator_length), float(magnet.stator_area)
        self.P_l = float(magnet.leakage_permeance)
        self.L_sigma = float(magnet.coil_leakage_inductance)
        self.Js, self.Ha = float(magnet.iron_Js), float(magnet.iron_Ha)

    # ----------------------------------------------------------------------------- geometry
    def effective_area(self, s: np.ndarray) -> np.ndarray:
        """Effective gap area A_eff(s) = (w + c s)(d + c s) of one pole [m^2]."""
        return (self.w + self.c * s) * (self.d + self.c * s)

    def gap_reluctance(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reluctance of one air gap [1/H] and its derivative d R_g / d s [1/(H m)] (numpy arrays,
        or CasADi expressions for ``maglev.magnet.circuit_symbolic``)."""
        if not is_symbolic(s):
            s = np.asarray(s, dtype=float)
        a = self.effective_area(s)
        da = self.c * (self.w + self.c * s) + self.c * (self.d + self.c * s)
        return s / (MU0 * a), (a - s * da) / (MU0 * a * a)

    # ------------------------------------------------------------------------------- solver
    def solve(self, s: Any, I: Any) -> CircuitSolution:
        """Solve the network at gap ``s`` [m] and current ``I`` [A] (numpy, broadcast).

        Raises
        ------
        ValueError
            For s <= 0 or non-finite input.
        RuntimeError
            If the safeguarded Newton iteration does not converge (never observed).
        """
        if is_symbolic(s, I):
            raise TypeError("MagnetCircuit evaluates numpy only; use TableMagnet for CasADi")
        s, I = np.broadcast_arrays(np.asarray(s, dtype=float), np.asarray(I, dtype=float))
        shape = s.shape
        s, I = s.ravel(), I.ravel()
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(I))):
            raise ValueError("MagnetCircuit.solve: s and I must be finite")
        if np.any(s <= 0.0):
            raise ValueError("MagnetCircuit.solve: the air gap s must be > 0")
        sign = np.sign(I)
        theta = self.N * np.abs(I)
        Rg, dRg = self.gap_reluctance(s)

        lo = np.zeros_like(theta)
        hi = theta / (2.0 * Rg)
        x = hi.copy()
        tol = 1e-14 * np.maximum(hi, 1e-30)
        active = theta > 0.0
        it = 0
        while np.any(active):
            it += 1
            if it > _MAX_ITER:
                raise RuntimeError("MagnetCircuit.solve: Newton iteration did not converge")
            xa = x[active]
            r, dr = self._residual(xa, Rg[active], theta[active])
            pos = r > 0.0
            hi_a = np.where(pos, xa, hi[active])
            lo_a = np.where(pos, lo[active], xa)
            step = r / dr
            xn = xa - step
            bad = ~np.isfinite(xn) | (xn < lo_a) | (xn > hi_a)
            xn = np.where(bad, 0.5 * (lo_a + hi_a), xn)
            xn = np.where(r == 0.0, xa, xn)
            # converged: a Newton step below tolerance, or the bracket closed to rounding level
            done = (~bad & (np.abs(step) <= tol[active])) | (r == 0.0) \
                | (hi_a - lo_a <= 4e-16 * hi_a)
            x[active], lo[active], hi[active] = xn, lo_a, hi_a
            idx = np.flatnonzero(active)
            active[idx[done]] = False

        phi = x
        B_st = phi / self.A_st
        Vm = 2.0 * Rg * phi + self.l_st * field_strength(B_st, self.Js, self.Ha)
        phi_l = self.P_l * Vm
        B_c = (phi + phi_l) / self.A_c
        nu_c = differential_reluctivity(B_c, self.Js, self.Ha)
        nu_st = differential_reluctivity(B_st, self.Js, self.Ha)
        dV = 2.0 * Rg + self.l_st * nu_st / self.A_st          # dV_m/dphi
        dphit = 1.0 + self.P_l * dV                            # dphi_t/dphi
        kc = self.l_c * nu_c / self.A_c                        # dTheta_core/dphi_t
        dr = kc * dphit + dV                                   # dr/dphi
        dV_ds = 2.0 * dRg * phi                                # dV_m/ds at fixed phi
        dphi_dI = self.N / dr
        dphi_ds = -dV_ds * (1.0 + kc * self.P_l) / dr
        dphit_ds = dphit * dphi_ds + self.P_l * dV_ds
        nN = self.n_pp * self.N
        out = {
            "psi": sign * nN * (phi + phi_l) + self.L_sigma * I,
            "psi_I": nN * dphit * dphi_dI + self.L_sigma,
            "psi_s": sign * nN * dphit_ds,
            "force": self.n_pp * phi * phi * dRg,
            "phi_gap": sign * phi,
            "phi_leak": sign * phi_l,
            "B_gap": sign * phi / self.effective_area(s),
            "B_core": sign * B_c,
            "B_stator": sign * B_st,
        }
        return CircuitSolution(**{k: v.reshape(shape) for k, v in out.items()}, iterations=it)

    def _residual(self, phi: np.ndarray, Rg: np.ndarray,
                  theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """r(phi) and dr/dphi of one cell for gap flux ``phi`` [Wb]."""
        B_st = phi / self.A_st
        Vm = 2.0 * Rg * phi + self.l_st * field_strength(B_st, self.Js, self.Ha)
        dV = 2.0 * Rg + self.l_st * differential_reluctivity(B_st, self.Js, self.Ha) / self.A_st
        B_c = (phi + self.P_l * Vm) / self.A_c
        r = self.l_c * field_strength(B_c, self.Js, self.Ha) + Vm - theta
        dr = self.l_c * differential_reluctivity(B_c, self.Js, self.Ha) / self.A_c \
            * (1.0 + self.P_l * dV) + dV
        return r, dr

    # ------------------------------------------------------------------ MagnetModel interface
    def flux_linkage(self, s: Any, I: Any) -> Any:
        return self.solve(s, I).psi

    def force(self, s: Any, I: Any) -> Any:
        return self.solve(s, I).force

    def dpsi_dI(self, s: Any, I: Any) -> Any:
        return self.solve(s, I).psi_I

    def dpsi_ds(self, s: Any, I: Any) -> Any:
        return self.solve(s, I).psi_s

    @cached_per_point
    def nominal_current(self, s: float, load: float) -> float:
        """Current [A] carrying ``load`` [N] at gap ``s`` [m]; cached per (s, load)."""
        return super().nominal_current(s, load)
