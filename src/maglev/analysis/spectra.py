"""Spectra of sampled signals: Welch PSD, amplitude spectrum, band RMS.

Choices (stated once):

* Resolution: segments of ``fs / resolution_hz`` samples, default ``resolution_hz = 0.1`` Hz (10 s
  segments): fine enough to resolve the 1 Hz suspension eigenfrequency (its half-power bandwidth
  is 2 zeta f0 = 0.4 Hz at zeta = 0.2) while a 30 s run still gives 5 half-overlapping segments to
  average. Records shorter than one segment use the whole record as one segment.
* Window: ``psd`` uses a Hann window (low leakage, density scaling exact for broadband signals);
  ``amplitude_spectrum`` uses a flat-top window, so a sinusoid reads its amplitude within 0.1 %
  wherever it falls between bins (at the price of a main lobe ~4 bins wide).
* 50 % overlap, mean removed per segment (``detrend="constant"``), one-sided.
* ``band_rms`` (defined in ``maglev.band_rms`` so that the benchmarks below ``analysis`` use
  the same one): a Hann-windowed periodogram of the whole record summed over the band.
"""

from __future__ import annotations

import numpy as np
from scipy import signal as sps

from maglev.band_rms import band_rms, checked_signal

DEFAULT_RESOLUTION_HZ = 0.1

__all__ = ["DEFAULT_RESOLUTION_HZ", "amplitude_spectrum", "band_rms", "psd"]


def _nperseg(n: int, fs: float, resolution_hz: float) -> int:
    if not resolution_hz > 0:
        raise ValueError(f"resolution_hz must be > 0, got {resolution_hz!r}")
    return int(min(n, round(fs / resolution_hz)))


def psd(signal: np.ndarray, fs: float, *, resolution_hz: float = DEFAULT_RESOLUTION_HZ
        ) -> tuple[np.ndarray, np.ndarray]:
    """One-sided power spectral density (Welch, Hann, 50 % overlap).

    Parameters
    ----------
    signal : array_like, shape (n,)
        Samples in unit ``X``.
    fs : float
        Sampling rate [Hz].
    resolution_hz : float
        Bin spacing [Hz] (segment length ``fs / resolution_hz``).

    Returns
    -------
    f : numpy.ndarray, shape (m,)
        Frequencies [Hz].
    Pxx : numpy.ndarray, shape (m,)
        PSD [X^2/Hz]; ``sum(Pxx) * df`` is the variance.
    """
    x = checked_signal(signal, fs)
    return sps.welch(x, fs=fs, window="hann", nperseg=_nperseg(x.size, fs, resolution_hz),
                     detrend="constant", scaling="density")


def amplitude_spectrum(signal: np.ndarray, fs: float, *,
                       resolution_hz: float = DEFAULT_RESOLUTION_HZ
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Peak-amplitude spectrum (Welch, flat-top window, 50 % overlap).

    A component ``A sin(2 pi f t)`` shows as a peak of height ``A`` at ``f``.

    Parameters
    ----------
    signal : array_like, shape (n,)
        Samples in unit ``X``.
    fs : float
        Sampling rate [Hz].
    resolution_hz : float
        Bin spacing [Hz].

    Returns
    -------
    f : numpy.ndarray, shape (m,)
        Frequencies [Hz].
    amplitude : numpy.ndarray, shape (m,)
        Amplitude [X].
    """
    x = checked_signal(signal, fs)
    f, p = sps.welch(x, fs=fs, window="flattop", nperseg=_nperseg(x.size, fs, resolution_hz),
                     detrend="constant", scaling="spectrum")
    return f, np.sqrt(2.0 * p)
