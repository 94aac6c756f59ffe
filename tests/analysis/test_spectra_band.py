"""Welch spectra and band RMS on signals with known content."""

import numpy as np
import pytest

from maglev.analysis.spectra import amplitude_spectrum, band_rms, psd


@pytest.mark.parametrize("f0", [1.0, 1.03, 6.73, 47.2])
def test_sinusoid_reads_its_amplitude(f0):
    fs = 1000.0
    t = np.arange(30000) / fs
    x = 0.25 * np.sin(2 * np.pi * f0 * t + 0.4) + 0.01
    f, a = amplitude_spectrum(x, fs)
    assert f[1] - f[0] == pytest.approx(0.1)  # the documented resolution
    k = np.argmax(a)
    assert abs(f[k] - f0) <= 0.1
    # flat-top window: scalloping < 0.1 % wherever f0 falls between bins
    assert a[k] == pytest.approx(0.25, rel=2e-3)


def test_psd_integrates_to_variance():
    rng = np.random.default_rng(1)
    x = rng.standard_normal(60000) * 0.2
    f, p = psd(x, 1000.0)
    # white noise: Welch variance estimate within ~2 % (hundreds of averaged bins)
    assert np.sum(p) * (f[1] - f[0]) == pytest.approx(0.04, rel=0.03)


def test_band_rms_of_a_sum_of_sines():
    fs = 1000.0
    t = np.arange(20000) / fs  # 20 s: all components complete whole cycles
    amps = {0.3: 0.5, 1.0: 0.2, 1.7: 0.1, 5.0: 1.0}
    x = sum(a * np.sin(2 * np.pi * f * t) for f, a in amps.items())
    assert band_rms(x, fs, 0.5, 2.0) == pytest.approx(np.sqrt(0.2**2 / 2 + 0.1**2 / 2), rel=1e-9)
    assert band_rms(x, fs, 0.0, 500.0) == pytest.approx(np.sqrt(np.mean(x**2)), rel=1e-9)


def test_band_rms_does_not_leak_a_strong_line_from_outside_the_band():
    # the multibody ride's girder line (6.73 Hz, not a whole number of cycles in 29.5 s) next to
    # the 1-5 Hz band: the rectangular periodogram leaks 3.4 % of its amplitude into the band
    fs = 1000.0
    t = np.arange(29500) / fs
    line = np.sin(2 * np.pi * 6.7291 * t)
    weak = 1e-3 * np.sin(2 * np.pi * 2.0 * t)
    assert band_rms(line, fs, 1.0, 5.0) < 1e-4
    assert band_rms(line + weak, fs, 1.0, 5.0) == pytest.approx(1e-3 / np.sqrt(2), rel=0.02)


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="NaN"):
        psd(np.array([0.0, np.nan, 1.0]), 1000.0)
    with pytest.raises(ValueError, match="f_lo"):
        band_rms(np.zeros(10), 1000.0, 2.0, 1.0)
