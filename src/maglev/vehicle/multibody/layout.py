"""Where things sit along the detailed vehicle: sections, levitation chassis, half-magnets.

The x axis points forward (direction of travel); x = 0 is the centre of the middle section (for an
even number of sections, the middle joint). Everything is ordered front to rear: section 0 is the
front section, magnet 0 the front-most half-magnet.

Per section (length ``section_length``, joint to joint) the ``units_per_section`` half-magnets sit
nose to tail, each ``n_poles * pole_pitch`` long (6 x 0.258 m = 1.548 m; a full magnet is two
half-magnets, 3.096 m), centred in the section: 16 x 1.548 m = 24.768 m of magnets in a 25 m
section. Four consecutive half-magnets (two full magnets) hang on one levitation chassis, whose
centre is their centroid; the chassis carries the car body through two secondary springs at
``+- secondary_offset`` from its centre.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from maglev.config.sections import MagnetParams, MultibodyParams, VehicleParams

UNITS_PER_CHASSIS = 4
"""Half-magnets per levitation chassis (two full magnets): the paper's m1 = half magnet + 1/4 chassis."""


@dataclass(frozen=True)
class VehicleLayout:
    """Positions along the vehicle, all in metres, x forward, relative to the vehicle centre.

    Attributes
    ----------
    n_sections, n_chassis, n_units : int
        Sections, chassis in all, half-magnets (control units) in all.
    section_length : float
        Car-body length, joint to joint [m].
    magnet_length : float
        Length of one half-magnet [m].
    x_section : ndarray, shape (n_sections,)
        Section (car-body) centres [m].
    x_chassis : ndarray, shape (n_chassis,)
        Chassis centres [m].
    x_magnet : ndarray, shape (n_units,)
        Half-magnet centres [m].
    x_secondary : ndarray, shape (n_chassis, 2)
        Secondary spring points of each chassis, front then rear [m].
    x_joint : ndarray, shape (n_sections - 1,)
        Joints between neighbouring car bodies [m].
    section_of_chassis, section_of_magnet, chassis_of_magnet : ndarray of int
        Which section / chassis each body belongs to.
    """

    n_sections: int
    n_chassis: int
    n_units: int
    section_length: float
    magnet_length: float
    x_section: np.ndarray
    x_chassis: np.ndarray
    x_magnet: np.ndarray
    x_secondary: np.ndarray
    x_joint: np.ndarray
    section_of_chassis: np.ndarray
    section_of_magnet: np.ndarray
    chassis_of_magnet: np.ndarray

    @property
    def length(self) -> float:
        """Overall vehicle length, front end to rear end [m]."""
        return self.n_sections * self.section_length


def vehicle_layout(vehicle: VehicleParams, magnet: MagnetParams,
                   multibody: MultibodyParams) -> VehicleLayout:
    """Compute the positions of all bodies and force elements.

    Parameters
    ----------
    vehicle : VehicleParams
        ``n_sections`` and ``units_per_section`` (a multiple of 4).
    magnet : MagnetParams
        ``n_poles * pole_pitch`` is the half-magnet length.
    multibody : MultibodyParams
        ``section_length`` and ``secondary_offset``.

    Raises
    ------
    ValueError
        Units per section not a multiple of 4, or the magnets do not fit into a section.
    """
    n_s, n_u = vehicle.n_sections, vehicle.units_per_section
    if n_u % UNITS_PER_CHASSIS:
        raise ValueError(f"vehicle.units_per_section = {n_u}: the multibody vehicle needs a multiple "
                         f"of {UNITS_PER_CHASSIS} (four half-magnets per levitation chassis)")
    l_hm = magnet.n_poles * magnet.pole_pitch
    L = multibody.section_length
    if n_u * l_hm > L + 1e-9:
        raise ValueError(f"multibody.section_length = {L} m is shorter than the {n_u} half-magnets "
                         f"of a section ({n_u} x {l_hm:.3f} m = {n_u * l_hm:.3f} m)")
    n_c = n_u // UNITS_PER_CHASSIS
    x_sec = ((n_s - 1) / 2 - np.arange(n_s)) * L
    in_sec = ((n_u - 1) / 2 - np.arange(n_u)) * l_hm
    x_mag = (x_sec[:, None] + in_sec[None, :]).ravel()
    chassis_of_magnet = np.arange(n_s * n_u) // UNITS_PER_CHASSIS
    x_ch = x_mag.reshape(-1, UNITS_PER_CHASSIS).mean(axis=1)
    a = multibody.secondary_offset
    x_secondary = np.stack([x_ch + a, x_ch - a], axis=1)
    return VehicleLayout(
        n_sections=n_s, n_chassis=n_s * n_c, n_units=n_s * n_u, section_length=L,
        magnet_length=l_hm, x_section=x_sec, x_chassis=x_ch, x_magnet=x_mag,
        x_secondary=x_secondary, x_joint=x_sec[:-1] - L / 2,
        section_of_chassis=np.repeat(np.arange(n_s), n_c),
        section_of_magnet=np.repeat(np.arange(n_s), n_u),
        chassis_of_magnet=chassis_of_magnet,
    )


def body_shapes(layout: VehicleLayout, coupling: str, x: np.ndarray | None = None) -> np.ndarray:
    """The car bodies' rigid-body displacement shapes at the half-magnets.

    The car bodies move as rigid bodies (heave and pitch) on the secondary suspension, so their
    vertical displacement along the vehicle is a combination of a few shapes. Joined by joints
    (``coupling = "joint"``: neighbouring bodies share the joint's vertical position) it is
    continuous and linear on each body: the hat functions on the nodes front end, joints, rear
    end (``n_sections + 1`` shapes). Coupled by springs it is linear on each body, and the bodies
    are independent (heave and pitch of each: ``2 n_sections`` shapes).

    Parameters
    ----------
    layout : VehicleLayout
    coupling : {"joint", "spring"}
        ``MultibodyParams.coupling``.
    x : numpy.ndarray, shape (n,), optional
        Where to evaluate them [m, vehicle frame]; default the half-magnet centres.

    Returns
    -------
    numpy.ndarray, shape (n, n_shapes)
        Shape values [-] (each column a unit displacement pattern).

    Examples
    --------
    A displacement that is linear along the whole vehicle is a rigid-body motion under both
    couplings (its fit by the shapes leaves nothing):

    >>> from maglev.config import load_params
    >>> p = load_params()
    >>> lay = vehicle_layout(p.vehicle, p.magnet, p.multibody)
    >>> B = body_shapes(lay, "joint")
    >>> d = 1e-3 + 2e-5 * lay.x_magnet
    >>> bool(np.allclose(B @ np.linalg.lstsq(B, d, rcond=None)[0], d))
    True
    """
    x = layout.x_magnet if x is None else np.asarray(x, dtype=float).ravel()
    half = layout.section_length / 2.0
    if coupling == "joint":
        nodes = np.concatenate([[layout.x_section[0] + half], layout.x_joint,
                                [layout.x_section[-1] - half]])  # front to rear, decreasing
        eye = np.eye(nodes.size)
        return np.stack([np.interp(-x, -nodes, eye[j]) for j in range(nodes.size)], axis=1)
    if coupling == "spring":
        section = np.argmin(np.abs(x[:, None] - layout.x_section[None, :]), axis=1)
        B = np.zeros((x.size, 2 * layout.n_sections))
        rows = np.arange(x.size)
        B[rows, 2 * section] = 1.0
        B[rows, 2 * section + 1] = (x - layout.x_section[section]) / half
        return B
    raise ValueError(f"coupling must be 'joint' or 'spring', got {coupling!r}")
