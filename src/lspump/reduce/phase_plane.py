"""Phase plane of the second-order reduction (Ch. 8 item 5: "phase plane analysis using the
nonlinear equations defining the system. The difficulty here would be investigating if the
system could be appropriately modeled and characterized with a 2nd order system"; lspump
extension).

The order-2 singular-perturbation reduction (:mod:`lspump.reduce.nonlinear`) keeps the
discharge pressure x1 (Eq. 4) and the actuator position x6 (Eq. 20); the spool (Eqs. 12, 14),
the control chamber (Eq. 8), the actuator velocity (Eq. 21), the load pressure (Eq. 10) and
the motor speed (Eq. 22) are quasi-steady. On the (x1, x6) plane:

* the **vector field** (dx1/dt, dx6/dt) of the reduction on a grid, each point's fast states
  from a damped Newton solve of the algebraic equations (warm-started from a neighbour);
* the **nullclines** dx1/dt = 0 and dx6/dt = 0 (zero contours on a finer grid);
* the **equilibria**: the operating point (the full model's, on the slow manifold) classified
  by the eigenvalues of the reduced Jacobian (focus / node / saddle, stable or not);
* the **limit cycle** of the reduction, when its trajectory from the displaced operating point
  settles onto one: the last period of a simulation whose last two periods agree in x6
  peak-to-peak to ``cycle_rtol``; and
* the **full model's trajectory** (8 states, :func:`lspump.solve.simulation.simulate`) from
  the same initial state, projected onto (x1, x6).

References: Khalil, *Nonlinear Systems* (2002) Ch. 2 (second-order systems, Poincaré-
Bendixson); Strogatz, *Nonlinear Dynamics and Chaos* (2015) Ch. 6-7.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._check import integer, real
from ..errors import LspumpError, LspumpTypeError
from ..model import equations as model
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..results import Result, saved_fields
from ..signals import dominant_frequency
from ..solve.simulation import simulate
from ..solve.solver import Solver, as_solver
from .nonlinear import default_slow_states, singular_perturbation

__all__ = ["PhasePlane", "Equilibrium", "phase_plane", "classify"]

_SOLVER = Solver(rtol=1e-7, atol=1e-7)


def classify(lam: np.ndarray) -> str:
    """Type of a planar equilibrium from its two eigenvalues [rad/s]: stable/unstable focus,
    node, or saddle.

    Parameters
    ----------
    lam : ndarray
        The two eigenvalues [rad/s].
    """
    lam = np.asarray(lam)
    if np.any(np.abs(lam.imag) > 1e-9 * np.max(np.abs(lam))):
        return "stable focus" if lam[0].real < 0 else "unstable focus"
    re = np.sort(lam.real)
    if re[0] < 0 < re[-1]:
        return "saddle"
    return "stable node" if re[-1] < 0 else "unstable node"


@dataclass(frozen=True)
class Equilibrium:
    """One equilibrium on the plane: its two slow states [SI], type (:func:`classify`),
    stability and the two eigenvalues of the reduced Jacobian [rad/s]."""

    state: tuple[float, float]
    type: str
    stable: bool
    eigenvalues: tuple[complex, ...]

    def to_dict(self) -> dict:
        """``{"state", "type", "stable", "eigenvalues": [[re, im], ...]}`` (the CLI layout)."""
        return {
            "state": [float(v) for v in self.state],
            "type": self.type,
            "stable": self.stable,
            "eigenvalues": [[float(z.real), float(z.imag)] for z in self.eigenvalues],
        }

    @classmethod
    def from_dict(cls, d: dict) -> "Equilibrium":
        """The inverse of :meth:`to_dict`."""
        return cls(
            tuple(float(v) for v in d["state"]),  # type: ignore[arg-type]
            str(d["type"]),
            bool(d["stable"]),
            tuple(complex(float(re), float(im)) for re, im in d["eigenvalues"]),
        )


@dataclass
class PhasePlane(Result):
    """Phase plane of an order-2 reduction (module docstring). Arrays in SI: x1 [Pa], x6 [m];
    fields in [Pa/s] and [m/s]; trajectories (n, 2); ``equilibria`` a list of
    :class:`Equilibrium`."""

    parameter_set: str
    states: tuple
    grid_x: np.ndarray
    grid_y: np.ndarray
    field_x: np.ndarray
    field_y: np.ndarray
    null_x: np.ndarray
    null_y: np.ndarray
    null_fx: np.ndarray
    null_fy: np.ndarray
    equilibria: list
    full_trajectory: np.ndarray | None
    reduced_trajectory: np.ndarray | None
    cycle: np.ndarray | None
    cycle_frequency_hz: float | None
    full_frequency_hz: float | None
    full_p2p: dict = field(default_factory=dict)
    cycle_p2p: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """The ``lspump phase-plane --json`` document: the report (the cycle's extent, no
        arrays) and the saved ``fields`` (grids, fields, trajectories) that :meth:`from_dict`
        rebuilds the plane from."""
        return {
            "parameter_set": self.parameter_set,
            "states": list(self.states),
            "equilibria": [e.to_dict() for e in self.equilibria],
            "limit_cycle": None
            if self.cycle is None
            else {
                "frequency_hz": self.cycle_frequency_hz,
                "p2p": self.cycle_p2p,
                "min": [float(v) for v in self.cycle.min(axis=0)],
                "max": [float(v) for v in self.cycle.max(axis=0)],
            },
            "full_model": {"frequency_hz": self.full_frequency_hz, "p2p": self.full_p2p},
            "grid": {
                "x": [float(self.grid_x.min()), float(self.grid_x.max())],
                "y": [float(self.grid_y.min()), float(self.grid_y.max())],
                "points": int(self.grid_x.size),
                "failed": int(np.sum(~np.isfinite(self.field_x))),
            },
            "notes": list(self.notes),
            **saved_fields(self),
        }

    def summary(self) -> str:
        a, b = self.states
        lines = [f"phase plane ({a}, {b}) of the order-2 reduction of {self.parameter_set}"]
        for e in self.equilibria:
            ev = ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in e.eigenvalues)
            lines.append(
                f"  equilibrium {a} = {e.state[0] / 1e6:.4g} MPa, {b} = "
                f"{e.state[1] * 1e3:.4g} mm: {e.type} ({ev} rad/s)"
            )
        if self.cycle is not None:
            lines.append(
                f"  limit cycle of the reduction: {self.cycle_frequency_hz:.4g} Hz, "
                f"{b} peak-to-peak {1e3 * self.cycle_p2p[b]:.4g} mm, {a} "
                f"{self.cycle_p2p[a] / 1e6:.4g} MPa"
            )
        else:
            lines.append("  no limit cycle of the reduction")
        if self.full_frequency_hz is not None:
            lines.append(
                f"  full model (last part of its run): {self.full_frequency_hz:.4g} "
                f"Hz, {b} peak-to-peak {1e3 * self.full_p2p[b]:.4g} mm, {a} "
                f"{self.full_p2p[a] / 1e6:.4g} MPa"
            )
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)

    def to_frame(self):
        """The vector field, one row per grid point."""
        import pandas as pd

        a, b = self.states
        return pd.DataFrame(
            {
                a: self.grid_x.ravel(),
                b: self.grid_y.ravel(),
                f"d{a}/dt": self.field_x.ravel(),
                f"d{b}/dt": self.field_y.ravel(),
            }
        )

    def plot(self):
        """The phase portrait (a matplotlib Figure)."""
        from ..plotting.reduce import plot_phase_plane

        return plot_phase_plane(self)


def _field(red, X, Y, z0, progress=None, frac=(0.0, 1.0)):
    """Rates of the reduction on the grid (NaN where the quasi-steady states fail)."""
    b = red._b
    FX = np.full(X.shape, np.nan)
    FY = np.full(X.shape, np.nan)
    guess_row = z0.copy()
    for i in range(X.shape[0]):
        guess = guess_row
        for j in range(X.shape[1]):
            xs = np.array([X[i, j], Y[i, j]])
            try:
                z = red.fast_state(xs, guess)
                x = np.empty(len(b.names))
                x[b.si], x[b.fi] = xs, z
                f = np.asarray(b.f_full(x, red.inputs, model.constants(red.params))).ravel()
                FX[i, j], FY[i, j] = f[b.si]
                guess = z
                if j == 0:
                    guess_row = z
            except LspumpError:
                continue
        if progress is not None:
            progress(frac[0] + (frac[1] - frac[0]) * (i + 1) / X.shape[0])
    return FX, FY


def _last_period(t, Y, f_hz):
    T = 1.0 / f_hz
    m = t >= t[-1] - T - 1e-12
    return Y[m]


def phase_plane(
    p: Parameters | ParameterSet,
    *,
    n_grid: int = 21,
    n_null: int = 61,
    t_full: float = 1.0,
    t_reduced: float | None = None,
    kick: float = 0.05,
    dt_save: float = 2e-4,
    cycle_rtol: float = 1e-2,
    solver: Solver | None = None,
    progress=None,
) -> PhasePlane:
    """The phase plane (x1, x6) of the order-2 reduction of ``p`` (module docstring).

    Parameters
    ----------
    p : Parameters or ParameterSet
    n_grid, n_null : int
        Points per axis of the vector field and of the nullcline grid.
    t_full, t_reduced : float
        Lengths of the full and reduced runs [s] (reduced default: 2 t_full).
    kick : float
        Initial actuator displacement from the operating point, in units of y_max [-].
    dt_save : float
        Output step [s].
    cycle_rtol : float
        Relative agreement of the last two periods' x6 peak-to-peak for a converged cycle
        [-], > 0.
    solver : Solver
        rtol, atol (scaled states) of both runs.
    progress : callable, optional
        ``progress(fraction)``.
    """
    params, name = as_params(p, "phase_plane: p")
    n_grid = integer(n_grid, "n_grid", lo=5, hi=81)
    n_null = integer(n_null, "n_null", lo=11, hi=201)
    t_full = real(t_full, "t_full", lo=0.0, hi=20.0, lo_open=True, unit="s")
    kick = real(kick, "kick", lo=-1.0, hi=1.0, unit="[y_max]")
    dt_save = real(dt_save, "dt_save", lo=0.0, hi=0.01, lo_open=True, unit="s")
    cycle_rtol = real(cycle_rtol, "cycle_rtol", lo=0.0, hi=1.0, lo_open=True)
    if t_reduced is not None:
        t_reduced = real(t_reduced, "t_reduced", lo=0.0, hi=40.0, lo_open=True, unit="s")
    if progress is not None and not callable(progress):
        raise LspumpTypeError("phase_plane: progress must be a callable or None")
    solver = as_solver(solver if solver is not None else _SOLVER)
    t_reduced = 2 * t_full if t_reduced is None else t_reduced
    if not params.system.is_thesis:
        try:
            slow2 = default_slow_states(params, 2)
        except LspumpError:
            slow2 = ()
        if tuple(slow2) != ("x1", "x6"):
            raise LspumpError(
                "phase_plane: the phase plane is that of the second-order reduction in (x1, "
                f"x6), and this system ({', '.join(params.system.state_names)}) has none: only "
                "its pump and motor loads are made quasi-steady; use "
                "lspump.reduce.singular_perturbation(p, slow=...) and simulate it instead"
            )
    red = singular_perturbation(params, 2)
    names = model.state_names(params)
    i1, i6 = names.index("x1"), names.index("x6")
    op = red._op
    x0 = op.state.copy()
    x0[i6] = min(max(x0[i6] + kick * params.y_max, 0.0), params.y_max)
    notes = []
    full = simulate(params, t_end=t_full, x0=x0, dt_save=dt_save, solver=solver, parameter_set=name)
    if progress is not None:
        progress(0.15)
    rsim = red.simulate(t_end=t_reduced, x0=x0, dt_save=dt_save, solver=solver)
    if progress is not None:
        progress(0.35)
    FT = full.x[:, [i1, i6]]
    RT = rsim.x[:, [i1, i6]]
    # the cycle of the reduction
    cycle, fc, cyc_pp = None, None, {}
    half = rsim.t >= rsim.t[-1] / 2
    f_r = dominant_frequency(rsim.t[half], RT[half, 1])
    if f_r is not None and np.ptp(RT[half, 1]) > 1e-4 * params.y_max:
        T = 1.0 / f_r
        last = rsim.t >= rsim.t[-1] - T
        prev = (rsim.t >= rsim.t[-1] - 2 * T) & ~last
        pp_l, pp_p = np.ptp(RT[last, 1]), np.ptp(RT[prev, 1])
        if abs(pp_l - pp_p) <= cycle_rtol * pp_l:
            cycle, fc = RT[last], f_r
            cyc_pp = {"x1": float(np.ptp(cycle[:, 0])), "x6": float(np.ptp(cycle[:, 1]))}
        elif pp_l < pp_p:
            notes.append(
                f"the reduction's oscillation ({f_r:.4g} Hz) decays: x6 peak-to-peak "
                f"{1e3 * pp_p:.3g} -> {1e3 * pp_l:.3g} mm over the last two periods"
            )
        else:
            notes.append(
                f"the reduction still oscillates at {f_r:.4g} Hz after {t_reduced} s, "
                f"but its last two periods differ by {abs(pp_l - pp_p) / pp_l:.1%} in "
                f"x6: no converged cycle"
            )
    hf = full.t >= full.t[-1] / 2
    f_f = dominant_frequency(full.t[hf], FT[hf, 1])
    full_pp = {"x1": float(np.ptp(FT[hf, 0])), "x6": float(np.ptp(FT[hf, 1]))}
    # the plotted window: both trajectories, padded
    pts = np.vstack([FT, RT])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = np.maximum(hi - lo, [0.05 * max(abs(op.state[i1]), 1e5), 0.05 * params.y_max])
    lo, hi = lo - 0.1 * span, hi + 0.1 * span
    lo[1], hi[1] = max(lo[1], 0.0), min(hi[1], params.y_max)
    lo[0] = max(lo[0], params.P_tank)
    z0 = red._z_eq

    def grid(n):
        return np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n))

    GX, GY = grid(n_grid)
    FX, FY = _field(red, GX, GY, z0, progress, (0.35, 0.5))
    NX, NY = grid(n_null)
    NFX, NFY = _field(red, NX, NY, z0, progress, (0.5, 1.0))
    lam = np.linalg.eigvals(red.jacobian())
    typ = classify(lam)
    eqs = [
        Equilibrium(
            (float(op.state[i1]), float(op.state[i6])),
            typ,
            bool(np.all(lam.real < 0)),
            tuple(complex(z) for z in lam),
        )
    ]
    failed = int(np.sum(~np.isfinite(FX)) + np.sum(~np.isfinite(NFX)))
    if failed:
        notes.append(f"{failed} grid points without quasi-steady states (left blank)")
    return PhasePlane(
        name,
        ("x1", "x6"),
        GX,
        GY,
        FX,
        FY,
        NX,
        NY,
        NFX,
        NFY,
        eqs,
        FT,
        RT,
        cycle,
        fc,
        f_f,
        full_pp,
        cyc_pp,
        notes,
    )
