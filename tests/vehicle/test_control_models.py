"""Single- and two-mass control models: equilibrium, instability, suspension, moving guideway."""

from __future__ import annotations

import numpy as np
import pytest

from maglev.config import load_params
from maglev.magnet import IdealMagnet
from maglev.vehicle import dz2_nominal, single_mass_model, two_mass_model
from maglev.vehicle.control_model import full_parameters

PARAMS = load_params()


def _magnet() -> IdealMagnet:
    m = PARAMS.magnet
    return IdealMagnet.from_geometry(m.turns, m.n_poles * m.pole_area / 2, m.resistance)


@pytest.fixture(params=[single_mass_model, two_mass_model], ids=["single", "two"])
def model(request):
    return request.param(PARAMS.vehicle, _magnet())


def test_equilibrium_residual_is_zero(model):
    xdot, y = model.function()(model.x_nom, 0.0, np.zeros(model.n_p))
    # Residual scale: g = 9.81 m/s^2; 1e-9 relative is round-off of the force balance.
    assert np.max(np.abs(np.array(xdot))) < 1e-9 * PARAMS.vehicle.g
    np.testing.assert_allclose(np.array(y).ravel(), model.y_ref, atol=1e-12)


def test_nominal_current_carries_the_load(model):
    force = _magnet().force(PARAMS.vehicle.s_nom, model.I_nom)
    assert force == pytest.approx(PARAMS.vehicle.load, rel=1e-10)
    assert model.U_nom == pytest.approx(PARAMS.magnet.resistance * model.I_nom)


def test_exactly_one_unstable_real_pole(model):
    A, _ = model.linearize()
    eig = np.linalg.eigvals(A)
    unstable = eig[eig.real > 1e-9]
    assert len(unstable) == 1
    assert abs(unstable[0].imag) < 1e-9
    # the magnetic wheel's instability is of the order sqrt(2 g / s_nom) (about 44 1/s); the
    # exact value is checked against the linearised equations in the next test
    assert 0.3 * np.sqrt(2 * PARAMS.vehicle.g / PARAMS.vehicle.s_nom) < unstable[0].real
    assert unstable[0].real < 3.0 * np.sqrt(2 * PARAMS.vehicle.load / (PARAMS.vehicle.m1
                                                                     * PARAMS.vehicle.s_nom))


def test_single_mass_poles_are_those_of_the_linearised_magnetic_wheel():
    """Poles against the hand-linearised equations (ideal magnet F = k I^2/s^2, psi = 2 k I/s):
    ds' = z1dot, m1 z1dot' = -(F_s ds + F_I dI), psi_I dI' = -(R dI + psi_s z1dot)."""
    magnet, v = _magnet(), PARAMS.vehicle
    model = single_mass_model(v, magnet)
    s, I, k, R = v.s_nom, model.I_nom, magnet.k, magnet.resistance
    F_s, F_I = -2 * k * I**2 / s**3, 2 * k * I / s**2
    psi_s, psi_I = -2 * k * I / s**2, 2 * k / s
    A_hand = np.array([[0.0, 1.0, 0.0],
                       [-F_s / v.m1, 0.0, -F_I / v.m1],
                       [0.0, -psi_s / psi_I, -R / psi_I]])
    A, _ = model.linearize()
    # same poles to round-off (the model's A comes from CasADi's exact derivatives)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A)),
                               np.sort_complex(np.linalg.eigvals(A_hand)), rtol=1e-9)


def test_suspension_eigenfrequency_with_clamped_magnet_equals_f0():
    model = two_mass_model(PARAMS.vehicle, _magnet())
    A, _ = model.linearize()
    # clamp the magnet: keep the body sub-system (dz2, z2dot) only
    sub = A[np.ix_([1, 3], [1, 3])]
    eig = np.linalg.eigvals(sub)
    omega_n = np.sqrt(np.prod(np.abs(eig)))  # undamped natural frequency from the pole pair
    zeta = -eig.real[0] / omega_n
    # an identity (c_k and c_d are defined from f0 and zeta): round-off only
    assert omega_n / (2 * np.pi) == pytest.approx(PARAMS.vehicle.f0, rel=1e-9)
    assert zeta == pytest.approx(PARAMS.vehicle.zeta, rel=1e-9)


def test_relative_coordinates_follow_a_moving_guideway():
    """A guideway moving at d_gw_dot with the masses at rest in space opens the gap at that rate."""
    model = two_mass_model(PARAMS.vehicle, _magnet())
    f = model.function()
    rate = 0.02  # m/s
    xdot, _ = f(model.x_nom, 0.0, full_parameters([0.003, rate]))
    xdot = np.array(xdot).ravel()
    assert xdot[0] == pytest.approx(-rate)   # s' = z1' - d_gw'
    assert xdot[1] == pytest.approx(-rate)   # dz2' = z2' - d_gw'
    # a static offset d_gw changes nothing: the model lives in guideway-relative coordinates
    xdot0, _ = f(model.x_nom, 0.0, full_parameters([0.003, 0.0]))
    np.testing.assert_allclose(np.array(xdot0).ravel(), 0.0, atol=1e-9)


def test_dz2_nominal_is_static_spring_deflection():
    v = PARAMS.vehicle
    assert dz2_nominal(v) - v.s_nom == pytest.approx(v.m2 * v.g / v.c_k)


def test_the_local_part_of_the_guideway_is_what_the_body_does_not_feel():
    """The two-mass model with a shared car body (p ``d_local``, ``d_local_dot``): a magnet
    displaced by the local part (and moving at its rate) pulls the body as the magnet at rest
    without it; zero is the paper's model bit for bit."""
    from maglev.vehicle.control_model import PARAMETER_LABELS

    m = two_mass_model(PARAMS.vehicle, _magnet())
    f = m.function()
    i = {k: PARAMETER_LABELS.index(k) for k in ("d_local", "d_local_dot")}
    x = m.x_nom.copy()
    x[1] += 2e-4  # the body 0.2 mm off its rest, so the spring acts
    p = np.zeros(m.n_p)
    base = np.array(f(x, 0.0, p)[0]).ravel()
    np.testing.assert_array_equal(base, np.array(f(x, 0.0, full_parameters(np.zeros(2)))[0]).ravel())
    x_moved = x.copy()
    x_moved[0] += 1e-3   # the magnet 1 mm lower (ds: the guideway held) ...
    x_moved[2] += 0.05   # ... and moving down at 5 cm/s
    p_local = p.copy()
    p_local[i["d_local"]], p_local[i["d_local_dot"]] = 1e-3, 0.05
    i_z2ddot = m.y_labels.index("z2ddot")
    felt = np.array(f(x_moved, 0.0, p)[1]).ravel()[i_z2ddot]
    unfelt = np.array(f(x_moved, 0.0, p_local)[1]).ravel()[i_z2ddot]
    at_rest = np.array(f(x, 0.0, p)[1]).ravel()[i_z2ddot]
    assert unfelt == pytest.approx(at_rest, rel=1e-12)
    c_k, c_d = m.info["c_k"], m.info["c_d"]
    assert felt - at_rest == pytest.approx((c_k * 1e-3 + c_d * 0.05) / PARAMS.vehicle.m2, rel=1e-9)
