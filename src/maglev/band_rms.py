"""RMS of a record's content in a frequency band (a leaf module: numpy and scipy only).

``band_rms`` integrates the one-sided periodogram of the whole record (resolution 1/T) over
``[f_lo, f_hi]``, with a periodic Hann window and the power normalised by the window's mean
square: exact for broadband content on average and for sines of at least two whole cycles in
the record (their lobes are then orthogonal to the window), and free of the leakage of a strong
line outside the band, which falls off as 1 / (distance in bins)^3 instead of the rectangular
window's 1 / distance. (With the rectangular window the 6.7 Hz girder line of the multibody ride,
13 mm/s^2, leaked 0.4 mm/s^2 into its 1-5 Hz band, 40x the band's own content.)
"""

from __future__ import annotations

import numpy as np
from scipy import signal as sps


def checked_signal(x: np.ndarray, fs: float) -> np.ndarray:
    """``x`` as a one-dimensional float array of >= 2 finite samples, ``fs`` > 0 Hz, or a
    ``ValueError`` saying which is wrong (shared by the spectra of ``maglev.analysis``)."""
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 2:
        raise ValueError(f"signal must be one-dimensional with >= 2 samples, got shape {x.shape}")
    if not (np.isfinite(fs) and fs > 0):
        raise ValueError(f"sampling rate must be > 0 Hz, got {fs!r}")
    if not np.all(np.isfinite(x)):
        raise ValueError("signal contains NaN or inf; drop unfinished samples first")
    return x


def band_rms(signal: np.ndarray, fs: float, f_lo: float, f_hi: float) -> float:
    """RMS of the record's content between ``f_lo`` and ``f_hi`` [Hz] (inclusive).

    Parameters
    ----------
    signal : array_like, shape (n,)
        Samples in unit ``X``.
    fs : float
        Sampling rate [Hz].
    f_lo, f_hi : float
        Band edges [Hz], ``0 <= f_lo < f_hi``.

    Returns
    -------
    float
        Band RMS [X].
    """
    x = checked_signal(signal, fs)
    if not 0.0 <= f_lo < f_hi:
        raise ValueError(f"need 0 <= f_lo < f_hi, got {f_lo!r}, {f_hi!r}")
    n = x.size
    w = sps.get_window("hann", n, fftbins=True)
    X = np.fft.rfft((x - x.mean()) * w)
    f = np.fft.rfftfreq(n, 1.0 / fs)
    power = np.abs(X) ** 2 / (n * np.sum(w * w))
    power[1:] *= 2.0  # one-sided
    if n % 2 == 0:
        power[-1] /= 2.0  # the Nyquist bin has no mirror
    band = (f >= f_lo) & (f <= f_hi)
    return float(np.sqrt(power[band].sum()))
