"""Signal metrics shared by simulation, verification and validation: min, max, mean,
peak-to-peak and the dominant frequency (FFT, Figs. 31, 33)."""

from __future__ import annotations

import numpy as np

__all__ = ["dominant_frequency", "spectrum", "metrics", "zero_phase_lowpass"]


def dominant_frequency(t: np.ndarray, y: np.ndarray, *, rel_floor: float = 1e-9) -> float | None:
    """Frequency [Hz] of the largest non-DC FFT peak of ``y(t)`` (uniform ``t``).

    The mean is removed, a Hann window applied, the record zero-padded 16x and the peak
    refined by parabolic interpolation of the log magnitude, so a record of a few periods gives
    the frequency to well under 1 %. Returns ``None`` when the signal does not oscillate
    (peak-to-peak below ``rel_floor`` times its magnitude, or fewer than 8 samples).

    Parameters
    ----------
    t : ndarray
        Time [s], uniform.
    y : ndarray
        The signal [any unit].
    rel_floor : float
        Smallest peak-to-peak relative to the signal's magnitude for an oscillation [-].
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
        a, b, c = np.log(mag[k - 1 : k + 2] + 1e-300)
        denom = a - 2 * b + c
        shift = 0.5 * (a - c) / denom if denom != 0 else 0.0
        return float((k + shift) * (freqs[1] - freqs[0]))
    return float(freqs[k])


def spectrum(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum of ``y`` (mean removed): (frequency [Hz], amplitude).

    Parameters
    ----------
    t : ndarray
        Time [s], uniform.
    y : ndarray
        The signal [any unit].
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    dt = (t[-1] - t[0]) / (t.size - 1)
    amp = np.abs(np.fft.rfft(y - y.mean())) * 2 / y.size
    return np.fft.rfftfreq(y.size, dt), amp


def metrics(t: np.ndarray, y: np.ndarray) -> dict[str, float | None]:
    """``min``, ``max``, ``mean``, ``peak_to_peak``, ``dominant_frequency_hz`` of ``y(t)``.

    Parameters
    ----------
    t : ndarray
        Time [s], uniform.
    y : ndarray
        The signal [any unit].
    """
    y = np.asarray(y, float)
    return {
        "min": float(y.min()),
        "max": float(y.max()),
        "mean": float(y.mean()),
        "peak_to_peak": float(np.ptp(y)),
        "dominant_frequency_hz": dominant_frequency(t, y),
    }


def zero_phase_lowpass(y, fc: float, rate: float, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass of a uniformly sampled signal (NumPy only).

    The gain is that of a digital Butterworth filter of ``order`` (bilinear transform,
    pre-warped at ``fc`` [Hz]) run forward and backward, as ``scipy.signal.sosfiltfilt``:
    ``|H|² = 1 / (1 + (tan(π f / rate) / tan(π fc / rate))^(2·order))``, applied in the
    frequency domain. The record is extended at both ends by odd reflection over
    ``12 rate / fc`` samples (more than 25 time constants of the filter's slowest pole at
    order 4) and its end-to-end linear trend is removed before the FFT, so neither the edges
    nor the FFT's periodicity leak into the result (agrees with ``sosfiltfilt`` to ~1e-9 of
    the signal's range away from the first and last 12/fc seconds; measured in the tests).
    Avoids importing ``scipy.signal`` (about 1 s).

    Parameters
    ----------
    y : ndarray
        The signal, uniformly sampled.
    fc : float
        Cut-off frequency [Hz], 0 < fc < rate / 2.
    rate : float
        Sampling rate [Hz], > 0.
    order : int
        Butterworth order, >= 1.
    """
    y = np.asarray(y, dtype=float)
    n = y.size
    if n < 3:
        return y.copy()
    pad = min(n - 1, int(np.ceil(12.0 * rate / fc)))
    ext = np.concatenate([2 * y[0] - y[pad:0:-1], y, 2 * y[-1] - y[-2 : -pad - 2 : -1]])
    trend = np.linspace(ext[0], ext[-1], ext.size)
    m = 1 << int(np.ceil(np.log2(ext.size)))
    f = np.fft.rfftfreq(m, 1.0 / rate)
    ratio = np.tan(np.pi * np.minimum(f, 0.5 * rate * (1 - 1e-12)) / rate) / np.tan(
        np.pi * fc / rate
    )
    gain = 1.0 / (1.0 + ratio ** (2 * order))
    out = np.fft.irfft(np.fft.rfft(ext - trend, m) * gain, m)[: ext.size] + trend
    return out[pad : pad + n]
