"""Figures (matplotlib is imported lazily, only when a plot is asked for)."""

from __future__ import annotations

import os
from pathlib import Path

from . import model

# Figs. 16-20 of the thesis: two signals per figure.
SIM_FIGURES = [
    ("fig16_pressures", "x1", "x2"),
    ("fig17_load_margin", "x3", "margin_pressure"),
    ("fig18_pdfcv", "x4", "x5"),
    ("fig19_actuator", "x6", "x7"),
    ("fig20_swash_motor", "swash_angle", "x8"),
]

_SCALE = {"Pa": (1e-6, "MPa"), "m": (1e3, "mm"), "m/s": (1e3, "mm/s"), "rad": (180 / 3.141592653589793, "deg")}


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _unit(name: str) -> str:
    return model.STATE_UNITS.get(name) or model.OUTPUT_UNITS.get(name, "")


def _label(name: str) -> str:
    return model.STATE_LABELS.get(name, name.replace("_", " "))


def plot_simulation(res, directory: str | os.PathLike | None = None):
    """Figs. 16-20 layout for a :class:`~lspump.simulate.SimulationResult`."""
    plt = _plt()
    figs = []
    names = set(res.state_names) | set(model.OUTPUT_NAMES)
    if res.params.load_model == "testbed":
        names.add("x3")
    for fname, a, b in SIM_FIGURES:
        pair = [s for s in (a, b) if s in names]
        if not pair:
            continue
        fig, axes = plt.subplots(len(pair), 1, figsize=(7, 2.6 * len(pair)), sharex=True,
                                 squeeze=False)
        for ax, s in zip(axes[:, 0], pair):
            f, u = _SCALE.get(_unit(s), (1.0, _unit(s)))
            ax.plot(res.t, res.signal(s) * f, lw=0.8)
            ax.set_ylabel(f"{s} [{u}]")
            ax.set_title(_label(s), fontsize=9)
            ax.grid(True, alpha=0.3)
        axes[-1, 0].set_xlabel("time [s]")
        fig.suptitle(f"{res.parameter_set}: {fname.split('_', 1)[0].replace('fig', 'cf. Fig. ')}",
                     fontsize=10)
        fig.tight_layout()
        figs.append((fname, fig))
    if directory is not None:
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        for fname, fig in figs:
            fig.savefig(d / f"{fname}.png", dpi=110)
    return [f for _, f in figs]


def fig_to_base64(fig) -> str:
    import base64
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    return base64.b64encode(buf.getvalue()).decode("ascii")
