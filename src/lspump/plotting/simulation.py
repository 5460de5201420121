"""Figures of a simulation (Figs. 16-20 of the thesis: two signals per figure).

A signal that ends in a limit cycle with many periods over the run would draw as a solid band;
such a figure gets two columns instead: the whole run as the envelope (min and max over two
periods, shaded) with the zoom window marked, and the waveform over the last few periods."""

from __future__ import annotations

from .common import (
    axis_label,
    dense_oscillation,
    display,
    draw_signal,
    new_figure,
    signal_unit,
    zoom_window,
)

__all__ = ["SIM_FIGURES", "plot_simulation"]

SIM_FIGURES = [
    ("fig16_pressures", "x1", "x2"),
    ("fig17_load_margin", "x3", "margin_pressure"),
    ("fig18_pdfcv", "x4", "x5"),
    ("fig19_actuator", "x6", "x7"),
    ("fig20_swash_motor", "swash_angle", "x8"),
]

#: periods shown in the zoom window of a limit cycle
ZOOM_PERIODS = 5.0


def plot_simulation(res) -> dict:
    """``{name: Figure}`` in the Figs. 16-20 layout for a
    :class:`~lspump.solve.simulation.SimulationResult`; a limit cycle as its envelope beside a
    zoom on the last :data:`ZOOM_PERIODS` periods. A system built from components also gets
    one figure ``states_COMPONENT`` per component with states outside Figs. 16-20.

    Parameters
    ----------
    res : SimulationResult
        The run.
    """
    from ..model import equations as model

    figs = {}
    names = set(res.state_names) | set(model.OUTPUT_NAMES)
    if res.params.load_model == "testbed":
        names.add("x3")
    sysm = res.params.system
    units = dict(getattr(sysm, "state_units", {}))
    labels = {} if sysm.is_thesis else dict(sysm.state_labels)
    plan = [(fname, [s for s in (a, b) if s in names]) for fname, a, b in SIM_FIGURES]
    if not sysm.is_thesis:  # a system's other states: one figure per component
        shown = {s for _, pair in plan for s in pair}
        by_comp: dict[str, list[str]] = {}
        for s in res.state_names:
            if s not in shown:
                by_comp.setdefault(sysm.state_component[s], []).append(s)
        plan += [(f"states_{c}", states) for c, states in by_comp.items()]
    for fname, pair in plan:
        if not pair:
            continue
        data = [(s, *display(res.signal(s), signal_unit(s) or units.get(s, ""))) for s in pair]
        freqs = [dense_oscillation(res.t, y) for _, y, _ in data]
        dense = [f for f in freqs if f]
        window = zoom_window(res.t, min(dense), ZOOM_PERIODS) if dense else None
        ncols = 2 if window else 1
        fig, axes = new_figure(
            len(pair),
            ncols,
            figsize=(9.5 if window else 7, 2.6 * len(pair)),
            sharex="col",
            squeeze=False,
            gridspec_kw={"width_ratios": [2, 1]} if window else None,
        )
        for row, ((s, y, unit), f) in enumerate(zip(data, freqs)):
            ax = axes[row, 0]
            zax = axes[row, 1] if window else None
            draw_signal(ax, res.t, y, frequency_hz=f, zoom_ax=zax, window=window)
            title = model.STATE_LABELS.get(s) or labels.get(s) or s.replace("_", " ")
            ax.set_ylabel(axis_label(s, unit))
            ax.set_title(title + (" (limit cycle: envelope)" if f else ""), fontsize=9)
            ax.grid(True, alpha=0.3)
            if zax is not None:
                zax.set_ylabel(axis_label(s, unit))
                zax.set_title(f"last {ZOOM_PERIODS:g} periods ({min(dense):.4g} Hz)", fontsize=9)
                zax.grid(True, alpha=0.3)
        for ax in axes[-1]:
            ax.set_xlabel("time [s]")
        tag = (
            fname.split("_", 1)[0].replace("fig", "cf. Fig. ")
            if fname.startswith("fig")
            else fname.split("_", 1)[1]
        )
        fig.suptitle(f"{res.parameter_set}: {tag}", fontsize=10)
        figs[fname] = fig
    return figs
