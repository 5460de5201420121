"""Figures of the stability analysis: eigenvalue maps, Nyquist with −1/N(A) (Figs. 42-44, 47,
50), Bode (Figs. 53-54), N(A) (Figs. 39-40), verification runs (Figs. 45-46, 48-49, 51-52),
linear against nonlinear (Figs. 34-37), stability maps and root loci."""

from __future__ import annotations

import numpy as np

from .common import axis_label, display, new_figure, signal_unit

__all__ = ["plot_eigenvalues", "plot_nyquist", "plot_bode", "plot_describing_function",
           "plot_verification", "plot_linear_comparison", "plot_stability_map",
           "plot_root_locus"]


def plot_eigenvalues(eigenvalues, title: str = "eigenvalues"):
    """Eigenvalues in the complex plane [rad/s], with a zoom on the slowest modes."""
    ev = np.asarray(eigenvalues, dtype=complex)
    fig, (a1, a2) = new_figure(1, 2, figsize=(9, 3.8))
    for ax in (a1, a2):
        ax.scatter(ev.real, ev.imag, c=np.where(ev.real > 0, "C3", "C0"), s=18, zorder=3)
        ax.axvline(0, color="k", lw=0.6)
        ax.axhline(0, color="k", lw=0.3)
        ax.set_xlabel("Re [rad/s]")
        ax.set_ylabel("Im [rad/s]")
        ax.grid(True, alpha=0.3)
    slow = ev[np.abs(ev) <= np.sort(np.abs(ev))[min(3, ev.size - 1)] * 1.05] if ev.size else ev
    if slow.size:
        r = max(float(np.max(np.abs(slow))) * 1.3, 1.0)
        a2.set_xlim(-r, r)
        a2.set_ylim(-r, r)
    a1.set_title(title, fontsize=9)
    a2.set_title("zoom on the slowest modes", fontsize=9)
    return fig


def plot_nyquist(analysis, ax=None):
    """The thesis's picture: −G(jω) and −1/N(A) (the negative-feedback convention)."""
    fig = None
    if ax is None:
        fig, ax = new_figure(figsize=(6, 5))
    nl = analysis.nonlinearity
    g = -analysis.G_grid
    ax.plot(g.real, g.imag, lw=0.8, label="−G(jω), ω > 0")
    ax.plot(g.real, -g.imag, lw=0.5, ls=":", color="C0", label="ω < 0")
    a0 = max(nl.a_min, 1e-12)
    A = np.geomspace(a0 * 1.0001, a0 * 1e3, 400)
    n = np.asarray(nl.N(A), dtype=float)
    ok = n > 0
    ax.plot(-1 / n[ok], np.zeros(ok.sum()), lw=2.5, color="C3", label="−1/N(A)")
    for i in analysis.intersections:
        ax.plot([-1 / i.N], [0], "ko")
        ax.annotate(f"{i.omega:.3g} rad/s, A = {i.amplitude:.3g}", (-1 / i.N, 0),
                    textcoords="offset points", xytext=(5, 8), fontsize=8)
    lim = max(3.0, 2 * max([1 / i.N for i in analysis.intersections], default=1.0))
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.axhline(0, color="k", lw=0.3)
    ax.axvline(0, color="k", lw=0.3)
    ax.set_xlabel("Re [-]")
    ax.set_ylabel("Im [-]")
    ax.set_title(f"{analysis.case} case: Nyquist of −G(jω) and −1/N(A)", fontsize=9)
    ax.legend(fontsize=8)
    return fig if fig is not None else ax.figure


def plot_bode(analysis):
    """Bode diagram of G(s) (Figs. 53-54) with ω* and its harmonics marked."""
    fig, (a1, a2) = new_figure(2, 1, sharex=True, figsize=(6.5, 5))
    w, g = analysis.omega_grid, analysis.G_grid
    a1.semilogx(w, 20 * np.log10(np.abs(g) + 1e-300), lw=0.8)
    a2.semilogx(w, np.degrees(np.unwrap(np.angle(g))), lw=0.8)
    for i in analysis.intersections:
        for k, ls in ((1, "-"), (3, "--"), (5, ":")):
            a1.axvline(k * i.omega, color="C3", ls=ls, lw=0.7)
    a1.set_ylabel("|G| [dB]")
    a2.set_ylabel("phase [deg]")
    a2.set_xlabel("ω [rad/s]")
    for ax in (a1, a2):
        ax.grid(True, which="both", alpha=0.3)
    a1.set_title(f"Bode of G(s), {analysis.case} case (red: ω*, 3ω*, 5ω*)", fontsize=9)
    return fig


def plot_describing_function(analysis):
    """N(A) against A (Figs. 39-40)."""
    nl = analysis.nonlinearity
    fig, ax = new_figure(figsize=(6, 3.5))
    a0 = max(nl.a_min, 1e-12)
    A = np.geomspace(a0 * 0.2, a0 * 50, 400)
    Ad, unit = display(A, signal_unit(analysis.G.state))
    ax.semilogx(Ad, nl.N(A))
    ax.set_xlabel(axis_label(f"amplitude A of {analysis.G.state}", unit))
    ax.set_ylabel("N(A) [-]")
    ax.set_title(nl.label, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    return fig


def plot_verification(v):
    """The saturated quantity in the loop simulation and in the nonlinear model."""
    st = v.analysis.G.state
    fig, axes = new_figure(2, 1, figsize=(7, 5))
    for ax, t, y, title, color in (
            (axes[0], v.t_loop, v.y_loop, "G(s) in the loop with the nonlinearity", "C0"),
            (axes[1], v.t_nl, v.y_nl, "nonlinear model", "C1")):
        yd, unit = display(y, signal_unit(st))
        ax.plot(t, yd, lw=0.7, color=color)
        ax.set_title(f"{title}: {st} deviation from the operating point", fontsize=9)
        ax.set_ylabel(axis_label(st, unit))
        ax.grid(True, alpha=0.3)
    axes[1].set_xlabel("time [s]")
    return fig


def plot_linear_comparison(c):
    """Linear and nonlinear responses to the same small perturbation, per state (Ch. 4.2)."""
    n = len(c.names)
    rows = (n + 1) // 2
    fig, axes = new_figure(rows, 2, figsize=(10, 2.0 * rows), sharex=True, squeeze=False)
    for ax, i in zip(axes.ravel(), range(n)):
        name = c.names[i]
        ynl, unit = display(c.x_nl[:, i], signal_unit(name))
        ylin, _ = display(c.x_lin[:, i], signal_unit(name))
        ax.plot(c.t, ynl, lw=1.2, label="nonlinear")
        ax.plot(c.t, ylin, lw=0.8, ls="--", label="linear")
        lo, hi = float(np.min(ynl)), float(np.max(ynl))
        pad = 0.25 * (hi - lo) + 1e-30
        ax.set_ylim(lo - pad, hi + pad)  # readable even where the linear model diverges
        ax.set_title(axis_label(f"{name} deviation", unit), fontsize=9)
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    axes.ravel()[0].legend(fontsize=8)
    return fig


def plot_stability_map(result, color: str = "max_real_eig"):
    """2-D stability map: ``color`` over the two swept keys, the boundary in black."""
    from matplotlib.colors import TwoSlopeNorm

    from ..errors import LspumpError

    df = result.to_frame()
    k1, k2 = result.keys
    piv = df.pivot(index=k2, columns=k1, values=color)
    v = piv.values.astype(float)
    if not np.isfinite(v).any():
        raise LspumpError("no design of the sweep has an operating point: nothing to map "
                          "(see the 'note' column)")
    fig, ax = new_figure(figsize=(6.5, 4.8))
    lo, hi = np.nanmin(v), np.nanmax(v)
    norm = TwoSlopeNorm(0.0, min(lo, -1e-9), max(hi, 1e-9)) if color == "max_real_eig" else None
    m = ax.pcolormesh(piv.columns, piv.index, v, shading="nearest", cmap="coolwarm", norm=norm)
    fig.colorbar(m, ax=ax, label=f"{color} [rad/s]" if color == "max_real_eig" else color)
    st = df.pivot(index=k2, columns=k1, values="stable").astype(float)
    if np.nanmin(st.values) < 0.5 < np.nanmax(st.values):
        ax.contour(st.columns, st.index, st.values, levels=[0.5], colors="k")
    ax.set_xlabel(axis_label(k1, result.units.get(k1, "")))
    ax.set_ylabel(axis_label(k2, result.units.get(k2, "")))
    ax.set_title("stability map (black: stability boundary)", fontsize=9)
    return fig


def plot_root_locus(result):
    """Eigenvalues of every design of a 1-D sweep, coloured by the swept value, with a zoom on
    the critical (least damped) modes."""
    from ..errors import LspumpError

    key = result.keys[0]
    vals = [r[key] for r in result.rows]
    pts = [(v, ev) for v, ev in zip(vals, result.eigenvalues) if ev is not None]
    if not pts:
        raise LspumpError("no design of the sweep has an operating point: no root locus")
    fig, (a1, a2) = new_figure(1, 2, figsize=(10, 4.5))
    sc = None
    crit = []
    for v, ev in pts:
        for ax in (a1, a2):
            sc = ax.scatter(ev.real, ev.imag, c=np.full(ev.size, v), s=8, cmap="viridis",
                            vmin=min(vals), vmax=max(vals))
        crit.append(ev[np.argmax(ev.real)])
    crit = np.array(crit)
    r_re = max(float(np.max(np.abs(crit.real))) * 1.5, 1.0)
    r_im = max(float(np.max(np.abs(crit.imag))) * 1.3, 1.0)
    a2.set_xlim(-r_re, r_re)
    a2.set_ylim(-r_im, r_im)
    fig.colorbar(sc, ax=a2, label=axis_label(key, result.units.get(key, "")))
    for ax in (a1, a2):
        ax.axvline(0, color="k", lw=0.5)
        ax.set_xlabel("Re [rad/s]")
        ax.set_ylabel("Im [rad/s]")
        ax.grid(True, alpha=0.3)
    a1.set_title("root locus of the exact Jacobian", fontsize=9)
    a2.set_title("zoom on the critical modes", fontsize=9)
    return fig
