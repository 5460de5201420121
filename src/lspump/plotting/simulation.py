"""Figures of a simulation (Figs. 16-20 of the thesis: two signals per figure)."""

from __future__ import annotations

from .common import axis_label, display, new_figure, signal_unit

__all__ = ["SIM_FIGURES", "plot_simulation"]

SIM_FIGURES = [
    ("fig16_pressures", "x1", "x2"),
    ("fig17_load_margin", "x3", "margin_pressure"),
    ("fig18_pdfcv", "x4", "x5"),
    ("fig19_actuator", "x6", "x7"),
    ("fig20_swash_motor", "swash_angle", "x8"),
]


def plot_simulation(res) -> dict:
    """``{name: Figure}`` in the Figs. 16-20 layout for a
    :class:`~lspump.solve.simulation.SimulationResult`."""
    from ..model import equations as model

    figs = {}
    names = set(res.state_names) | set(model.OUTPUT_NAMES)
    if res.params.load_model == "testbed":
        names.add("x3")
    for fname, a, b in SIM_FIGURES:
        pair = [s for s in (a, b) if s in names]
        if not pair:
            continue
        fig, axes = new_figure(len(pair), 1, figsize=(7, 2.6 * len(pair)), sharex=True,
                               squeeze=False)
        for ax, s in zip(axes[:, 0], pair):
            y, unit = display(res.signal(s), signal_unit(s))
            ax.plot(res.t, y, lw=0.8)
            ax.set_ylabel(axis_label(s, unit))
            ax.set_title(model.STATE_LABELS.get(s, s.replace("_", " ")), fontsize=9)
            ax.grid(True, alpha=0.3)
        axes[-1, 0].set_xlabel("time [s]")
        fig.suptitle(f"{res.parameter_set}: {fname.split('_', 1)[0].replace('fig', 'cf. Fig. ')}",
                     fontsize=10)
        figs[fname] = fig
    return figs
