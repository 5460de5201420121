"""Figure helpers: matplotlib :class:`~matplotlib.figure.Figure` objects built without pyplot
(so plotting never changes the user's backend or pyplot state), display units, atomic saving."""

from __future__ import annotations

import os
from pathlib import Path

from ..io import Outputs, atomic_write, check_output_dir
from ..model import equations as model
from ..units import from_si

__all__ = ["new_figure", "display", "axis_label", "save_figure", "save_figures",
           "figure_writer", "fig_to_base64", "FIGURE_FORMATS"]

FIGURE_FORMATS = (".png", ".svg", ".pdf")

#: SI unit -> the unit figures show it in
_DISPLAY = {"Pa": "MPa", "m": "mm", "m/s": "mm/s", "rad": "deg", "m^3/s": "L/min"}


def new_figure(nrows: int = 1, ncols: int = 1, *, figsize=(6.5, 4.0), **subplot_kw):
    """``(Figure, axes)`` without pyplot (``axes`` as ``Figure.subplots`` returns it)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots(nrows, ncols, **subplot_kw)


def display(values, si_unit: str):
    """``(values in the display unit, that unit)`` for an SI unit (Pa -> MPa, m -> mm, ...)."""
    unit = _DISPLAY.get(si_unit)
    if unit is None:
        return values, si_unit
    return from_si(values, unit), unit


def signal_unit(name: str) -> str:
    """The SI unit of a state, output or input name."""
    return (model.STATE_UNITS.get(name) or model.OUTPUT_UNITS.get(name)
            or model.INPUT_UNITS.get(name, ""))


def axis_label(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit else name


def figure_writer(fig, suffix: str):
    """``writer(tmp)`` saving ``fig`` in the format of ``suffix`` (.png, .svg, .pdf)."""
    fmt = suffix.lower().lstrip(".")

    def write(tmp: str) -> None:
        fig.savefig(tmp, format=fmt, dpi=110)

    return write


def save_figure(fig, path: str | os.PathLike) -> Path:
    """Write one figure atomically; the format follows the suffix (.png, .svg, .pdf)."""
    from ..io import check_output_path

    path = check_output_path(path, FIGURE_FORMATS, "figure")
    return atomic_write(path, figure_writer(fig, path.suffix))


def save_figures(figs: dict, directory: str | os.PathLike, formats=(".png",)) -> list[Path]:
    """Write ``{name: Figure}`` into ``directory`` (created if needed), every file or none."""
    d = check_output_dir(directory, "figure folder")
    out = Outputs()
    for name, fig in figs.items():
        for suf in formats:
            out.add(d / f"{name}{suf}", figure_writer(fig, suf))
    return out.commit()


def fig_to_base64(fig) -> str:
    """The figure as a base64 PNG (for self-contained HTML)."""
    import base64
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    return base64.b64encode(buf.getvalue()).decode("ascii")
