"""What any controller could do with the whole guideway known: the gap / comfort frontier.

A magnet can be moved along any path z1(t) if its controller knows the guideway d(t) of the whole
ride (an unlimited, exact preview) and nothing limits its force. The gap error is then
z1 - d and the car body moves as the suspension passes z1 on: the body's acceleration is
A(w) Z1(w), A(w) = -w^2 (c_d j w + c_k) / (m2 (j w)^2 + c_d j w + c_k). For a weight lam >= 0 the
path minimising ``sum |Z1 - D|^2 + lam sum |A Z1|^2`` is found frequency by frequency,

    Z1 = D / (1 + lam |A|^2),

and sweeping lam traces the lowest car-body RMS acceleration that any controller can reach at
each gap-error RMS on this ride (the paper's two-mass model: a bound; nothing causal, with a
finite horizon, noisy sensors or a voltage limit does better).

On a vehicle whose car bodies ride on many units, a body feels only the rigid-body fit of all
the magnets' motions (``maglev.vehicle.multibody.layout.body_shapes``), so the units can follow
the rest of their guideway without shaking it. With ``shapes`` the cost is the gap error of
every unit and the bodies' acceleration at their centres (the comfort metric of the multibody
study), the bodies' displacement the least-squares fit of the magnets' by the shapes, passed by
the same suspension transmissibility for every shape (heave and pitch alike). That is an
estimate, not a bound: it leaves out the chassis (four magnets on one frame), the joints' and
pitch's own frequencies, and the girders' response to the magnet forces (the recorded guideway
is taken as given).
"""

from __future__ import annotations

import numpy as np

__all__ = ["body_transmissibility", "frontier"]


def body_transmissibility(f: np.ndarray, m2: float, c_k: float, c_d: float) -> np.ndarray:
    """Car-body acceleration per magnet displacement through the suspension, A(f) [1/s^2].

    Parameters
    ----------
    f : numpy.ndarray, shape (n,)
        Frequencies [Hz].
    m2 : float
        Car-body share carried by one unit [kg].
    c_k, c_d : float
        Suspension stiffness [N/m] and damping [N s/m] per unit.

    Returns
    -------
    numpy.ndarray of complex, shape (n,)
        ``-w^2 (c_d s + c_k) / (m2 s^2 + c_d s + c_k)`` at s = j w, w = 2 pi f.
    """
    s = 2j * np.pi * np.asarray(f, dtype=float)
    return s ** 2 * (c_d * s + c_k) / (m2 * s ** 2 + c_d * s + c_k)


def frontier(d_gw: np.ndarray, fs: float, m2: float, c_k: float, c_d: float, *,
             weights: np.ndarray | None = None, shapes: np.ndarray | None = None,
             centres: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The lowest car-body RMS acceleration at each gap-error RMS, with the ride's guideway known.

    Parameters
    ----------
    d_gw : numpy.ndarray, shape (n_t,) or (n_t, n_units)
        The guideway at the magnet(s) over the ride [m], sampled at ``fs``; its mean per unit is
        removed (a constant offset needs no gap error).
    fs : float
        Sample rate [Hz].
    m2, c_k, c_d : float
        One unit's car-body share [kg], suspension stiffness [N/m] and damping [N s/m].
    weights : numpy.ndarray, shape (n_w,), optional
        The weights lam [s^4] swept; default 121 from 1e-9 to 1e3, log-spaced.
    shapes : numpy.ndarray, shape (n_units, n_shapes), optional
        The car bodies' rigid-body shapes at the units (several units under shared bodies);
        default: each unit carries its own body share (the two-mass model).
    centres : numpy.ndarray, shape (n_bodies, n_shapes), optional
        With ``shapes``: the shapes at the bodies' centres, where the comfort is measured.

    Returns
    -------
    dict
        ``weight`` (n_w,); ``gap_rms`` (n_w,) [m], the gap error RMS over all units;
        ``body_rms`` (n_w,) [m/s^2], the car-body acceleration RMS (over the units' own bodies,
        or the bodies' centres); ``follow_body_rms`` and ``still_gap_rms`` (floats): the body
        when every magnet follows its guideway exactly, and the gap error when every magnet
        stays still.
    """
    d = np.asarray(d_gw, dtype=float)
    d = d[:, None] if d.ndim == 1 else d
    if d.ndim != 2 or d.shape[0] < 4 or not np.all(np.isfinite(d)):
        raise ValueError(f"d_gw needs shape (n_t >= 4,) or (n_t, n_units), finite; got {d.shape}")
    n_t, n_u = d.shape
    lam = (np.logspace(-9, 3, 121) if weights is None else np.asarray(weights, dtype=float))
    if shapes is None:  # each unit its own body: the per-unit problem of the module docstring
        C = np.eye(n_u)
    else:
        B = np.asarray(shapes, dtype=float)
        S = np.asarray(centres, dtype=float)
        if B.shape[0] != n_u or S.ndim != 2 or S.shape[1] != B.shape[1]:
            raise ValueError(f"shapes {B.shape} and centres {np.shape(centres)} do not fit "
                             f"{n_u} units")
        C = S @ np.linalg.pinv(B)  # body centres' displacement per magnet displacement
    mu, V = np.linalg.eigh(C.T @ C)  # the bodies feel mode j of the magnets' motion by mu_j
    mu = np.clip(mu, 0.0, None)
    D = np.fft.rfft(d - d.mean(axis=0), axis=0) @ V  # (n_f, n_u): the guideway in the modes
    f = np.fft.rfftfreq(n_t, 1.0 / fs)
    A = np.abs(body_transmissibility(f, m2, c_k, c_d))[:, None]
    w = np.full((f.size, 1), 2.0 / n_t ** 2)  # one-sided spectrum: Parseval's weights
    w[0] /= 2.0
    if n_t % 2 == 0:
        w[-1] /= 2.0
    CV = (C @ V).T  # (n_u, n_bodies): mode j moves body b by CV[j, b]
    n_b = C.shape[0]

    def rms(X: np.ndarray, n: int) -> float:
        return float(np.sqrt(np.sum(np.abs(X) ** 2 * w) / n))

    gap, body = np.empty(lam.size), np.empty(lam.size)
    for k, lk in enumerate(lam):
        # the best path, mode by mode: Z = g D minimises mean_units |Z - D|^2 + lam
        # mean_bodies |A C Z|^2
        g = 1.0 / (1.0 + lk * (n_u / n_b) * A ** 2 * mu[None, :])
        gap[k] = rms((1.0 - g) * D, n_u)
        body[k] = rms(A * ((g * D) @ CV), n_b)
    return {"weight": lam, "gap_rms": gap, "body_rms": body,
            "follow_body_rms": rms(A * (D @ CV), n_b), "still_gap_rms": rms(D, n_u)}
