"""Figures of design campaigns and sensitivities: stability maps projected on two keys with
the stable/hunting boundary, the distribution of the stability margin, the margin against
each key, sensitivity indices, and the ranking of exact eigenvalue sensitivities. The
functions take plain data (dicts and arrays), not result objects."""

from __future__ import annotations

import numpy as np

from .common import key_label, new_figure

__all__ = [
    "plot_stability_map",
    "plot_margin_histogram",
    "plot_margin_vs_keys",
    "plot_indices",
    "plot_sensitivity_ranking",
]


def plot_stability_map(m: dict, boundary=()):
    """Fraction of unstable designs per bin (``m`` from
    :func:`lspump.campaign.analysis.stability_map`), the designs as points (red: unstable) and
    the boundary polylines in black.

    Parameters
    ----------
    m : dict
        A :func:`lspump.campaign.analysis.stability_map`.
    boundary : sequence of ndarray
        Boundary polylines ``(k, 2)`` [SI] (:func:`lspump.campaign.analysis.boundary`).
    """
    fig, ax = new_figure(figsize=(6.5, 5))
    xe, ye = np.asarray(m["x_edges"]), np.asarray(m["y_edges"])
    frac = np.ma.masked_invalid(m["fraction_unstable"])
    mesh = ax.pcolormesh(xe, ye, frac, cmap="RdYlGn_r", vmin=0, vmax=1, shading="flat", alpha=0.8)
    fig.colorbar(mesh, ax=ax, label="fraction unstable [-]")
    pts = m.get("points")
    if pts is not None and len(pts["x"]) <= 20000:
        un = np.asarray(pts["unstable"], dtype=bool)
        ax.scatter(pts["x"][~un], pts["y"][~un], s=4, c="k", alpha=0.35, lw=0, label="stable")
        ax.scatter(pts["x"][un], pts["y"][un], s=4, c="C3", alpha=0.6, lw=0, label="unstable")
    for i, ln in enumerate(boundary):
        ln = np.asarray(ln)
        ax.plot(ln[:, 0], ln[:, 1], "k-", lw=1.8, label="boundary" if i == 0 else None)
    if m.get("log_x"):
        ax.set_xscale("log")
    if m.get("log_y"):
        ax.set_yscale("log")
    ax.set_xlim(xe[0], xe[-1])
    ax.set_ylim(ye[0], ye[-1])
    ax.set_xlabel(key_label(m["x"]))
    ax.set_ylabel(key_label(m["y"]))
    ax.set_title(f"stability map: {m['y']} over {m['x']}", fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="best")
    return fig


def plot_margin_histogram(max_real, title: str = "stability margin"):
    """Histogram of ``max_real`` [rad/s] (the largest real part of the eigenvalues), the
    stable side in green, the hunting side in red.

    Parameters
    ----------
    max_real : array_like
        The largest real part of the eigenvalues of each design [rad/s].
    title : str
        Figure title.
    """
    v = np.asarray(max_real, dtype=float)
    v = v[np.isfinite(v)]
    fig, ax = new_figure(figsize=(6.5, 3.8))
    if v.size:
        bins = np.histogram_bin_edges(v, bins=min(60, max(10, int(np.sqrt(v.size)))))
        ax.hist(v[v <= 0], bins=bins, color="C2", alpha=0.8, label="stable")
        ax.hist(v[v > 0], bins=bins, color="C3", alpha=0.8, label="unstable")
        ax.legend(fontsize=8)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlabel("max real part of the eigenvalues [rad/s]")
    ax.set_ylabel("designs [count]")
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    return fig


def plot_margin_vs_keys(values: dict, max_real, log: dict | None = None):
    """The margin against each key (one panel per key), unstable designs in red.

    Parameters
    ----------
    values : dict of str to array_like
        The designs' values of each key [SI units of each key].
    max_real : array_like
        The largest real part of the eigenvalues of each design [rad/s].
    log : dict of str to bool, optional
        Keys drawn on a log axis.
    """
    log = log or {}
    keys = list(values)
    n = max(1, len(keys))
    cols = min(n, 3)
    rows = -(-n // cols)
    fig, axes = new_figure(rows, cols, figsize=(3.2 * cols, 2.8 * rows), squeeze=False)
    mr = np.asarray(max_real, dtype=float)
    for i, k in enumerate(keys):
        ax = axes[i // cols][i % cols]
        x = np.asarray(values[k], dtype=float)
        un = mr > 0
        ax.scatter(x[~un], mr[~un], s=3, c="C2", lw=0, alpha=0.6)
        ax.scatter(x[un], mr[un], s=3, c="C3", lw=0, alpha=0.6)
        ax.axhline(0, color="k", lw=0.6)
        if log.get(k):
            ax.set_xscale("log")
        ax.set_xlabel(key_label(k), fontsize=8)
        ax.set_ylabel("max real [rad/s]", fontsize=8)
        ax.grid(True, alpha=0.3)
    for j in range(len(keys), rows * cols):
        axes[j // cols][j % cols].set_visible(False)
    return fig


def plot_indices(blocks: list):
    """Bars of sensitivity indices (``S1`` and, if present, ``ST``, with their intervals), one
    panel per output.

    Parameters
    ----------
    blocks : list of IndexBlock
        Index blocks (records with ``output``, ``method``, ``keys``, ``S1``, ``S1_conf``,
        ``ST``, ``ST_conf``) of :func:`lspump.campaign.analysis.sobol_indices` or
        :func:`~lspump.campaign.analysis.first_order_indices`.
    """
    n = len(blocks)
    fig, axes = new_figure(1, n, figsize=(4.2 * n, 3.6), squeeze=False)
    for ax, b in zip(axes[0], blocks):
        keys = list(b.keys)
        x = np.arange(len(keys))
        total = b.ST is not None
        w = 0.38 if total else 0.7
        ax.bar(
            x - (w / 2 if total else 0),
            b.S1,
            w,
            yerr=b.S1_conf or None,
            label="first order S1",
            color="C0",
            capsize=2,
        )
        if total:
            ax.bar(
                x + w / 2,
                b.ST,
                w,
                yerr=b.ST_conf,
                label="total ST",
                color="C1",
                capsize=2,
            )
        ax.set_xticks(x)
        ax.set_xticklabels(keys, rotation=30, ha="right", fontsize=8)
        ax.set_ylim(bottom=min(0.0, ax.get_ylim()[0]))
        ax.set_ylabel("sensitivity index [-]", fontsize=8)
        ax.set_title(f"{b.method or 'indices'}: {b.output}", fontsize=8)
        ax.legend(fontsize=7)
        ax.grid(True, axis="y", alpha=0.3)
    return fig


def plot_sensitivity_ranking(rows: list[dict], top: int = 15, title: str = ""):
    """Horizontal bars of ``d_max_real_d_log_p`` and ``d_frequency_hz_d_log_p`` for the
    ``top`` most influential parameters (``rows`` most influential first).

    Parameters
    ----------
    rows : list of dict
        The ranking (:meth:`lspump.stability.sensitivity.EigenSensitivity.ranking`), most
        influential first.
    top : int
        Parameters shown, >= 1.
    title : str
        Figure title.
    """
    rows = rows[:top][::-1]
    keys = [r["key"] for r in rows]
    y = np.arange(len(rows))
    fig, (a1, a2) = new_figure(1, 2, figsize=(9, 0.32 * len(rows) + 1.6), sharey=True)
    a1.barh(
        y,
        [r["d_max_real_d_log_p"] for r in rows],
        color=["C3" if r["d_max_real_d_log_p"] > 0 else "C2" for r in rows],
    )
    a2.barh(y, [r["d_frequency_hz_d_log_p"] for r in rows], color="C0")
    a1.set_yticks(y)
    a1.set_yticklabels(keys, fontsize=8)
    a1.set_xlabel("d(max Re λ)/d(ln p) [rad/s]")
    a2.set_xlabel("d(f_crit)/d(ln p) [Hz]")
    for ax in (a1, a2):
        ax.axvline(0, color="k", lw=0.6)
        ax.grid(True, axis="x", alpha=0.3)
    a1.set_title(title or "sensitivity of the critical mode", fontsize=9)
    return fig
