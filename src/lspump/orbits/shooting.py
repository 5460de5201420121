"""Periodic orbits of the full nonlinear model by multiple shooting, with Floquet multipliers.

The orbit x(t + T) = x(t) of ``dx/dt = f(x; c)`` is found as the root of the multiple-shooting
system: with segment start points z_0 .. z_{M-1} (scaled states) and the period T,

    R_i = φ(z_i, T/M) − z_{i+1 mod M} = 0,   i = 0 .. M−1
    g   = f(z_ref)ᵀ (z_0 − z_ref) / |f(z_ref)| = 0        (phase condition: a Poincaré section)

by Newton's method with the exact derivatives from CVODES forward sensitivities: ∂R_i/∂z_i is the
segment's sensitivity matrix Φ_i (saltation included at the stops, :mod:`lspump.solve.flow`),
∂R_i/∂T = f(φ_i)/M. The Newton step is damped by a backtracking line search on |R|. Converged
means max |R_i| ≤ ``tol`` (scaled units: the default 1e-5 is 10 Pa on a pressure, 1 nm on the
spool, 10 nm on the actuator); an orbit that does not reach it is never reported as converged.
Newton stops early when the residual stagnates at the flow map's integration noise (three
iterations without halving it); the orbit is then reported unconverged with that residual.

Floquet multipliers are the eigenvalues of the monodromy matrix Φ_{M−1} ⋯ Φ_0. One of them is
1 (the direction f(x_0) along the orbit): it is identified by its eigenvector's alignment with
f, and its distance from 1 is reported as the accuracy check. The orbit is orbitally stable when
every other multiplier lies inside the unit circle.

Starting points: the tail of a simulation (default; :func:`guess_from_simulation`), or any
state and period (e.g. a describing-function prediction or a continuation step).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import LspumpError, LspumpTypeError, NoCycleError, NoEquilibriumError, SolverError
from ..model import equations as model
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..results import Result
from ..solve.solver import Solver, as_solver
from .system import OdeSystem, pump_system

__all__ = ["PeriodicOrbit", "OrbitGuess", "shoot", "find_orbit", "guess_from_simulation",
           "ORBIT_SOLVER", "floquet"]

#: Default integrator tolerances of the orbit computations (scaled states)
ORBIT_SOLVER = Solver(rtol=1e-9, atol=1e-9)
_HARMONICS = 5


@dataclass(frozen=True)
class OrbitGuess:
    """A starting point for shooting: a state on (or near) the orbit [SI] and a period [s]."""

    x0: np.ndarray
    period: float
    source: str = "given"


@dataclass
class PeriodicOrbit(Result):
    """A periodic orbit and its Floquet multipliers.

    Attributes
    ----------
    converged : bool
        The shooting residual reached the tolerance.
    residual : float
        Max |R_i| of the multiple-shooting system [scaled states].
    period : float
        T [s].
    t, x : ndarray
        One period on a uniform grid (both ends), states in SI.
    multipliers : ndarray (complex)
        Floquet multipliers, largest modulus first.
    trivial_index : int
        Index of the trivial multiplier (eigenvector along f).
    contact_fraction : dict
        Fraction of the period on each stop and in the vented branch (pump).
    """

    system: OdeSystem = field(repr=False)
    converged: bool
    residual: float
    iterations: int
    period: float
    t: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)
    multipliers: np.ndarray
    trivial_index: int
    contact_fraction: dict
    stats: dict = field(default_factory=dict)
    source: str = ""
    tol: float = 1e-5

    # ------------------------------------------------------------------ derived
    @property
    def state_names(self) -> tuple[str, ...]:
        return self.system.state_names

    @property
    def frequency_hz(self) -> float:
        return 1.0 / self.period

    @property
    def x0(self) -> np.ndarray:
        return self.x[0]

    @property
    def trivial_multiplier(self) -> complex:
        return complex(self.multipliers[self.trivial_index])

    @property
    def trivial_multiplier_error(self) -> float:
        return float(abs(self.multipliers[self.trivial_index] - 1.0))

    @property
    def nontrivial_multipliers(self) -> np.ndarray:
        return np.delete(self.multipliers, self.trivial_index)

    @property
    def max_multiplier(self) -> float:
        """Largest |μ| of the non-trivial multipliers."""
        m = self.nontrivial_multipliers
        return float(np.max(np.abs(m))) if m.size else 0.0

    @property
    def stable(self) -> bool:
        """Orbitally stable: every non-trivial multiplier strictly inside the unit circle."""
        return self.max_multiplier < 1.0

    def _per_state(self, fn) -> dict[str, float]:
        return {n: float(fn(self.x[:-1, i])) for i, n in enumerate(self.state_names)}

    @property
    def minimum(self) -> dict[str, float]:
        return self._per_state(np.min)

    @property
    def maximum(self) -> dict[str, float]:
        return self._per_state(np.max)

    @property
    def amplitude(self) -> dict[str, float]:
        """Peak-to-peak of each state over the period [SI]."""
        return self._per_state(np.ptp)

    @property
    def mean(self) -> dict[str, float]:
        return self._per_state(np.mean)

    def harmonics(self, n: int = _HARMONICS) -> dict[str, list[dict[str, float]]]:
        """Per state, the first ``n`` harmonics: amplitude [SI] and phase [rad] of
        a_k cos(k ω t + φ_k) (phase relative to t = 0 of the orbit)."""
        X = np.fft.rfft(self.x[:-1], axis=0) / (self.x.shape[0] - 1)
        out = {}
        for i, name in enumerate(self.state_names):
            out[name] = [{"k": k, "amplitude": float(2 * abs(X[k, i])),
                          "phase": float(np.angle(X[k, i]))} for k in range(1, n + 1)]
        return out

    # ------------------------------------------------------------------ protocol
    def to_dict(self) -> dict[str, Any]:
        """The ``lspump orbit --json`` contract."""
        return {"parameter_set": self.system.parameter_set, "converged": self.converged,
                "residual": self.residual, "iterations": self.iterations,
                "period_s": self.period, "frequency_hz": self.frequency_hz,
                "floquet_multipliers": [[float(m.real), float(m.imag)] for m in self.multipliers],
                "trivial_multiplier_error": self.trivial_multiplier_error,
                "max_multiplier": self.max_multiplier, "stable": self.stable,
                "amplitude": self.amplitude, "min": self.minimum, "max": self.maximum,
                "mean": self.mean, "harmonics": self.harmonics(3),
                "contact_fraction": self.contact_fraction, "source": self.source,
                "stats": self.stats}

    def summary(self) -> str:
        units = self.system.state_units
        lines = [f"periodic orbit of {self.system.parameter_set or self.system.tag}: "
                 f"{'converged' if self.converged else 'NOT converged'} (residual "
                 f"{self.residual:.2e}, {self.iterations} Newton iterations, from "
                 f"{self.source or 'a guess'})",
                 f"  period {self.period:.9g} s, frequency {self.frequency_hz:.6g} Hz; "
                 f"{'stable' if self.stable else 'UNSTABLE'} (largest non-trivial |mu| "
                 f"{self.max_multiplier:.4g}; trivial multiplier error "
                 f"{self.trivial_multiplier_error:.1e})"]
        mu = ", ".join(f"{m.real:.4g}{m.imag:+.4g}j" if abs(m.imag) > 1e-12 else f"{m.real:.4g}"
                       for m in self.multipliers[:6])
        lines.append(f"  multipliers: {mu}{' ...' if self.multipliers.size > 6 else ''}")
        for n in self.state_names:
            lines.append(f"  {n}: min {self.minimum[n]: .5e} max {self.maximum[n]: .5e} "
                         f"p2p {self.amplitude[n]:.4e} {units.get(n, '')}")
        if self.contact_fraction:
            lines.append("  time fractions: " + ", ".join(
                f"{k} {v:.3f}" for k, v in self.contact_fraction.items()))
        return "\n".join(lines)

    def to_frame(self):
        """One period as a time series, columns with units (``t [s]``, ``x1 [Pa]``, ...)."""
        import pandas as pd

        units = self.system.state_units
        cols = {"t [s]": self.t}
        for i, n in enumerate(self.state_names):
            cols[f"{n} [{units[n]}]" if n in units else n] = self.x[:, i]
        return pd.DataFrame(cols)

    def plot(self) -> dict:
        """``{"states": ..., "phase_portraits": ...}`` figures."""
        from ..plotting.orbits import plot_orbit

        return plot_orbit(self)


# ---------------------------------------------------------------------- numerics
def floquet(Phis: list[np.ndarray], f0: np.ndarray) -> tuple[np.ndarray, int]:
    """Multipliers of the monodromy Φ_{M−1} ⋯ Φ_0 (scaled), largest first, and the index of
    the trivial one (eigenvector best aligned with f(z_0))."""
    Mono = np.eye(Phis[0].shape[0])
    for P in Phis:
        Mono = P @ Mono
    mu, V = np.linalg.eig(Mono)
    order = np.argsort(-np.abs(mu))
    mu, V = mu[order], V[:, order]
    fn = f0 / max(np.linalg.norm(f0), 1e-300)
    align = np.abs(fn @ V) / np.maximum(np.linalg.norm(V, axis=0), 1e-300)
    # the trivial multiplier: aligned with f and close to 1 (alignment decides between several
    # multipliers near 1, e.g. at a fold of cycles)
    score = align - 1e-3 * np.abs(mu - 1.0)
    near = np.abs(mu - 1.0) < 0.1
    k = int(np.argmax(np.where(near, score, -np.inf))) if near.any() else int(
        np.argmin(np.abs(mu - 1.0)))
    return mu, k


def shoot(system: OdeSystem, guess: OrbitGuess, *, segments: int = 2,
          solver: Solver | None = None, tol: float = 1e-5, max_iter: int = 25,
          n_dense: int = 1024, c: np.ndarray | None = None) -> PeriodicOrbit:
    """Multiple shooting (module docstring) from ``guess``; always returns the orbit with its
    ``converged`` flag and ``residual`` (see :func:`find_orbit` for the checked call)."""
    if not isinstance(system, OdeSystem):
        raise LspumpTypeError(f"shoot: system must be an OdeSystem, got {type(system).__name__}")
    if not isinstance(guess, OrbitGuess):
        raise LspumpTypeError(f"shoot: guess must be an OrbitGuess, got {type(guess).__name__}")
    if not (isinstance(segments, int) and 1 <= segments <= 64):
        raise LspumpError(f"shoot: segments must be a whole number in 1..64, got {segments!r}")
    if not (math.isfinite(guess.period) and guess.period > 0):
        raise LspumpError(f"shoot: the guessed period must be > 0 s, got {guess.period!r}")
    solver = as_solver(solver, ORBIT_SOLVER)
    c = system.constants if c is None else np.asarray(c, float)
    S = system.scale
    n, M = system.n, segments
    T0 = float(guess.period)
    # segment start points along the guess trajectory
    r0 = system.driver.flow(np.asarray(guess.x0, float), T0, c, rtol=solver.rtol,
                            atol=solver.atol, sens=False, n_dense=M + 1,
                            max_steps=solver.max_steps)
    z = [r0.dense[i] / S for i in range(M)]
    T = T0
    z_ref = z[0].copy()
    f_ref = system.rhs(z_ref * S, c) / S
    f_ref_n = f_ref / max(np.linalg.norm(f_ref), 1e-300)
    it, steps = 0, 0
    wall = 0.0
    history = []
    while True:
        outs = [system.driver.flow(z[i] * S, T / M, c, rtol=solver.rtol, atol=solver.atol,
                                   sens=True, max_steps=solver.max_steps) for i in range(M)]
        steps += sum(o.stats["steps"] for o in outs)
        wall += sum(o.stats["wall_seconds"] for o in outs)
        R = np.concatenate([outs[i].x_end / S - z[(i + 1) % M] for i in range(M)])
        g = float(f_ref_n @ (z[0] - z_ref))
        res = float(np.max(np.abs(R)))
        history.append(res)
        if res <= tol or it >= max_iter:
            break
        if len(history) >= 4 and res < 100 * tol and min(history[-3:]) > 0.5 * history[-4]:
            break  # stagnated at the flow map's integration noise: not converged
        # Newton system in (z_0..z_{M-1}, tau = T / T0)
        N = n * M + 1
        J = np.zeros((N, N))
        for i in range(M):
            J[i * n:(i + 1) * n, i * n:(i + 1) * n] = outs[i].Sz
            j = (i + 1) % M
            J[i * n:(i + 1) * n, j * n:(j + 1) * n] -= np.eye(n)
            J[i * n:(i + 1) * n, -1] = outs[i].f_end / S * T0 / M
        J[-1, :n] = f_ref_n
        rhs = -np.r_[R, g]
        try:
            d = np.linalg.solve(J, rhs)
        except np.linalg.LinAlgError:
            raise SolverError(f"shooting: singular Newton matrix at iteration {it + 1} "
                              f"(residual {res:.2e})") from None
        lam, accepted = 1.0, False
        for _ in range(8):
            zt = [z[i] + lam * d[i * n:(i + 1) * n] for i in range(M)]
            Tt = T + lam * d[-1] * T0
            if Tt <= 0:
                lam *= 0.5
                continue
            try:
                ot = [system.driver.flow(zt[i] * S, Tt / M, c, rtol=solver.rtol,
                                         atol=solver.atol, sens=False,
                                         max_steps=solver.max_steps) for i in range(M)]
            except SolverError:
                lam *= 0.5
                continue
            Rt = np.concatenate([ot[i].x_end / S - zt[(i + 1) % M] for i in range(M)])
            if np.max(np.abs(Rt)) < (1 - 1e-4 * lam) * res or np.max(np.abs(Rt)) <= tol:
                accepted = True
                break
            lam *= 0.5
        if not accepted:  # take the damped step anyway once; the loop judges convergence
            zt = [z[i] + lam * d[i * n:(i + 1) * n] for i in range(M)]
            Tt = max(T + lam * d[-1] * T0, 1e-3 * T)
        z, T = zt, Tt
        it += 1
    converged = res <= tol
    mu, k = floquet([o.Sz for o in outs], system.rhs(z[0] * S, c) / S)
    # one period on a uniform grid, and the time spent on each side of every surface
    per = max(2, int(math.ceil(n_dense / M)) + 1)
    dens = [system.driver.flow(z[i] * S, T / M, c, rtol=solver.rtol, atol=solver.atol,
                               sens=False, n_dense=per, max_steps=solver.max_steps)
            for i in range(M)]
    X = np.vstack([dens[i].dense[:-1] for i in range(M)] + [dens[-1].dense[-1:]])
    t = np.linspace(0.0, T, X.shape[0])
    contact = {}
    for name, (surf, side) in system.contacts.items():
        key = "t_below" if side == "below" else "t_above"
        contact[name] = float(sum(o.stats["surfaces"][surf][key] for o in dens) / T)
    events = {s.name: sum(o.stats["surfaces"][s.name]["up"] + o.stats["surfaces"][s.name]["down"]
                          for o in dens) for s in system.surfaces}
    stats = {"steps": steps, "solve_seconds": wall, "segments": M, "rtol": solver.rtol,
             "atol": solver.atol, "residual_history": history, "crossings": events}
    return PeriodicOrbit(system, bool(converged), res, it, float(T), t, X, mu, k, contact, stats,
                         guess.source, tol)


# ---------------------------------------------------------------------- starting points
def _crossings(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Times of upward crossings of the mean (linear interpolation)."""
    m = y.mean()
    s = y - m
    i = np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0]
    return t[i] + (t[i + 1] - t[i]) * (-s[i]) / (s[i + 1] - s[i])


def guess_from_simulation(params: Parameters | ParameterSet, *, solver: Solver | None = None,
                          t_max: float = 30.0, settle_tol: float = 0.01) -> OrbitGuess:
    """Simulate until an oscillation settles and take a state and period from its tail.

    Start: the operating point perturbed along its least stable mode (5 % of the state scale),
    or the Ch. 4.1 state at rest when the model has no equilibrium. Windows of about 30 periods
    of that mode (at least 0.25 s) are simulated until the peak-to-peak of every scaled state
    changes by less than ``settle_tol`` between two windows, at most ``t_max`` s.

    Raises
    ------
    NoCycleError
        The simulation settles (a stable equilibrium; a cycle may still coexist, far from it),
        or does not settle within ``t_max``.
    """
    from ..solve.operating_point import trim
    from ..solve.simulation import simulate

    params, _ = as_params(params, "guess_from_simulation: params")
    solver = as_solver(solver)
    S = model.state_scale(params)
    try:
        op = trim(params)
        ev, V = np.linalg.eig(model.jacobian(params, op.state, op.inputs) * S[None, :] /
                              S[:, None])
        k = int(np.argmax(ev.real))
        v = np.real(V[:, k])
        v = v / max(np.max(np.abs(v)), 1e-300)
        x = op.state + 0.05 * v * S
        w = abs(ev[k].imag) if abs(ev[k].imag) > 1e-9 else 2 * math.pi * 5.0
        start = f"the {op.branch} equilibrium perturbed along its least stable mode"
        stable_eq = op.stable
    except NoEquilibriumError:
        x = model.initial_state(params)
        w = 2 * math.pi * 5.0
        start = "rest (no equilibrium exists)"
        stable_eq = False
    period_est = 2 * math.pi / w
    W = max(0.25, 30 * period_est)
    dt = min(1e-3, period_est / 80)
    W = math.ceil(W / dt) * dt
    prev = None
    t_total = 0.0
    while t_total < t_max:
        res = simulate(params, t_end=W, x0=x, dt_save=dt, solver=solver, chunks=1)
        t_total += W
        Z = res.x / S
        half = Z[Z.shape[0] // 2:]
        ptp = np.ptp(half, axis=0)
        x = res.x[-1]
        if np.max(ptp) < 1e-6:
            raise NoCycleError(
                f"no cycle: the simulation from {start} settles (every scaled state's "
                f"peak-to-peak below 1e-6 after {t_total:g} s)"
                + ("; the equilibrium is linearly stable" if stable_eq else ""))
        if stable_eq and prev is not None and np.max(ptp) < 1e-3 and np.all(ptp < 0.5 * prev):
            raise NoCycleError(
                f"no cycle: the simulation from {start} settles (the oscillation decays, every "
                f"scaled state's peak-to-peak below 1e-3 and halving per window after "
                f"{t_total:g} s); the equilibrium is linearly stable")
        if prev is not None and np.max(np.abs(ptp - prev) / np.maximum(ptp, 1e-12)) < settle_tol:
            break
        prev = ptp
    else:
        raise NoCycleError(f"no settled cycle: the oscillation from {start} still changes after "
                           f"{t_max:g} s (peak-to-peak drift > {settle_tol:.0%} per window); "
                           "it may be quasi-periodic, chaotic or growing")
    # the section: upward mean crossing of the position or pressure with the largest scaled
    # swing (velocities jump at the stops; a section there makes the return map ill-posed)
    names = model.state_names(params)
    smooth = [k for k, nm in enumerate(names) if nm not in ("x5", "x7")]
    i = smooth[int(np.argmax(ptp[smooth]))]
    tt = res.t[res.t.size // 2:]
    yy = res.x[res.t.size // 2:, i]
    ups = _crossings(tt, yy)
    if ups.size < 3:
        raise NoCycleError("no cycle: fewer than three periods in the settled window")
    T0 = float(np.median(np.diff(ups[-6:])))
    t_last = ups[-1]
    j = int(np.searchsorted(res.t, t_last))
    a = (t_last - res.t[j - 1]) / (res.t[j] - res.t[j - 1])
    x0 = (1 - a) * res.x[j - 1] + a * res.x[j]
    return OrbitGuess(x0, T0, f"simulation tail ({t_total:g} s from {start})")


def find_orbit(params: Parameters | ParameterSet | OdeSystem, guess: OrbitGuess | None = None,
               *, solver: Solver | None = None, segments: int = 2, tol: float = 1e-5,
               max_iter: int = 25, n_dense: int = 1024,
               require_converged: bool = True) -> PeriodicOrbit:
    """The periodic orbit of a parameter set (or any :class:`OdeSystem` given a guess).

    Parameters
    ----------
    params : Parameters, ParameterSet or OdeSystem
    guess : OrbitGuess, optional
        Default: :func:`guess_from_simulation` (pump only).
    solver : Solver
        Tolerances of the flow maps (default :data:`ORBIT_SOLVER`, rtol = atol = 1e-9).
    segments : int
        Shooting segments M (1 = single shooting).
    tol : float
        Newton tolerance on max |R_i| [scaled states].
    require_converged : bool
        Raise :class:`~lspump.errors.SolverError` (with the residual) when Newton does not
        reach ``tol``; ``False`` returns the orbit flagged ``converged=False``.

    Raises
    ------
    NoCycleError
        No cycle to start from (the simulation settles).
    """
    solver = as_solver(solver, ORBIT_SOLVER)
    if isinstance(params, OdeSystem):
        system = params
        if guess is None:
            raise LspumpError("find_orbit: an OdeSystem needs a guess (OrbitGuess(x0, period))")
    else:
        p, _ = as_params(params, "find_orbit: params")
        system = pump_system(params)
        if guess is None:
            guess = guess_from_simulation(p, solver=Solver(rtol=1e-6, atol=1e-6))
    orbit = shoot(system, guess, segments=segments, solver=solver, tol=tol, max_iter=max_iter,
                  n_dense=n_dense)
    if require_converged and not orbit.converged:
        raise SolverError(f"periodic orbit not converged: shooting residual {orbit.residual:.2e} "
                          f"> tol {tol:.1e} after {orbit.iterations} Newton iterations (from "
                          f"{orbit.source}); try more segments or a better guess")
    return orbit
