"""Signal metrics: the dominant frequency (FFT) and the zero-phase low-pass."""

import numpy as np
import pytest

from lspump.signals import dominant_frequency


def test_dominant_frequency_closed_form():
    t = np.linspace(0, 2, 2001)
    assert dominant_frequency(t, 3 + np.sin(2 * np.pi * 7.3 * t)) == pytest.approx(7.3, rel=2e-3)
    assert dominant_frequency(t, np.full_like(t, 5.0)) is None


def test_zero_phase_lowpass_matches_scipy_and_closed_form():
    """The NumPy zero-phase Butterworth equals scipy's sosfiltfilt away from the edges, and
    has the closed-form gain |H|² = 1/2 at the cut-off and the DC gain 1."""
    from scipy.signal import butter, sosfiltfilt

    from lspump.signals import zero_phase_lowpass

    rate, fc = 1000.0, 30.0
    rng = np.random.default_rng(7)
    y = np.cumsum(rng.normal(size=6000)) + rng.normal(size=6000)
    a = sosfiltfilt(butter(4, fc / (rate / 2), output="sos"), y)
    b = zero_phase_lowpass(y, fc, rate)
    edge = int(12 * rate / fc)
    assert np.abs(a - b)[edge:-edge].max() < 1e-9 * np.ptp(y)
    t = np.arange(20000) / rate
    s = zero_phase_lowpass(3.0 + np.sin(2 * np.pi * fc * t), fc, rate)
    mid = slice(5000, 15000)
    assert (s[mid].max() - s[mid].min()) / 2 == pytest.approx(0.5, rel=1e-3)
    assert s[mid].mean() == pytest.approx(3.0, abs=1e-6)
