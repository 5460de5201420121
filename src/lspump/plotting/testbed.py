"""Figures of the test-bed stage: a run, a test-bed simulation, a validation (Figs. 21-22,
29, 31, 33) and the correlation of calibrated parameters."""

from __future__ import annotations

import numpy as np

from ..units import from_si
from .common import new_figure

__all__ = ["plot_test_data", "plot_test_simulation", "plot_validation", "plot_correlation"]


def _axes(title, xlabel, ylabel, size=(8, 3.2)):
    fig, ax = new_figure(figsize=size)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    return fig, ax


def plot_test_data(d):
    """Load and discharge pressure of a run (and its flow).

    Parameters
    ----------
    d : TestData
        The run.
    """
    kind = "SYNTHETIC run" if d.synthetic else "run"
    fig, ax = _axes(f"{kind} {d.source}", "time [s]", "pressure [MPa]")
    ax.plot(d.t, from_si(d.discharge_pressure, "MPa"), lw=0.6, label="discharge pressure")
    ax.plot(d.t, from_si(d.load_pressure, "MPa"), lw=0.6, label="load pressure")
    ax.legend(fontsize=8)
    return fig


def plot_test_simulation(s):
    """Measured against predicted discharge pressure (and flow) of a test-bed simulation.

    Parameters
    ----------
    s : TestSimulation
        The test-bed simulation.
    """
    fig, ax = _axes("test-bed simulation", "time [s]", "pressure [MPa]")
    ax.plot(s.t, from_si(s.discharge_pressure, "MPa"), lw=0.8, label="discharge (model)")
    ax.plot(s.t, from_si(s.load_input, "MPa"), lw=0.6, label="load pressure (input)")
    ax.plot(s.t, from_si(s.margin, "MPa"), lw=0.6, label="margin (model)")
    ax.legend(fontsize=8)
    return fig


def plot_validation(r, fft_set: int | None = None) -> dict:
    """``{"pressure", "flow", "rmse", "fft"}`` figures of a ValidationResult.

    Parameters
    ----------
    r : ValidationResult
        The validation.
    fft_set : int, optional
        The set whose spectrum is drawn, 1-based; default the one with the largest RMSE.
    """
    d, s = r.data, r.sim
    tag = "SYNTHETIC data: " if d.synthetic else ""
    figs = {}
    fig, ax = _axes(f"{tag}pump discharge pressure (cf. Fig. 21)", "time [s]", "pressure [MPa]")
    ax.plot(d.t, from_si(d.discharge_pressure, "MPa"), lw=0.6, label="data")
    ax.plot(s.t, from_si(s.discharge_pressure, "MPa"), lw=0.9, label="model")
    ax.plot(d.t, from_si(d.load_pressure, "MPa"), lw=0.5, alpha=0.6, label="load pressure (input)")
    figs["pressure"] = fig
    fig, ax = _axes(f"{tag}flow (cf. Fig. 22)", "time [s]", "flow [L/min]", (8, 3.0))
    if d.flow is not None:
        ax.plot(d.t, from_si(d.flow, "L/min"), lw=0.6, label="data")
    ax.plot(s.t, from_si(s.flow, "L/min"), lw=0.9, label="model (FCV flow)")
    figs["flow"] = fig
    fig, ax = _axes(f"{tag}RMSE per set (cf. Fig. 29)", "data set [-]", "RMSE [kPa]", (6, 3.0))
    idx = np.arange(1, r.rmse_sets.size + 1)
    ph = np.asarray(r.set_phases)
    for key, mk in (("I", "o-"), ("D", "s-")):
        ax.plot(idx[ph == key], from_si(r.rmse_sets[ph == key], "kPa"), mk, ms=4, label=key)
    figs["rmse"] = fig
    k = fft_set or int(np.argmax(r.rmse_sets)) + 1
    f, ad, am = r.fft(k)
    fig, ax = _axes(
        f"{tag}FFT of set {k} (cf. Figs. 31, 33)", "frequency [Hz]", "amplitude [kPa]", (6, 3.0)
    )
    sel = f <= 100
    ax.semilogy(f[sel][1:], from_si(ad[sel][1:], "kPa"), lw=0.8, label="data")
    ax.semilogy(f[sel][1:], from_si(am[sel][1:], "kPa"), lw=0.8, label="model")
    figs["fft"] = fig
    for fig in figs.values():
        fig.axes[0].legend(fontsize=8)
    return figs


def plot_correlation(keys, correlation):
    """The correlation matrix of calibrated parameters [-].

    Parameters
    ----------
    keys : sequence of str
        The calibrated keys.
    correlation : ndarray
        Their correlation matrix [-], (k, k).
    """
    fig, ax = new_figure(figsize=(4 + 0.4 * len(keys), 3.5))
    im = ax.imshow(correlation, vmin=-1, vmax=1, cmap="coolwarm")
    ax.set_xticks(range(len(keys)), keys, rotation=45)
    ax.set_yticks(range(len(keys)), keys)
    fig.colorbar(im, ax=ax, label="correlation [-]")
    ax.set_title("correlation of estimates", fontsize=9)
    return fig
