"""Figure helpers: matplotlib :class:`~matplotlib.figure.Figure` objects built without pyplot
(so plotting never changes the user's backend or pyplot state), display units, atomic saving."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import LspumpError
from ..io import Outputs, atomic_write, check_output_dir
from ..model import equations as model
from ..units import from_si

__all__ = [
    "new_figure",
    "display",
    "axis_label",
    "save_figure",
    "save_figures",
    "figure_writer",
    "fig_to_base64",
    "FIGURE_FORMATS",
    "parse_plot_formats",
    "dense_oscillation",
    "envelope",
    "draw_signal",
    "zoom_window",
    "key_label",
    "key_unit",
]

FIGURE_FORMATS = (".png", ".svg", ".pdf")

#: SI unit -> the unit figures show it in
_DISPLAY = {"Pa": "MPa", "m": "mm", "m/s": "mm/s", "rad": "deg", "m^3/s": "L/min"}


def new_figure(nrows: int = 1, ncols: int = 1, *, figsize=(6.5, 4.0), **subplot_kw):
    """``(Figure, axes)`` without pyplot (``axes`` as ``Figure.subplots`` returns it).

    Parameters
    ----------
    nrows, ncols : int
        Subplot grid, >= 1.
    figsize : (float, float)
        Figure size [in].
    **subplot_kw
        Keywords of :meth:`matplotlib.figure.Figure.subplots` (``sharex``, ...).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots(nrows, ncols, **subplot_kw)


def display(values, si_unit: str):
    """``(values in the display unit, that unit)`` for an SI unit (Pa -> MPa, m -> mm, ...).

    Parameters
    ----------
    values : array_like
        Values in SI [si_unit].
    si_unit : str
        Their SI unit (``"Pa"``, ``"m"``, ``"m^3/s"``, ...).
    """
    unit = _DISPLAY.get(si_unit)
    if unit is None:
        return values, si_unit
    return from_si(values, unit), unit


def signal_unit(name: str) -> str:
    """The SI unit of a state, output or input name."""
    return (
        model.STATE_UNITS.get(name)
        or model.OUTPUT_UNITS.get(name)
        or model.INPUT_UNITS.get(name, "")
    )


def axis_label(name: str, unit: str) -> str:
    """``"name [unit]"`` (``name`` alone when ``unit`` is empty).

    Parameters
    ----------
    name : str
        The quantity.
    unit : str
        Its unit ("" for none).
    """
    return f"{name} [{unit}]" if unit else name


def key_unit(key: str) -> str:
    """The SI unit of a parameter key (``"-"`` for a dimensionless or unknown key).

    Parameters
    ----------
    key : str
        A parameter key.
    """
    from ..model.parameters import Parameters

    for f in dataclasses.fields(Parameters):
        if f.name == key:
            return f.metadata.get("unit") or "-"
    return "-"


def key_label(key: str, unit: str | None = None) -> str:
    """Axis label of a parameter key with its unit (``"K_AG [N s/m]"``, ``"beta [Pa]"``).

    Parameters
    ----------
    key : str
        A parameter key.
    unit : str, optional
        The unit shown; default the key's SI unit (:func:`key_unit`).
    """
    return axis_label(key, unit or key_unit(key))


def parse_plot_formats(text: str | None, option: str = "--plot-format") -> tuple[str, ...]:
    """``"png"``, ``"svg,pdf"``, ``"png|svg|pdf"`` or ``"all"`` as suffixes (``(".png",)``);
    ``None`` gives PNG. An unknown format is one error naming ``option``.

    Parameters
    ----------
    text : str or None
        The formats as given.
    option : str
        The CLI option named in messages.
    """
    if text is None:
        return (".png",)
    raw = [p.strip().lower().lstrip(".") for p in str(text).replace("|", ",").split(",")]
    names = [p for p in raw if p]
    if names == ["all"]:
        return FIGURE_FORMATS
    valid = [f.lstrip(".") for f in FIGURE_FORMATS]
    bad = [p for p in names if p not in valid]
    if bad or not names:
        raise LspumpError(
            f"{option} {text!r}: use png, svg or pdf (several separated by commas, or all)"
        )
    return tuple(dict.fromkeys(f".{p}" for p in names))


def figure_writer(fig, suffix: str, provenance: Mapping[str, Any] | None = None):
    """``writer(tmp)`` saving ``fig`` in the format of ``suffix`` (.png, .svg, .pdf), with
    lspump (and, given ``provenance``, its one-line summary) in the file's metadata.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    suffix : str
        ``".png"``, ``".svg"`` or ``".pdf"``.
    provenance : mapping, optional
        Provenance record (:func:`lspump.provenance.provenance`).
    """
    from ..provenance import figure_metadata

    fmt = suffix.lower().lstrip(".")
    meta = figure_metadata(fmt, provenance)

    def write(tmp: str) -> None:
        fig.savefig(tmp, format=fmt, dpi=110, metadata=meta)

    return write


def save_figure(fig, path: str | os.PathLike, provenance: Mapping[str, Any] | None = None) -> Path:
    """Write one figure atomically; the format follows the suffix (.png, .svg, .pdf).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or path-like
        The file written (.png, .svg or .pdf).
    provenance : mapping, optional
        Provenance record stored in the file's metadata (PNG text chunks, SVG/PDF metadata).
    """
    from ..io import check_output_path

    path = check_output_path(path, FIGURE_FORMATS, "figure")
    return atomic_write(path, figure_writer(fig, path.suffix, provenance))


def save_figures(
    figs: dict,
    directory: str | os.PathLike,
    formats=(".png",),
    provenance: Mapping[str, Any] | None = None,
) -> list[Path]:
    """Write ``{name: Figure}`` into ``directory`` (created if needed) in every format of
    ``formats`` (suffixes), every file or none.

    Parameters
    ----------
    figs : dict of str to Figure
        The figures by file stem.
    directory : str or path-like
        The folder written.
    formats : sequence of str
        File suffixes (``".png"``, ``".svg"``, ``".pdf"``).
    provenance : mapping, optional
        Provenance record stored in each file's metadata.
    """
    d = check_output_dir(directory, "figure folder")
    out = Outputs()
    for name, fig in figs.items():
        for suf in formats:
            out.add(d / f"{name}{suf}", figure_writer(fig, suf, provenance))
    return out.commit()


# ------------------------------------------------------------------ dense oscillations
def dense_oscillation(
    t, y, *, min_cycles: float = 40.0, rel_amplitude: float = 0.02
) -> float | None:
    """The frequency [Hz] of a sustained oscillation of ``y(t)`` too dense to draw as one line
    (at least ``min_cycles`` periods over the run, and a peak-to-peak over the second half of
    at least ``rel_amplitude`` of the whole run's), else ``None``.

    Parameters
    ----------
    t : ndarray
        Time [s], increasing.
    y : ndarray
        The signal [any unit].
    min_cycles : float
        Fewest periods over the run for "dense" [-], > 0.
    rel_amplitude : float
        Smallest second-half peak-to-peak relative to the whole run's [-], > 0.
    """
    from ..signals import dominant_frequency

    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.size < 64 or not np.all(np.isfinite(y)):
        return None
    span = float(t[-1] - t[0])
    tail = t >= t[0] + 0.5 * span
    p_all, p_tail = float(np.ptp(y)), float(np.ptp(y[tail]))
    if p_all <= 0.0 or p_tail < rel_amplitude * p_all:
        return None
    f = dominant_frequency(t[tail], y[tail])
    if f is None or f * span < min_cycles:
        return None
    return f


def envelope(t, y, block: int):
    """``(t_mid, lower, upper)``: min and max of ``y`` over consecutive blocks of ``block``
    samples (a last, shorter block included).

    Parameters
    ----------
    t : ndarray
        Time [s].
    y : ndarray
        The signal [any unit].
    block : int
        Samples per block, >= 1.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    block = max(1, int(block))
    n = (y.size // block) * block
    if n == 0:
        return t, y, y
    yb = y[:n].reshape(-1, block)
    tm = t[:n].reshape(-1, block).mean(axis=1)
    lo, hi = yb.min(axis=1), yb.max(axis=1)
    if n < y.size:
        rest = y[n:]
        tm = np.r_[tm, t[n:].mean()]
        lo, hi = np.r_[lo, rest.min()], np.r_[hi, rest.max()]
    return tm, lo, hi


def zoom_window(t, frequency_hz: float, periods: float = 5.0) -> tuple[float, float]:
    """The last ``periods`` periods of the run [s].

    Parameters
    ----------
    t : ndarray
        Time of the run [s].
    frequency_hz : float
        The oscillation's frequency [Hz], > 0.
    periods : float
        Periods in the window [-], > 0.
    """
    t1 = float(t[-1])
    return max(float(t[0]), t1 - periods / frequency_hz), t1


def draw_signal(
    ax,
    t,
    y,
    *,
    color="C0",
    label=None,
    frequency_hz: float | None = None,
    zoom_ax=None,
    window: tuple[float, float] | None = None,
    lw: float = 0.8,
):
    """Draw ``y(t)`` on ``ax``: a line, or, for a dense oscillation (``frequency_hz`` given,
    see :func:`dense_oscillation`), its envelope (min and max over two periods, shaded) with
    the ``window`` marked; ``zoom_ax`` gets the waveform inside ``window``.

    Parameters
    ----------
    ax : matplotlib Axes
        The axes.
    t : ndarray
        Time [s].
    y : ndarray
        The signal [display unit].
    color : str
        Matplotlib colour.
    label : str, optional
        Legend label.
    frequency_hz : float, optional
        Frequency of a dense oscillation [Hz] (:func:`dense_oscillation`): draw its envelope.
    zoom_ax : matplotlib Axes, optional
        Axes for the waveform inside ``window``.
    window : (float, float), optional
        The zoom window [s].
    lw : float
        Line width [pt].
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if frequency_hz:
        dt = float(t[-1] - t[0]) / max(t.size - 1, 1)
        block = max(2, int(round(2.0 / (frequency_hz * dt))))
        tm, lo, hi = envelope(t, y, block)
        ax.fill_between(tm, lo, hi, color=color, alpha=0.25, lw=0)
        ax.plot(tm, lo, color=color, lw=lw)
        ax.plot(
            tm,
            hi,
            color=color,
            lw=lw,
            label=(f"{label}: " if label else "") + "envelope (min/max over 2 periods)",
        )
    else:
        ax.plot(t, y, color=color, lw=lw, label=label)
    if zoom_ax is not None and window is not None:
        sel = (t >= window[0]) & (t <= window[1])
        zoom_ax.plot(t[sel], y[sel], color=color, lw=1.0, label=label)
        zoom_ax.set_xlim(*window)
        ax.axvspan(*window, color="0.5", alpha=0.15, lw=0)


def fig_to_base64(fig) -> str:
    """The figure as a base64 PNG (for self-contained HTML).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    """
    import base64
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    return base64.b64encode(buf.getvalue()).decode("ascii")
