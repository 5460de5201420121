"""Figures of the reduction analyses (lspump.reduce): Bode of G against G_r, reduced against
full trajectories, the phase plane, root loci and the Routh-Hurwitz grid check. Every
function returns matplotlib Figures built without pyplot."""

from __future__ import annotations

import numpy as np

from .common import axis_label, display, new_figure, signal_unit

__all__ = [
    "plot_linear_reduction",
    "plot_nonlinear_reduction",
    "plot_phase_plane",
    "plot_root_locus",
    "plot_routh_check",
]


def plot_linear_reduction(red):
    """|G|, |G_r|, |G − G_r| and the phases against ω (a LinearReduction).

    Parameters
    ----------
    red : LinearReduction
        The reduction.
    """
    w = red._grid()
    g, gr = red.G.freqresp(w), red.G_r.freqresp(w)
    fig, (a1, a2) = new_figure(2, 1, sharex=True, figsize=(6.5, 5))
    a1.loglog(w, np.abs(g), lw=1.0, label=f"G, order {red.full_order}")
    a1.loglog(w, np.abs(gr), "--", lw=1.0, label=f"G_r, order {red.order}")
    a1.loglog(w, np.abs(g - gr) + 1e-300, ":", lw=1.0, label="|G - G_r|")
    a2.semilogx(w, np.degrees(np.unwrap(np.angle(g))), lw=1.0)
    a2.semilogx(w, np.degrees(np.unwrap(np.angle(gr))), "--", lw=1.0)
    a1.set_ylabel("|G| [m/m]")
    a2.set_ylabel("phase [deg]")
    a2.set_xlabel("ω [rad/s]")
    a1.legend(fontsize=7)
    a1.set_title(
        f"{red.method} truncation, {red.case} case: ||G-G_r||/||G|| = {red.hinf_rel:.2e}",
        fontsize=9,
    )
    for ax in (a1, a2):
        ax.grid(True, which="both", alpha=0.3)
    return fig


def plot_nonlinear_reduction(full, reduced: dict, states=("x1", "x6"), title: str = ""):
    """Trajectories of the full model and of reduced models ``{label: SimulationResult}``.

    Parameters
    ----------
    full : SimulationResult
        The full model's run.
    reduced : dict of str to SimulationResult
        The reduced models' runs by label.
    states : sequence of str
        The states drawn, one axis each.
    title : str
        Figure title.
    """
    fig, axes = new_figure(
        len(states), 1, sharex=True, figsize=(6.5, 1.9 * len(states) + 0.6), squeeze=False
    )
    for ax, s in zip(axes[:, 0], states):
        y, unit = display(full.signal(s), signal_unit(s))
        ax.plot(full.t, y, "k", lw=1.2, label="full (8)")
        for label, r in reduced.items():
            if s in r.state_names:
                yr, _ = display(r.signal(s), signal_unit(s))
                ax.plot(r.t, yr, "--", lw=0.9, label=label)
        ax.set_ylabel(axis_label(s, unit), fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("t [s]")
    if title:
        fig.suptitle(title, fontsize=9)
    return fig


def plot_phase_plane(pp, ax=None):
    """Vector field, nullclines, equilibria, the reduced model's limit cycle and the full
    model's trajectory projected onto the plane (a PhasePlane).

    Parameters
    ----------
    pp : PhasePlane
        The phase plane.
    ax : matplotlib Axes, optional
        The axes to draw on; default a new figure.
    """
    if ax is None:
        fig, ax = new_figure(figsize=(6.2, 5.0))
    else:
        fig = ax.figure
    (a, b), (ua, ub) = pp.states, (signal_unit(pp.states[0]), signal_unit(pp.states[1]))
    X, ua_d = display(pp.grid_x, ua)
    Y, ub_d = display(pp.grid_y, ub)
    U, V = pp.field_x, pp.field_y
    ok = np.isfinite(U) & np.isfinite(V)
    # direction field: unit arrows in the plot's own (axis-fraction) coordinates, the units of
    # the two axes differing by orders of magnitude
    ux = np.where(ok, U, 0.0) / (np.ptp(pp.grid_x) or 1.0)
    uy = np.where(ok, V, 0.0) / (np.ptp(pp.grid_y) or 1.0)
    nrm = np.hypot(ux, uy)
    nrm[nrm == 0] = 1.0
    ax.quiver(
        X,
        Y,
        np.where(ok, ux / nrm, np.nan),
        np.where(ok, uy / nrm, np.nan),
        angles="uv",
        color="0.65",
        width=0.003,
        scale=45,
        pivot="mid",
    )
    NX, _ = display(pp.null_x, ua)
    NY, _ = display(pp.null_y, ub)
    ax.contour(NX, NY, pp.null_fx, levels=[0.0], colors="tab:blue", linewidths=1.0)
    ax.contour(NX, NY, pp.null_fy, levels=[0.0], colors="tab:orange", linewidths=1.0)
    ax.plot([], [], color="tab:blue", lw=1.0, label=f"d{a}/dt = 0")
    ax.plot([], [], color="tab:orange", lw=1.0, label=f"d{b}/dt = 0")
    if pp.full_trajectory is not None:
        fx, _ = display(pp.full_trajectory[:, 0], ua)
        fy, _ = display(pp.full_trajectory[:, 1], ub)
        ax.plot(fx, fy, color="k", lw=0.7, alpha=0.8, label="full model (8 states), projected")
    if pp.reduced_trajectory is not None:
        rx, _ = display(pp.reduced_trajectory[:, 0], ua)
        ry, _ = display(pp.reduced_trajectory[:, 1], ub)
        ax.plot(rx, ry, color="tab:green", lw=0.8, alpha=0.7, label="reduced model, transient")
    if pp.cycle is not None:
        cx, _ = display(pp.cycle[:, 0], ua)
        cy, _ = display(pp.cycle[:, 1], ub)
        ax.plot(
            cx,
            cy,
            color="tab:red",
            lw=2.0,
            label=f"limit cycle of the reduction ({pp.cycle_frequency_hz:.3g} Hz)",
        )
    for e in pp.equilibria:
        ex, _ = display(np.array([e.state[0]]), ua)
        ey, _ = display(np.array([e.state[1]]), ub)
        ax.plot(
            ex,
            ey,
            "o",
            ms=7,
            mfc="white" if not e.stable else "k",
            mec="k",
            label=f"equilibrium ({e.type})",
        )
    ax.set_xlim(X.min(), X.max())
    ax.set_ylim(Y.min(), Y.max())
    ax.set_xlabel(axis_label(a, ua_d))
    ax.set_ylabel(axis_label(b, ub_d))
    ax.legend(fontsize=7, loc="best")
    ax.grid(True, alpha=0.3)
    ax.set_title(
        f"{pp.parameter_set or 'design'}: phase plane of the order-2 reduction ({a}, {b})",
        fontsize=9,
    )
    return fig


def plot_root_locus(rl):
    """One panel per varied parameter: every eigenvalue along the locus (grey), the tracked
    critical mode coloured by the parameter, its crossing marked.

    Parameters
    ----------
    rl : RootLocus
        The root loci.
    """
    n = len(rl.loci)
    cols = min(n, 2)
    rows = (n + cols - 1) // cols
    fig, axes = new_figure(rows, cols, figsize=(5.2 * cols, 4.2 * rows), squeeze=False)
    for ax, loc in zip(axes.ravel(), rl.loci):
        ev = loc.eigenvalues
        ok = np.all(np.isfinite(ev), axis=1)
        for j in range(ev.shape[1]):
            ax.plot(ev[ok, j].real, ev[ok, j].imag, ".", color="0.75", ms=2)
        crit = loc.critical
        sc = ax.scatter(
            crit[ok].real, crit[ok].imag, c=loc.values[ok], s=10, cmap="viridis", zorder=3
        )
        fig.colorbar(sc, ax=ax, label=f"{loc.key} [{loc.unit or '-'}]")
        for c in loc.crossings:
            ax.plot([c.real], [c.imag], "rx", ms=9, mew=2, zorder=4)
            ax.annotate(
                f"{loc.key} = {c.value:.5g}",
                (c.real, c.imag),
                fontsize=7,
                xytext=(5, 5),
                textcoords="offset points",
            )
        ax.axvline(0.0, color="k", lw=0.6)
        im = np.abs(crit[ok].imag)
        lim = max(float(im.max()) * 1.4 if im.size else 1.0, 1.0)
        re = crit[ok].real
        ax.set_xlim(
            min(float(re.min()) * 1.5 if re.size else -1, -1.0),
            max(float(re.max()) * 1.5 if re.size else 1, 1.0),
        )
        ax.set_ylim(-lim, lim)
        ax.set_xlabel("Re λ [rad/s]")
        ax.set_ylabel("Im λ [rad/s]")
        ax.set_title(
            f"{rl.parameter_set}: {loc.key} {loc.values[0]:.4g} .. {loc.values[-1]:.4g}",
            fontsize=9,
        )
        ax.grid(True, alpha=0.3)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    return fig


def plot_routh_check(rh):
    """The grid check: max Re λ of the reduced model against the Routh-Hurwitz verdict.

    Parameters
    ----------
    rh : RouthHurwitz
        A result with its grid check (:meth:`~lspump.reduce.routh.RouthHurwitz.run_check`).
    """
    fig, ax = new_figure(figsize=(6.2, 4.2))
    pts = rh.check.points if rh.check else ()
    if not pts:
        return fig
    from ..model.parameters import check_key

    keys = rh.symbols
    units = {k: check_key(k).metadata.get("unit") or "-" for k in keys}
    x = np.array([p.values[keys[0]] for p in pts])
    y = np.array([p.max_real for p in pts])
    ok = np.array([p.routh_stable for p in pts])
    if len(keys) > 1:
        xx = np.array([p.values[keys[1]] for p in pts])
        sc = ax.scatter(
            x,
            xx,
            c=y,
            cmap="coolwarm",
            s=28,
            vmin=-max(abs(y).max(), 1e-9),
            vmax=max(abs(y).max(), 1e-9),
        )
        ax.scatter(
            x[ok], xx[ok], facecolors="none", edgecolors="k", s=60, label="Routh-Hurwitz: stable"
        )
        fig.colorbar(sc, ax=ax, label="max Re λ [rad/s] (eigenvalues)")
        ax.set_ylabel(f"{keys[1]} [{units[keys[1]]}]")
    else:
        ax.plot(x, y, "o-", ms=3, label="max Re λ (eigenvalues)")
        ax.plot(x[ok], y[ok], "ks", mfc="none", ms=7, label="Routh-Hurwitz: stable")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_ylabel("max Re λ [rad/s]")
    ax.set_xlabel(f"{keys[0]} [{units[keys[0]]}]")
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    ax.set_title(
        f"Routh-Hurwitz on the order-{rh.order} reduction: "
        f"{rh.check.agree} of {len(pts)} grid points agree",
        fontsize=9,
    )
    return fig
