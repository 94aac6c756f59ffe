"""The gap / comfort frontier with the whole guideway known: limits, an independent solver, and
the shared car body."""

from __future__ import annotations

import numpy as np
import pytest

from maglev.analysis.ceiling import body_transmissibility, frontier

M2, F0, ZETA = 3100.0, 1.0, 0.2
C_K = M2 * (2 * np.pi * F0) ** 2
C_D = 2 * ZETA * np.sqrt(C_K * M2)
FS = 1000.0


def _guideway(n: int = 2048, seed: int = 0) -> np.ndarray:
    """A periodic test guideway [m]: a 6.7 Hz girder line and a random rest, 0.3 mm or so."""
    t = np.arange(n) / FS
    rng = np.random.default_rng(seed)
    return 3e-4 * np.sin(2 * np.pi * 6.8359375 * t) + 1e-4 * rng.standard_normal(n)


def test_the_frontier_runs_from_following_the_guideway_to_standing_still():
    d = _guideway()
    r = frontier(d, FS, M2, C_K, C_D, weights=np.array([1e-14, 1e-4, 1e14]))
    assert r["gap_rms"][0] < 1e-9 and r["body_rms"][0] == pytest.approx(r["follow_body_rms"], 1e-6)
    assert r["body_rms"][-1] < 1e-9 and r["gap_rms"][-1] == pytest.approx(r["still_gap_rms"], 1e-6)
    assert r["still_gap_rms"] == pytest.approx(np.std(d), rel=1e-12)
    # in between, both costs lie strictly between their ends
    assert 0 < r["gap_rms"][1] < r["still_gap_rms"] and 0 < r["body_rms"][1] < r["follow_body_rms"]


def test_the_frontier_is_the_least_squares_optimum_found_in_the_time_domain():
    """An independent solver: on a periodic ride of 255 samples the best magnet path minimises
    |z - d|^2 + lam |a * z|^2 with a the suspension's (circular) impulse response; solved as a
    dense least-squares problem, it gives the frontier's two RMS values to round-off."""
    n = 255  # odd: no Nyquist bin, whose complex response a real impulse cannot carry
    d = _guideway(n, seed=1)
    d -= d.mean()
    f = np.fft.rfftfreq(n, 1.0 / FS)
    impulse = np.fft.irfft(body_transmissibility(f, M2, C_K, C_D), n)
    A = np.stack([np.roll(impulse, k) for k in range(n)], axis=1)  # circulant: A z = a * z
    lam = 3e-5
    z = np.linalg.lstsq(np.vstack([np.eye(n), np.sqrt(lam) * A]),
                        np.concatenate([d, np.zeros(n)]), rcond=None)[0]
    r = frontier(d, FS, M2, C_K, C_D, weights=np.array([lam]))
    assert r["gap_rms"][0] == pytest.approx(np.sqrt(np.mean((z - d) ** 2)), rel=1e-9)
    assert r["body_rms"][0] == pytest.approx(np.sqrt(np.mean((A @ z) ** 2)), rel=1e-9)


def test_a_shared_body_feels_only_the_fit_of_the_magnets_motion():
    """Four units under one rigid body that feels their mean (one shape, the centre at 1). A
    guideway the same under every unit is felt whole: the single unit's frontier. A guideway
    that sums to zero over the units is not felt at all: every unit follows it, at any weight."""
    d = _guideway()
    one = frontier(d, FS, M2, C_K, C_D, weights=np.array([1e-4]))
    shapes, centre = np.ones((4, 1)), np.ones((1, 1))
    same = frontier(np.tile(d[:, None], (1, 4)), FS, M2, C_K, C_D, weights=np.array([1e-4]),
                    shapes=shapes, centres=centre)
    assert same["gap_rms"][0] == pytest.approx(one["gap_rms"][0], rel=1e-9)
    assert same["body_rms"][0] == pytest.approx(one["body_rms"][0], rel=1e-9)
    local = np.stack([d, -d, 2 * d, -2 * d], axis=1)
    r = frontier(local, FS, M2, C_K, C_D, weights=np.array([1e-4, 1e4]), shapes=shapes,
                 centres=centre)
    assert np.all(r["gap_rms"] < 1e-12) and r["follow_body_rms"] < 1e-12


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="finite"):
        frontier(np.array([0.0, np.nan, 0.0, 0.0]), FS, M2, C_K, C_D)
    with pytest.raises(ValueError, match="do not fit"):
        frontier(np.zeros((8, 3)), FS, M2, C_K, C_D, shapes=np.ones((4, 1)), centres=np.ones((1, 1)))
