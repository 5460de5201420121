"""Signal metrics shared by simulation, verification and validation: min, max, mean,
peak-to-peak and the dominant frequency (FFT, Figs. 31, 33)."""

from __future__ import annotations

import numpy as np


def dominant_frequency(t: np.ndarray, y: np.ndarray, *, rel_floor: float = 1e-9) -> float | None:
    """Frequency [Hz] of the largest non-DC FFT peak of ``y(t)`` (uniform ``t``).

    The mean is removed, a Hann window applied, the record zero-padded 16x and the peak
    refined by parabolic interpolation of the log magnitude, so a record of a few periods gives
    the frequency to well under 1 %. Returns ``None`` when the signal does not oscillate
    (peak-to-peak below ``rel_floor`` times its magnitude, or fewer than 8 samples).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    if y.size < 8:
        return None
    ptp = float(np.ptp(y))
    scale = max(float(np.max(np.abs(y))), 1e-300)
    if ptp <= rel_floor * scale or ptp == 0.0:
        return None
    dt = (t[-1] - t[0]) / (t.size - 1)
    yy = (y - y.mean()) * np.hanning(y.size)
    nfft = 1 << int(np.ceil(np.log2(y.size * 16)))
    mag = np.abs(np.fft.rfft(yy, nfft))
    freqs = np.fft.rfftfreq(nfft, dt)
    k0 = max(1, int(np.ceil(nfft / y.size)))  # skip the DC lobe of the window
    k = k0 + int(np.argmax(mag[k0:]))
    if 1 <= k < mag.size - 1:
        a, b, c = np.log(mag[k - 1:k + 2] + 1e-300)
        denom = a - 2 * b + c
        shift = 0.5 * (a - c) / denom if denom != 0 else 0.0
        return float((k + shift) * (freqs[1] - freqs[0]))
    return float(freqs[k])


def spectrum(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum of ``y`` (mean removed): (frequency [Hz], amplitude)."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    dt = (t[-1] - t[0]) / (t.size - 1)
    amp = np.abs(np.fft.rfft(y - y.mean())) * 2 / y.size
    return np.fft.rfftfreq(y.size, dt), amp


def metrics(t: np.ndarray, y: np.ndarray) -> dict[str, float | None]:
    """``min``, ``max``, ``mean``, ``peak_to_peak``, ``dominant_frequency_hz`` of ``y(t)``."""
    y = np.asarray(y, float)
    return {
        "min": float(y.min()),
        "max": float(y.max()),
        "mean": float(y.mean()),
        "peak_to_peak": float(np.ptp(y)),
        "dominant_frequency_hz": dominant_frequency(t, y),
    }
