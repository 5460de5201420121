"""Figures of the stability analysis: eigenvalue maps, Nyquist with −1/N(A) (Figs. 42-44, 47,
50), Bode (Figs. 53-54), N(A) (Figs. 39-40), verification runs (Figs. 45-46, 48-49, 51-52),
linear against nonlinear (Figs. 34-37), stability maps and root loci."""

from __future__ import annotations

import numpy as np

from .common import (
    axis_label,
    dense_oscillation,
    display,
    draw_signal,
    key_label,
    key_unit,
    new_figure,
    signal_unit,
    zoom_window,
)

__all__ = [
    "plot_eigenvalues",
    "plot_nyquist",
    "plot_bode",
    "plot_describing_function",
    "plot_verification",
    "plot_linear_comparison",
    "plot_stability_map",
    "plot_root_locus",
]


def plot_eigenvalues(eigenvalues, title: str = "eigenvalues"):
    """Eigenvalues in the complex plane [rad/s], with a zoom on the slowest modes.

    Parameters
    ----------
    eigenvalues : array_like
        Complex eigenvalues [rad/s].
    title : str
        Figure title.
    """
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
    """The thesis's picture: −G(jω) and −1/N(A) (the negative-feedback convention).

    Parameters
    ----------
    analysis : DescribingFunctionAnalysis
        The analysis.
    ax : matplotlib Axes, optional
        The axes to draw on; default a new figure.
    """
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
        ax.annotate(
            f"{i.omega:.3g} rad/s, A = {i.amplitude:.3g}",
            (-1 / i.N, 0),
            textcoords="offset points",
            xytext=(5, 8),
            fontsize=8,
        )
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
    """Bode diagram of G(s) (Figs. 53-54) with ω* and its harmonics marked.

    Parameters
    ----------
    analysis : DescribingFunctionAnalysis
        The analysis (its G(s) and ω*).
    """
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
    """N(A) against A (Figs. 39-40).

    Parameters
    ----------
    analysis : DescribingFunctionAnalysis
        The analysis (its nonlinearity and amplitude grid).
    """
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
    """The saturated quantity in the loop simulation and in the nonlinear model; a limit cycle
    as its envelope beside a zoom on its last five periods.

    Parameters
    ----------
    v : Verification
        The verification.
    """
    st = v.analysis.G.state
    runs = [
        (v.t_loop, v.y_loop, "G(s) in the loop with the nonlinearity", "C0"),
        (v.t_nl, v.y_nl, "nonlinear model", "C1"),
    ]
    shown = []
    for t, y, title, color in runs:
        yd, unit = display(y, signal_unit(st))
        shown.append((np.asarray(t, dtype=float), yd, unit, title, color, dense_oscillation(t, yd)))
    dense = any(f for *_, f in shown)
    fig, axes = new_figure(
        2,
        2 if dense else 1,
        figsize=(9.5 if dense else 7, 5),
        squeeze=False,
        gridspec_kw={"width_ratios": [2, 1]} if dense else None,
    )
    for row, (t, yd, unit, title, color, f) in enumerate(shown):
        ax = axes[row, 0]
        window = zoom_window(t, f) if f else None
        zax = axes[row, 1] if dense else None
        draw_signal(
            ax,
            t,
            yd,
            color=color,
            frequency_hz=f,
            zoom_ax=zax if window else None,
            window=window,
            lw=0.7,
        )
        ax.set_title(f"{title}: {st} deviation from the operating point", fontsize=9)
        ax.set_ylabel(axis_label(st, unit))
        ax.grid(True, alpha=0.3)
        if zax is not None:
            if window is None:  # this run settles: its last tenth
                t0 = float(t[0] + 0.9 * (t[-1] - t[0]))
                sel = t >= t0
                zax.plot(t[sel], yd[sel], color=color, lw=1.0)
                zax.set_title("last tenth of the run", fontsize=9)
            else:
                zax.set_title(f"last 5 periods ({f:.4g} Hz)", fontsize=9)
            zax.set_ylabel(axis_label(st, unit))
            zax.grid(True, alpha=0.3)
    for ax in axes.ravel():  # the runs have their own time axes
        ax.set_xlabel("time [s]")
    return fig


def _exit_index(y, lo: float, hi: float) -> int | None:
    """First index where ``y`` leaves [lo, hi] (``None``: it stays inside)."""
    out = np.flatnonzero(~((y >= lo) & (y <= hi)))
    return int(out[0]) if out.size else None


def plot_linear_comparison(c):
    """Linear and nonlinear responses to the same small perturbation, per state (Ch. 4.2).

    The axes follow the nonlinear response; where the linear model diverges (an unstable
    operating point) its curve is drawn until it leaves the axis, the exit time is marked and
    the growth it reaches by the end of the run is written in the panel.

    Parameters
    ----------
    c : LinearComparison
        The comparison.
    """
    n = len(c.names)
    rows = (n + 1) // 2
    fig, axes = new_figure(rows, 2, figsize=(10, 2.1 * rows), sharex=True, squeeze=False)
    t = np.asarray(c.t, dtype=float)
    diverged = False
    for ax, i in zip(axes.ravel(), range(n)):
        name = c.names[i]
        ynl, unit = display(c.x_nl[:, i], signal_unit(name))
        ylin, _ = display(c.x_lin[:, i], signal_unit(name))
        ynl, ylin = np.asarray(ynl, dtype=float), np.asarray(ylin, dtype=float)
        lo, hi = float(np.min(ynl)), float(np.max(ynl))
        pad = 0.25 * (hi - lo) + 1e-30
        lo, hi = lo - pad, hi + pad
        ax.plot(t, ynl, lw=1.2, label="nonlinear")
        k = _exit_index(ylin, lo, hi)
        if k is None:
            ax.plot(t, ylin, lw=0.8, ls="--", color="C1", label="linear")
        else:
            diverged = True
            ax.plot(
                t[: k + 1],
                np.clip(ylin[: k + 1], lo, hi),
                lw=0.8,
                ls="--",
                color="C1",
                label="linear",
            )
            ax.axvline(t[k], color="C1", lw=0.7, ls=":")
            growth = float(np.nanmax(np.abs(ylin[k:]))) / max(hi - lo, 1e-300)
            g = f"{growth:.2g}" if growth < 100 else f"{growth:.0f}"
            ax.text(
                0.99,
                0.04,
                f"linear leaves the axis at {t[k]:.3g} s\n(reaches {g}x the "
                f"axis range by {t[-1]:.3g} s)",
                transform=ax.transAxes,
                ha="right",
                va="bottom",
                fontsize=7,
                color="C1",
                bbox={"facecolor": "white", "alpha": 0.8, "lw": 0},
            )
        ax.set_ylim(lo, hi)
        ax.set_ylabel(axis_label(f"Δ{name}", unit), fontsize=8)
        ax.set_title(f"{name} deviation from the operating point", fontsize=9)
        ax.grid(True, alpha=0.3)
    for j in range(n, rows * 2):
        axes.ravel()[j].set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    axes.ravel()[0].legend(fontsize=8, loc="upper left")
    fig.suptitle(
        "linear (exact Jacobian) against nonlinear model from the same perturbation"
        + ("; the linear model diverges: drawn until it leaves each axis" if diverged else ""),
        fontsize=10,
    )
    return fig


#: units of the sweep table's columns a map can be coloured by
_COLUMN_UNITS = {
    "max_real_eig": "rad/s",
    "unstable_hz": "Hz",
    "margin_pressure": "Pa",
    "actuator_lc_hz": "Hz",
    "spool_lc_hz": "Hz",
    "actuator_lc_amplitude": "m",
    "spool_lc_amplitude": "m",
    "stable": "-",
}


def plot_stability_map(result, color: str = "max_real_eig"):
    """2-D stability map: ``color`` over the two swept keys, the boundary in black.

    Parameters
    ----------
    result : SweepResult
        A sweep over two keys.
    color : str
        The column coloured [unit of the column]; default the largest real part of the
        eigenvalues [1/s].
    """
    from matplotlib.colors import TwoSlopeNorm

    from ..errors import LspumpError

    df = result.to_frame()
    k1, k2 = result.keys
    piv = df.pivot(index=k2, columns=k1, values=color)
    v = piv.values.astype(float)
    if not np.isfinite(v).any():
        raise LspumpError(
            "no design of the sweep has an operating point: nothing to map (see the 'note' column)"
        )
    fig, ax = new_figure(figsize=(6.5, 4.8))
    lo, hi = np.nanmin(v), np.nanmax(v)
    norm = TwoSlopeNorm(0.0, min(lo, -1e-9), max(hi, 1e-9)) if color == "max_real_eig" else None
    m = ax.pcolormesh(piv.columns, piv.index, v, shading="nearest", cmap="coolwarm", norm=norm)
    fig.colorbar(m, ax=ax, label=axis_label(color, _COLUMN_UNITS.get(color, "-")))
    st = df.pivot(index=k2, columns=k1, values="stable").astype(float)
    if np.nanmin(st.values) < 0.5 < np.nanmax(st.values):
        ax.contour(st.columns, st.index, st.values, levels=[0.5], colors="k")
    ax.set_xlabel(key_label(k1, result.units.get(k1)))
    ax.set_ylabel(key_label(k2, result.units.get(k2)))
    ax.set_title("stability map (black: stability boundary)", fontsize=9)
    return fig


def _critical_track(evs) -> np.ndarray:
    """The critical mode followed over the sweep (``evs`` in sweep order): the eigenvalue with
    the largest real part over all designs (of a pair the one with Im >= 0), continued to the
    neighbouring designs by nearest neighbour, so the track stays on one mode where another
    mode becomes the least damped."""
    ups = []
    for ev in evs:
        ev = np.asarray(ev, dtype=complex)
        ups.append(ev[ev.imag >= -1e-12] if np.any(ev.imag >= -1e-12) else ev)
    k0 = int(np.argmax([np.max(u.real) for u in ups]))
    track = np.empty(len(ups), dtype=complex)
    track[k0] = ups[k0][np.argmax(ups[k0].real)]
    for rng in (range(k0 + 1, len(ups)), range(k0 - 1, -1, -1)):
        prev = track[k0]
        for k in rng:
            track[k] = ups[k][np.argmin(np.abs(ups[k] - prev))]
            prev = track[k]
    return track


def _crossings(vals, re) -> list[float]:
    """Values where the critical real part changes sign (linear interpolation)."""
    out = []
    for k in range(len(vals) - 1):
        a, b = re[k], re[k + 1]
        if np.isfinite(a) and np.isfinite(b) and (a < 0) != (b < 0) and a != b:
            out.append(float(vals[k] + (vals[k + 1] - vals[k]) * (-a) / (b - a)))
    return out


def plot_root_locus(result):
    """Eigenvalues of every design of a 1-D sweep, coloured by the swept value; the second
    panel zooms on the critical mode (the largest real part over the sweep, followed from
    design to design): its track, the upper half plane only (the eigenvalues are conjugate
    pairs), and where it crosses the imaginary axis.

    Parameters
    ----------
    result : SweepResult
        A sweep over one key.
    """
    from ..errors import LspumpError

    key = result.keys[0]
    unit = result.units.get(key) or key_unit(key)
    vals = [r[key] for r in result.rows]
    pts = [(v, ev) for v, ev in zip(vals, result.eigenvalues) if ev is not None]
    if not pts:
        raise LspumpError("no design of the sweep has an operating point: no root locus")
    fig, (a1, a2) = new_figure(1, 2, figsize=(10.5, 4.5))
    vmin, vmax = min(vals), max(vals)
    sc = None
    for v, ev in pts:
        for ax in (a1, a2):
            sc = ax.scatter(
                ev.real,
                ev.imag,
                c=np.full(ev.size, v),
                s=8,
                cmap="viridis",
                vmin=vmin,
                vmax=vmax,
                zorder=3,
            )
    pv = np.array([v for v, _ in pts], dtype=float)
    order = np.argsort(pv)
    pv = pv[order]
    crit = _critical_track([pts[k][1] for k in order])
    a2.plot(crit.real, crit.imag, "-", color="0.4", lw=0.8, zorder=2, label="critical mode (track)")
    a2.plot(
        crit.real[:1],
        crit.imag[:1],
        "o",
        mfc="none",
        mec="k",
        ms=8,
        zorder=4,
        label=f"{key} = {pv[0]:.4g}",
    )
    a2.plot(
        crit.real[-1:],
        crit.imag[-1:],
        "s",
        mfc="none",
        mec="k",
        ms=8,
        zorder=4,
        label=f"{key} = {pv[-1]:.4g}",
    )
    for x in _crossings(pv, crit.real):
        im = float(np.interp(x, pv, crit.imag))
        a2.plot(
            [0.0],
            [im],
            "*",
            color="C3",
            ms=11,
            zorder=5,
            label=f"crossing at {axis_label(f'{key} ≈ {x:.4g}', unit)}"
            + (f" ({im / (2 * np.pi):.4g} Hz)" if im > 0 else ""),
        )
    re_lo = min(float(np.min(crit.real)), 0.0)
    re_hi = max(float(np.max(crit.real)), 0.0)
    re_pad = max(0.15 * (re_hi - re_lo), 0.5)
    a2.set_xlim(re_lo - re_pad, re_hi + re_pad)
    im_lo, im_hi = float(np.min(crit.imag)), float(np.max(crit.imag))
    if im_hi <= 1e-9:  # a real critical mode
        r = max(abs(im_lo), abs(im_hi), re_hi - re_lo, 1.0)
        a2.set_ylim(-r, r)
    else:
        im_pad = max(0.1 * (im_hi - im_lo), 0.05 * im_hi, 1.0)
        a2.set_ylim(max(0.0, im_lo - im_pad) if im_lo > 0 else im_lo - im_pad, im_hi + im_pad)
    fig.colorbar(sc, ax=[a1, a2], label=axis_label(key, unit))
    for ax in (a1, a2):
        ax.axvline(0, color="k", lw=0.5)
        ax.set_xlabel("Re λ [rad/s]")
        ax.set_ylabel("Im λ [rad/s]")
        ax.grid(True, alpha=0.3)
    a2.legend(fontsize=7, loc="best")
    a1.set_title("root locus of the exact Jacobian", fontsize=9)
    a2.set_title("zoom on the critical mode (upper half plane)", fontsize=9)
    return fig
