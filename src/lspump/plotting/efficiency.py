"""Figures of the efficiency stage (lspump extension, Ch. 8 item 6): power flows and
pressures over a work cycle, the losses by kind, and the energy of each phase.

Long runs are shown as block means (energy-preserving) of at most :data:`MAX_POINTS` points."""

from __future__ import annotations

import numpy as np

from ..units import from_si
from .common import new_figure

__all__ = ["plot_efficiency", "LOSS_GROUPS", "MAX_POINTS"]

MAX_POINTS = 4000
#: Losses shown together (the figures' legend groups) [accounting term names].
LOSS_GROUPS = {
    "FCV metering at the margin": ("fcv_metering",),
    "PDFCV metering (supply and tank edges)": ("pdfcv_supply_edge", "pdfcv_tank_edge"),
    "K_SVA leakage": ("ksva_leakage",),
    "pump leakage (option)": ("pump_leakage_discharge", "pump_leakage_control"),
    "viscous and end stops": ("spool_viscous", "actuator_viscous", "spool_stops", "actuator_stops"),
}


def _blocks(t, *ys):
    """Block means of ``ys`` over at most MAX_POINTS blocks of ``t``."""
    n = t.size
    k = max(1, int(np.ceil(n / MAX_POINTS)))
    if k == 1:
        return (t, *ys)
    m = n // k
    out = [t[: m * k].reshape(m, k).mean(axis=1)]
    out += [np.asarray(y)[: m * k].reshape(m, k).mean(axis=1) for y in ys]
    return tuple(out)


def _phase_marks(ax, acc):
    if len(acc.phases) < 2:
        return
    for i, (_name, a, e) in enumerate(acc.phases):
        if i % 2:
            ax.axvspan(a, e, color="0.93", zorder=0, lw=0)


def _phase_labels(ax, acc):
    if len(acc.phases) < 2:
        return
    for name, a, e in acc.phases:
        ax.text(
            0.5 * (a + e),
            1.01,
            name,
            transform=ax.get_xaxis_transform(),
            ha="center",
            va="bottom",
            fontsize=7,
        )


def _other_losses(keys) -> dict[str, tuple[str, ...]]:
    """A system's component losses (named after their component), one group each."""
    known = {k for ks in LOSS_GROUPS.values() for k in ks}
    return {f"component {k}": (k,) for k in keys if k not in known}


def _loss_groups(acc):
    L = acc.powers["losses"]
    groups = {}
    for label, keys in {**LOSS_GROUPS, **_other_losses(L)}.items():
        arr = sum(L[k] for k in keys if k in L)
        if np.ndim(arr) and np.any(arr != 0):
            groups[label] = arr
    return groups


def plot_efficiency(acc) -> dict:
    """``{"power", "losses", "energy"}`` figures of an EnergyAccount (or CycleEfficiency):

    * ``power``: input, output and loss power [kW] above the discharge and load pressure
      [MPa] and the delivered flow [L/min];
    * ``losses``: the loss power by kind, stacked [kW];
    * ``energy``: energy of each phase split into output, losses and the rest [kJ], with the
      phase's efficiency.

    Parameters
    ----------
    acc : EnergyAccount or CycleEfficiency
        The account.
    """
    P = acc.powers
    t = acc.t
    p_in = sum(P["input"].values())
    p_loss = sum(P["losses"].values())
    title = acc.title or acc.parameter_set or "energy accounting"
    figs = {}

    fig, (a1, a2) = new_figure(2, 1, figsize=(7.5, 5.2), sharex=True)
    tt, yi, yo, yl = _blocks(t, p_in, P["output"], p_loss)
    _phase_marks(a1, acc)
    a1.plot(tt, yi / 1e3, lw=1.0, label="input (shaft + control supply)")
    a1.plot(tt, yo / 1e3, lw=1.0, label="output to the load")
    a1.plot(tt, yl / 1e3, lw=1.0, label="losses")
    a1.set_ylabel("power [kW]")
    a1.grid(True, alpha=0.3)
    a1.legend(fontsize=7, loc="upper right")
    _phase_labels(a1, acc)
    pr = P["pressures"]
    p_ls = pr["x3"] if "x3" in pr else pr["LS"]  # a system: the pressure at the pump's LS port
    tt, x1, x3, q = _blocks(t, pr["x1"], p_ls, P["flows"]["q_delivered"])
    _phase_marks(a2, acc)
    a2.plot(tt, from_si(x1, "MPa"), lw=1.0, color="C3", label="discharge pressure x1")
    a2.plot(tt, from_si(x3, "MPa"), lw=1.0, color="C4", label="load pressure")
    a2.set_ylabel("pressure [MPa]")
    a2.set_xlabel("t [s]")
    a2.grid(True, alpha=0.3)
    b2 = a2.twinx()
    b2.plot(tt, from_si(q, "L/min"), lw=0.9, color="C2", ls="--", label="delivered flow")
    b2.set_ylabel("flow [L/min]")
    h1, l1 = a2.get_legend_handles_labels()
    h2, l2 = b2.get_legend_handles_labels()
    a2.legend(h1 + h2, l1 + l2, fontsize=7, loc="upper right")
    fig.suptitle(f"{title}: efficiency {acc.efficiency:.3f}", fontsize=10)
    figs["power"] = fig

    fig, ax = new_figure(figsize=(7.5, 3.6))
    groups = _loss_groups(acc)
    _phase_marks(ax, acc)
    if groups:
        blocks = _blocks(t, *groups.values())
        ax.stackplot(blocks[0], *[b / 1e3 for b in blocks[1:]], labels=list(groups), alpha=0.85)
        ax.legend(fontsize=7, loc="upper right")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("loss power [kW]")
    ax.grid(True, alpha=0.3)
    _phase_labels(ax, acc)
    ax.set_title(f"{title}: losses", fontsize=9, pad=16 if len(acc.phases) > 1 else 6)
    figs["losses"] = fig

    fig, ax = new_figure(figsize=(7.5, 3.8))
    rows = acc.phase_table()
    names = [r["name"] for r in rows]
    if len(rows) > 1:
        tot = acc.energies()
        rows = rows + [
            {
                "name": "cycle",
                "energy_in_j": tot["energy_in"],
                "energy_out_j": tot["output"],
                "losses_j": tot["losses"],
                "efficiency": acc.efficiency,
            }
        ]
        names.append("whole cycle")
    x = np.arange(len(rows))
    bottom = np.zeros(len(rows))
    parts = {"output": [r["energy_out_j"] for r in rows]}
    for label, keys in {**LOSS_GROUPS, **_other_losses(acc.powers["losses"])}.items():
        vals = [sum(r["losses_j"].get(k, 0.0) for k in keys) for r in rows]
        if any(v != 0 for v in vals):
            parts[label] = vals
    for label, vals in parts.items():
        v = np.asarray(vals) / 1e3
        ax.bar(x, v, bottom=bottom, label=label, width=0.6)
        bottom += v
    for xi, r, top in zip(x, rows, bottom):
        if r["efficiency"] is not None:
            ax.text(xi, top, f"{100 * r['efficiency']:.1f} %", ha="center", va="bottom", fontsize=7)
    ax.set_ylim(0, 1.12 * max(float(bottom.max()), 1e-9))
    ax.set_xticks(x, names, fontsize=8)
    ax.set_ylabel("energy [kJ]")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"{title}: energy by phase (label: efficiency)", fontsize=9)
    figs["energy"] = fig
    return figs
