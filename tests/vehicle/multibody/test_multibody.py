"""The detailed multibody vehicle: topology, loads, equilibrium, modes, energy, momentum."""

from __future__ import annotations

import numpy as np
import pytest

from maglev.config import load_params, with_overrides
from maglev.vehicle.multibody.modal import modal_analysis
from maglev.vehicle.multibody.model import multibody_vehicle


def _with(params, section: str, **update):
    return with_overrides(params, {f"{section}.{k}": v for k, v in update.items()})


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module")
def veh(params):
    return multibody_vehicle(params)


def _rigid_heave(veh) -> np.ndarray:
    """Generalised coordinates of a 1 m heave of the whole vehicle (every z = 1, pitches 0)."""
    return np.array([0.0 if lbl.endswith("theta") else 1.0 for lbl in veh.labels])


def _rigid_pitch(veh) -> np.ndarray:
    """Generalised coordinates of a 1 rad pitch of the whole vehicle about x = 0 (z = x theta)."""
    lay = veh.layout
    q = np.zeros(veh.n_dof)
    for j, lbl in enumerate(veh.labels):
        name, dof = lbl.split(".")
        if dof == "theta":
            q[j] = 1.0
        elif name.startswith("body"):
            q[j] = lay.x_section[int(name[4:])]
        elif name.startswith("chassis"):
            q[j] = lay.x_chassis[int(name[7:])]
        else:
            q[j] = lay.x_magnet[int(name[6:])]
    return q


def test_dof_count_is_76_with_joints_and_78_with_spring_couplings(params, veh):
    assert veh.n_dof == 3 * 2 + 12 * 2 + 48 - 2 == 76
    assert len(set(veh.labels)) == 76 and veh.n_units == 48
    spring = multibody_vehicle(_with(params, "multibody", coupling="spring"))
    assert spring.n_dof == 78


def test_matrices_symmetric_and_mass_positive_definite(veh):
    for A in (veh.M, veh.K, veh.C):
        assert np.allclose(A, A.T, rtol=0, atol=1e-9 * np.abs(A).max())
    assert np.linalg.eigvalsh(veh.M).min() > 0
    assert np.linalg.eigvalsh(veh.K).min() > -1e-6 * np.abs(veh.K).max()


def test_masses_add_up_to_the_two_mass_units(params, veh):
    v = params.vehicle
    r = _rigid_heave(veh)
    assert r @ veh.M @ r == pytest.approx(48 * (v.m1 + v.m2), rel=1e-12)
    assert veh.G @ r == pytest.approx(48 * (v.m1 + v.m2) * v.g, rel=1e-12)
    val = veh.values
    assert val.m_magnet + val.m_chassis / 4 == pytest.approx(v.m1, rel=1e-12)
    assert val.m_body / 16 == pytest.approx(v.m2, rel=1e-12)


def test_rigid_heave_and_pitch_cost_no_elastic_force(veh):
    """Springs see only relative motion: the free vehicle has rigid heave and pitch."""
    scale = np.abs(veh.K).max()
    assert np.abs(veh.K @ _rigid_heave(veh)).max() < 1e-9 * scale
    assert np.abs(veh.K @ _rigid_pitch(veh)).max() < 1e-9 * scale
    # the output matrices agree with the geometry: a vehicle pitch moves every point by x theta
    q = _rigid_pitch(veh)
    assert np.allclose(veh.P_magnet @ q, veh.layout.x_magnet, atol=1e-12)
    assert np.allclose(veh.P_body_unit @ q, veh.layout.x_magnet, atol=1e-12)
    assert np.allclose(veh.P_body_section @ q, veh.layout.x_section, atol=1e-12)


def test_magnet_layout_along_the_vehicle(veh):
    lay = veh.layout
    assert lay.magnet_length == pytest.approx(6 * 0.258)
    assert np.all(np.diff(lay.x_magnet) < 0)  # front to rear
    gaps = -np.diff(lay.x_magnet)
    inside = gaps[np.arange(47) % 16 != 15]
    assert np.allclose(inside, 1.548)  # half-magnets nose to tail within a section
    assert np.allclose(gaps[15::16], 25.0 - 15 * 1.548)  # next section starts 25 m later
    assert lay.x_magnet[:16].mean() == pytest.approx(25.0)


def test_static_equilibrium_nominal_gaps_carry_the_per_unit_loads(params, veh):
    v = params.vehicle
    q, F = veh.static_equilibrium()
    assert np.allclose(veh.P_magnet @ q, v.s_nom, rtol=0, atol=1e-15)
    assert np.allclose(F, (v.m1 + v.m2) * v.g, rtol=1e-10)
    assert np.abs(veh.accelerations(q, np.zeros_like(q), F)).max() < 1e-9
    # load path: body sags by the primary (m_cq + m2) g / k_p plus the secondary m2 g / k_su
    val = veh.values
    m_cq = v.m1 - val.m_magnet
    k_su = val.k_secondary / 2
    expect = v.s_nom + (m_cq + v.m2) * v.g / val.k_primary + v.m2 * v.g / k_su
    assert np.allclose(veh.P_body_unit @ q, expect, rtol=1e-10)


def test_static_equilibrium_on_a_deflected_guideway_shifts_the_loads(veh):
    """A magnet held lower (a sagging girder under it) carries less; the total stays the weight."""
    z1 = np.full(48, veh.z1_nom)
    z1[20] += 2e-3
    q, F = veh.static_equilibrium(z1)
    assert np.allclose(veh.P_magnet @ q, z1)
    assert F[20] < veh.F_nom
    assert F.sum() == pytest.approx(48 * veh.F_nom, rel=1e-10)
    with pytest.raises(ValueError, match="shape"):
        veh.static_equilibrium(np.zeros(3))


def test_clamped_magnet_body_modes_near_f0_with_zeta(params, veh):
    v = params.vehicle
    res = modal_analysis(veh)
    body = res.body_fraction > 0.99
    # four body modes (3 x (heave, pitch) - 2 joints), all the lowest, all near f0
    assert body.sum() == 4 and np.all(body[:4])
    assert np.all(np.abs(res.frequency[:4] / v.f0 - 1) < 0.03)
    # the in-phase heave is tuned exactly to f0 (per unit: m2 on k_su in series with the primary)
    assert np.min(np.abs(res.frequency[:4] - v.f0)) < 1e-9
    heave = np.argmin(np.abs(res.frequency[:4] - v.f0))
    # secondary damper = the two-mass c_d; the stiff primary changes the ratio by < 2 %
    assert res.damping_ratio[heave] == pytest.approx(v.zeta, rel=0.02)
    # chassis and magnet modes lie far above: the body modes are well separated
    assert res.frequency[4] > 30 * v.f0


def test_free_vehicle_has_four_zero_modes_and_the_two_mass_bounce(params, veh):
    """Magnets free (fixed forces): the hinged body chain moves freely (4 zero modes), and the
    uniform bounce of the car bodies against the magnets is the two-mass free-free mode."""
    v = params.vehicle
    res = modal_analysis(veh, clamp_magnets=False)
    assert np.all(res.frequency[:4] < 1e-5)
    # the mode closest to "all bodies one way, all magnets the other, uniformly"
    heave = _rigid_heave(veh)
    is_mag = np.array([lbl.startswith("magnet") for lbl in veh.labels])
    is_body = np.array([lbl.startswith("body") for lbl in veh.labels])
    bounce = np.where(is_mag, -v.m2 / v.m1, 0.0) + np.where(is_body, 1.0, 0.0) * heave
    overlap = np.abs(res.shapes.T @ veh.M @ bounce)
    f_bounce = res.frequency[np.argmax(overlap)]
    f_ff = v.f0 * np.sqrt((v.m1 + v.m2) / v.m1)
    # the chassis (40 % of m1) rides between primary and secondary: a few % off the two-mass value
    assert f_bounce == pytest.approx(f_ff, rel=0.05)


def test_spring_coupling_approaches_the_joint(params, veh):
    stiff = multibody_vehicle(_with(params, "multibody", coupling="spring",
                                    coupling_stiffness=1e11))
    f_joint = modal_analysis(veh).frequency[:4]
    f_spring = modal_analysis(stiff).frequency[:4]
    # a 1e11 N/m coupling is ~600 Hz against the body: its compliance shifts the body modes < 0.1 %
    assert np.allclose(f_spring, f_joint, rtol=1e-3)


def _rk4(veh, x, F, dt, n):
    for _ in range(n):
        k1 = veh.rhs(0.0, x, F)
        k2 = veh.rhs(0.0, x + 0.5 * dt * k1, F)
        k3 = veh.rhs(0.0, x + 0.5 * dt * k2, F)
        k4 = veh.rhs(0.0, x + dt * k3, F)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def test_undamped_mechanics_conserves_energy(params):
    p = _with(params, "vehicle", zeta=0.0)
    p = _with(p, "multibody", primary_damping=0.0)
    veh = multibody_vehicle(p)
    assert np.abs(veh.C).max() == 0.0
    q0, F = veh.static_equilibrium()
    rng = np.random.default_rng(3)
    n = veh.n_dof
    x = np.concatenate([q0 + 1e-3 * rng.standard_normal(n), 1e-2 * rng.standard_normal(n)])
    E_eq = veh.energy(q0, np.zeros(n), F)
    E0 = veh.energy(x[:n], x[n:], F) - E_eq
    x1 = _rk4(veh, x, F, dt=1e-4, n=5000)
    E1 = veh.energy(x1[:n], x1[n:], F) - E_eq
    # RK4 at w dt <= 0.05 (highest mode ~80 Hz) loses ~ (w dt)^6 / 144 per step: 1e-8 over 0.5 s
    assert abs(E1 - E0) < 1e-6 * E0


def test_passive_free_vehicle_conserves_momentum_and_settles(params, veh):
    """Open loop, fixed magnet forces, damping on: total vertical momentum stays zero while the
    internal motion (a 5 mm car-body offset) dies out."""
    q0, F = veh.static_equilibrium()
    n = veh.n_dof
    q = q0.copy()
    q[0] += 5e-3  # front body heave (and, through the joints, the others)
    x = np.concatenate([q, np.zeros(n)])
    r = _rigid_heave(veh)
    x = _rk4(veh, x, F, dt=5e-4, n=8000)  # 4 s, ~9 periods of the 2.2 Hz bounce
    assert abs(r @ veh.M @ x[n:]) < 1e-9 * (r @ veh.M @ r)
    # relative motion between body and magnets decays (zeta ~0.1 of the bounce over 4 s)
    rel = veh.P_body_unit @ x[:n] - veh.P_magnet @ x[:n]
    rel0 = veh.P_body_unit @ q0 - veh.P_magnet @ q0
    assert np.abs(rel - rel0).max() < 1e-2 * 5e-3


def test_pitch_sign_front_goes_down(veh):
    q = np.zeros(veh.n_dof)
    q[veh.labels.index("body1.theta")] = 1e-3
    z = veh.P_body_unit @ q
    assert z[16] > z[31]  # front of the middle body lower (z down) than its rear


def test_bad_layout_is_rejected_with_the_key(params):
    with pytest.raises(ValueError, match="units_per_section"):
        multibody_vehicle(_with(params, "vehicle", units_per_section=10))
    with pytest.raises(ValueError, match="section_length"):
        multibody_vehicle(_with(params, "multibody", section_length=20.0))
    with pytest.raises(ValueError, match="primary_frequency"):
        multibody_vehicle(_with(params, "multibody", primary_frequency=1.2))


@pytest.mark.parametrize("coupling, n_shapes", [("joint", 4), ("spring", 6)])
def test_body_shapes_span_exactly_what_the_car_bodies_can_do_at_the_magnets(params, coupling,
                                                                          n_shapes):
    """The model's car-body displacement at the half-magnets (``P_body_unit``: heave and pitch of
    the bodies, the joints' constraint eliminated) and ``body_shapes`` span the same space: 3
    bodies x 2 less one per joint, or 6 with springs between the bodies."""
    from maglev.vehicle.multibody.layout import body_shapes

    veh = multibody_vehicle(_with(params, "multibody", coupling=coupling))
    B = body_shapes(veh.layout, coupling)
    P = veh.P_body_unit
    assert B.shape == (48, n_shapes)
    assert np.linalg.matrix_rank(B) == np.linalg.matrix_rank(P) == n_shapes
    assert np.linalg.matrix_rank(np.hstack([B, P]), tol=1e-9) == n_shapes
    if coupling == "joint":  # hat functions: a partition of unity, so a heave is one combination
        np.testing.assert_allclose(B.sum(axis=1), 1.0, rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="coupling"):
        body_shapes(veh.layout, "hinge")
