"""Operating point (equilibrium) of the model: Newton solve with the exact Jacobian (App. B).

The thesis found its operating point as the tail average of a 5 s simulation from rest
(Ch. 4.2). lspump solves f(x, u) = 0 directly with Newton's method on the exact (AD)
Jacobian, from closed-form starting guesses for each PDFCV branch (App. B: x4o above or below
x_null), and reports the branch, the eigenvalues of the exact Jacobian and the verdict. The
tests check the result against the App. B table and against a simulation's tail average.

Where no equilibrium exists inside the physical limits (the regulating branch would need a
control pressure below tank, or an actuator beyond its stops), :func:`trim` says so and why
(:class:`~lspump.errors.NoEquilibriumError`) instead of returning an unphysical root.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._check import boolean, choice
from .._numerics import damped_newton
from ..errors import LspumpError, LspumpTypeError, NoEquilibriumError, SolverError
from ..model import equations as model
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..model.statics import guess_full_stroke, guess_lower, guess_system, guess_upper
from ..results import Result, saved_fields

__all__ = [
    "OperatingPoint",
    "trim",
    "BRANCH_UPPER",
    "BRANCH_LOWER",
    "check_inputs",
    "drift_states",
    "free_indices",
]

BRANCH_UPPER = "upper"  # x4 > x_null: discharge -> control chamber (regulating)
BRANCH_LOWER = "lower"  # x4 < x_null: control chamber vented to tank


@dataclass(frozen=True)
class OperatingPoint(Result):
    """An equilibrium of the model and its local stability.

    Attributes
    ----------
    state : ndarray
        Equilibrium state (SI), ordered as :func:`lspump.model.state_names`.
    inputs : ndarray
        Inputs it was computed for, in the system's order (A_o [m²], omega_p [rad/s], p_load
        [Pa], then the component inputs).
    branch : str
        ``"upper"`` (x4 > x_null, control chamber fed, App. B's case) or ``"lower"``.
    eigenvalues : ndarray
        Eigenvalues of the exact Jacobian [rad/s], sorted by imaginary part magnitude.
    stable : bool
        All eigenvalues strictly in the left half plane.
    on_stop : str | None
        ``"actuator-full-stroke"``, ``"actuator-zero-stroke"``, ``"spool-low"``/``"spool-high"``
        when the equilibrium rests on a (penalty) stop, else ``None``.
    notes : tuple of str
        Why other branches were rejected, and similar remarks.
    fixed : tuple of str
        Drift states (``StateSpec.drift``: a cylinder's stroke) held at their given values: not
        solved for (their rates are not residuals) and left out of :attr:`eigenvalues` (their
        rows and columns removed from the Jacobian, as parameters).
    """

    params: Parameters
    state: np.ndarray
    inputs: np.ndarray
    branch: str
    eigenvalues: np.ndarray
    stable: bool
    on_stop: str | None
    residual: float
    iterations: int
    notes: tuple[str, ...] = field(default=())
    parameter_set: str = ""
    fixed: tuple[str, ...] = field(default=())

    @property
    def names(self) -> tuple[str, ...]:
        return model.state_names(self.params)

    def as_dict(self) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.names, self.state)}

    @property
    def margin_pressure(self) -> float:
        """x1 less the pressure at the pump's LS port [Pa] (the output ``margin_pressure``)."""
        if self.params.circuit is None:
            d = self.as_dict()
            x3 = d.get("x3", float(self.inputs[2]))
            return d["x1"] - x3
        out = model.equations(
            list(map(float, self.state)),
            list(map(float, self.inputs)),
            list(model.constants(self.params)),
            model.FLOAT,
            self.params.model_key,
        )[1]
        return float(out["margin_pressure"])

    @property
    def swash_angle(self) -> float:
        return math.atan((self.params.y_max - self.as_dict()["x6"]) / self.params.L)

    def jacobian(self) -> np.ndarray:
        """The exact Jacobian ∂f/∂x at the point, every state [SI]."""
        return model.jacobian(self.params, self.state, self.inputs)

    @property
    def free_names(self) -> tuple[str, ...]:
        """The states of :attr:`eigenvalues` and of the linear analyses: every state but the
        drift states (:attr:`fixed`)."""
        return tuple(n for n in self.names if n not in self.fixed)

    @property
    def free(self) -> np.ndarray:
        """Positions of :attr:`free_names` in the state vector."""
        return np.array([i for i, n in enumerate(self.names) if n not in self.fixed], dtype=int)

    def free_jacobian(self) -> np.ndarray:
        """∂f/∂x without the rows and columns of the drift states (:attr:`fixed`, parameters of
        the linear analyses) [SI]; the full Jacobian when there are none."""
        J = self.jacobian()
        if not self.fixed:
            return J
        f = self.free
        return J[np.ix_(f, f)]

    def free_scale(self) -> np.ndarray:
        """The state scale of :attr:`free_names` [SI]."""
        S = model.state_scale(self.params)
        return S if not self.fixed else S[self.free]

    def to_dict(self) -> dict[str, Any]:
        """The ``lspump trim --json`` contract."""
        return {
            "parameter_set": self.parameter_set,
            "branch": self.branch,
            "state": self.as_dict(),
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "stable": bool(self.stable),
            "on_stop": self.on_stop,
            "margin_pressure": self.margin_pressure,
            "swash_angle": self.swash_angle,
            "residual": self.residual,
            "notes": list(self.notes),
            **saved_fields(self),
        }

    def plot(self):
        """Eigenvalue map of the exact Jacobian (a matplotlib Figure)."""
        from ..plotting.stability import plot_eigenvalues

        return plot_eigenvalues(
            self.eigenvalues,
            title=f"{self.parameter_set or 'design'}: eigenvalues at the {self.branch} equilibrium",
        )

    def to_frame(self):
        import pandas as pd

        sysm = self.params.system
        rows = [
            {
                "state": n,
                "value": v,
                "unit": sysm.state_units[n],
                "description": sysm.state_labels[n],
            }
            for n, v in self.as_dict().items()
        ]
        return pd.DataFrame(rows)

    def summary(self) -> str:
        lines = [
            f"branch: {self.branch} (x4 {'>' if self.branch == BRANCH_UPPER else '<'} "
            f"x_null = {self.params.x_null:.5e} m)"
            + (f", resting on stop {self.on_stop}" if self.on_stop else "")
        ]
        sysm = self.params.system
        for n, v in self.as_dict().items():
            held = " (drift state, held)" if n in self.fixed else ""
            lines.append(f"  {n} = {v: .6e} {sysm.state_units[n]}  ({sysm.state_labels[n]}){held}")
        lines.append(
            f"  margin = {self.margin_pressure:.6e} Pa, swash angle = {self.swash_angle:.6f} rad"
        )
        lines.append("eigenvalues [rad/s]:")
        for e in self.eigenvalues:
            lines.append(f"  {e.real: .4f} {'+' if e.imag >= 0 else '-'} {abs(e.imag):.4f}j")
        lines.append(f"stable: {self.stable}")
        lines.extend(f"note: {n}" for n in self.notes)
        return "\n".join(lines)


def _sorted_eigs(J: np.ndarray) -> np.ndarray:
    ev = np.linalg.eigvals(J)
    return ev[np.lexsort((ev.imag, np.abs(ev.imag)))]


def _newton(
    p: Parameters,
    x0: np.ndarray,
    u: np.ndarray,
    *,
    tol: float = 1e-12,
    max_iter: int = 40,
    free: np.ndarray | None = None,
) -> tuple[np.ndarray, float, int]:
    """Damped Newton on f(x, u) = 0 with the exact Jacobian, in state-scale units; with
    ``free`` only those rows and columns (the others, drift states, held at ``x0``)."""
    m = model.compiled(p.model_key)
    c = model.constants(p)
    xs = model.state_scale(p)
    x0 = np.array(x0, dtype=float)
    if free is None or len(free) == len(x0):
        w = 1.0 / np.maximum(np.abs(np.asarray(m.jac_x(x0, u, c))) @ xs, 1e-300)  # residual rows
        return damped_newton(
            lambda x: w * np.asarray(m.f(x, u, c)).ravel(),
            lambda x: w[:, None] * np.asarray(m.jac_x(x, u, c)),
            x0,
            xs,
            tol=tol,
            max_iter=max_iter,
            what="operating point",
        )

    def full(v):
        xx = x0.copy()
        xx[free] = v
        return xx

    sub = np.ix_(free, free)
    w = 1.0 / np.maximum(np.abs(np.asarray(m.jac_x(x0, u, c))[sub]) @ xs[free], 1e-300)
    v, nrm, it = damped_newton(
        lambda v: w * np.asarray(m.f(full(v), u, c)).ravel()[free],
        lambda v: w[:, None] * np.asarray(m.jac_x(full(v), u, c))[sub],
        x0[free],
        xs[free],
        tol=tol,
        max_iter=max_iter,
        what="operating point",
    )
    return full(v), nrm, it


def check_inputs(p: Parameters, u) -> np.ndarray:
    """Constant inputs as an array in the system's order (``A_o [m²], omega_p [rad/s], p_load
    [Pa]``, then a system's component inputs), or the set's own; a clear error for a wrong
    shape or a value outside the inputs' physical limits.

    Parameters
    ----------
    p : Parameters
        The parameter set.
    u : array_like or None
        ``(A_o [m²], omega_p [rad/s], p_load [Pa], *component inputs [SI])``; ``None`` for the
        set's own.
    """
    from ..model.inputs import INPUT_LIMITS

    if u is None:
        return model.default_inputs(p)
    sysm = p.system
    n_u = sysm.n_u
    if n_u == 3:
        valid = "3 finite numbers (A_o [m^2], omega_p [rad/s], p_load [Pa])"
    else:
        valid = f"{n_u} finite numbers ({', '.join(sysm.input_names)}; SI)"
    where = {"argument": "u", "value": u, "valid": valid}
    try:
        arr = np.asarray(u, dtype=float)
    except (TypeError, ValueError):
        raise LspumpTypeError(f"inputs u must be {valid}, got {u!r}", **where) from None
    if arr.shape != (n_u,) or not np.all(np.isfinite(arr)):
        raise LspumpError(f"inputs u must be {valid}, got {u!r}", **where)
    limits = dict(INPUT_LIMITS)
    units = dict(model.INPUT_UNITS)
    for name, (_comp, spec) in sysm.input_specs.items():
        if name not in limits:
            limits[name] = spec.limits
            units[name] = spec.unit
    for v, name in zip(arr, sysm.input_names):
        lo, hi = limits[name]
        if not lo <= v <= hi:
            rng = f"{lo:g} .. {hi:g} {units[name]}"
            raise LspumpError(
                f"input {name} = {v:g} is outside {rng}", argument=name, value=float(v), valid=rng
            )
    if arr[1] <= 0:
        raise LspumpError(
            "input omega_p must be > 0 rad/s for an equilibrium (a stopped pump delivers no flow)",
            argument="omega_p",
            value=float(arr[1]),
            valid="> 0 rad/s",
        )
    return arr


def drift_states(p: Parameters) -> tuple[str, ...]:
    """The states of ``p``'s system marked ``StateSpec.drift`` (positions that may keep moving
    at an operating point, a cylinder's stroke): held in trim, parameters in linearization.

    Parameters
    ----------
    p : Parameters
        The parameter set.
    """
    sysm = p.system
    if sysm.is_thesis:
        return ()
    out = []
    for n in sysm.state_names:
        comp = sysm.component(sysm.state_component[n])
        own = n if comp.legacy else n[len(comp.name) + 1 :]
        if any(s.name == own and s.drift for s in comp.states()):
            out.append(n)
    return tuple(out)


def free_indices(p: Parameters) -> np.ndarray:
    """Positions of the states that are not drift states (:func:`drift_states`), in state order.

    Parameters
    ----------
    p : Parameters
        The parameter set.
    """
    d = set(drift_states(p))
    return np.array([i for i, n in enumerate(p.system.state_names) if n not in d], dtype=int)


def _classify(p: Parameters, x: np.ndarray) -> tuple[str, str | None, list[str]]:
    d = dict(zip(model.state_names(p), x))
    branch = BRANCH_UPPER if d["x4"] > p.x_null else BRANCH_LOWER
    problems = []
    on_stop = None
    if d["x6"] < 0:
        on_stop = "actuator-full-stroke"
    elif d["x6"] > p.y_max:
        on_stop = "actuator-zero-stroke"
    if d["x4"] < p.x4_min:
        on_stop = on_stop or "spool-low"
    elif d["x4"] > p.x4_max:
        on_stop = on_stop or "spool-high"
    if d["x2"] < p.P_tank - 1.0:
        problems.append(
            f"control pressure x2 = {d['x2']:.4g} Pa below tank pressure {p.P_tank:.4g} Pa"
        )
    if d["x1"] < p.P_tank - 1.0:
        problems.append(f"discharge pressure x1 = {d['x1']:.4g} Pa below tank pressure")
    return branch, on_stop, problems


def trim(
    p: Parameters | ParameterSet,
    u=None,
    *,
    x0=None,
    branch: str | None = None,
    all_branches: bool = False,
) -> OperatingPoint:
    """Equilibrium of the model for parameter set ``p`` and constant inputs ``u``.

    The thesis's circuits start Newton (exact Jacobian) from the closed-form guesses of
    :mod:`lspump.model.statics` for each PDFCV branch. A system of components
    (``p.circuit``) starts from :func:`lspump.model.statics.guess_system` (the thesis pump's
    guess of the branch, each component's ``guess``, the non-pump states solved with the pump
    held); where Newton does not converge from there, the system is settled by a simulation
    from that start (0.5 s, then 2 s more) and Newton restarted from its end state; the
    scaled residual of every attempt is reported in ``notes``, and an unconverged point is
    never returned. Drift states (``StateSpec.drift``, a cylinder's stroke) are held at
    their value in ``x0`` (else the component's guess): their rates are not residuals, and
    they are left out of the eigenvalues (:attr:`OperatingPoint.fixed`).

    Parameters
    ----------
    p : Parameters
        The parameter set (SI).
    u : array_like, optional
        Inputs in the system's order (``A_o [m²], omega_p [rad/s], p_load [Pa]``, then the
        component inputs [SI]); default: the set's own values.
    x0 : array_like, optional
        A starting state for Newton [SI] (otherwise closed-form guesses for both branches).
    branch : {"upper", "lower"}, optional
        Require this PDFCV branch. Default: the physically admissible root, upper preferred.
    all_branches : bool
        Also search the other branch once an admissible root is found (reported in ``notes``).

    Raises
    ------
    NoEquilibriumError
        No root inside the physical limits (with the reason for each branch).
    """
    p, set_name = as_params(p, "trim: p")
    u = check_inputs(p, u)
    if branch is not None:
        branch = choice(branch, "branch", (BRANCH_UPPER, BRANCH_LOWER))
    all_branches = boolean(all_branches, "all_branches")
    thesis = p.system.is_thesis
    drift = drift_states(p)
    free = free_indices(p) if drift else None
    names = model.state_names(p)
    held: dict[str, float] = {}
    candidates: list[tuple[str, np.ndarray | None]] = []  # None: a guess built when needed
    if x0 is not None:
        xg = model.check_state(p, x0, "x0")
        candidates.append(("given", xg))
        held = {n: float(xg[names.index(n)]) for n in drift}
    notes: list[str] = []
    if branch in (None, BRANCH_UPPER):
        g, x2_needed = guess_upper(p, u) if thesis else (None, 0.0)
        if not thesis:
            g = guess_system(p, u, BRANCH_UPPER, held)
            if g is None:
                x2_needed = guess_upper(_pump_only(p), np.array([u[0], u[1], 0.0]))[1]
        if g is not None:
            candidates.append((BRANCH_UPPER, g))
        else:
            notes.append(
                f"upper (regulating) branch: holding the actuator (Eq. 21) at margin "
                f"{p.margin:.4g} Pa needs control pressure x2 = {x2_needed:.4g} Pa, below tank "
                f"pressure {p.P_tank:.4g} Pa: the bias force is too weak, no equilibrium with "
                "the control chamber pressurised"
            )
    if branch in (None, BRANCH_LOWER):
        candidates.append((BRANCH_LOWER, None))  # guess built only if needed
        candidates.append(("full-stroke", None))
    found: list[OperatingPoint] = []
    for label, g in candidates:
        if found and not all_branches:
            break
        if g is None:
            if thesis:
                g = guess_lower(p, u) if label == BRANCH_LOWER else guess_full_stroke(p, u)
            else:
                g = guess_system(p, u, label, held)
            if g is None:  # (only the upper branch can be impossible)
                continue
        try:
            x, res, it = _newton(p, g, u, free=free)
        except SolverError:
            x, res, it = np.full_like(g, np.nan), math.inf, 0
            if thesis:
                notes.append(
                    f"{label} branch: Newton met a singular Jacobian from its closed-form start"
                )
                continue
        if not thesis and (not np.all(np.isfinite(x)) or res > 1e-8):
            first = res
            x, res, it, how = _settle_then_newton(p, g, u, free)
            notes.append(f"{label} start: Newton stalled at scaled residual {first:.2e}; {how}")
        if not np.all(np.isfinite(x)) or res > 1e-8:
            notes.append(
                f"{label} branch: no root found from its closed-form start "
                f"(Newton stalled at scaled residual {res:.2e})"
            )
            continue
        br, on_stop, problems = _classify(p, x)
        if branch is not None and br != branch:
            notes.append(f"{label} start converged to the {br} branch, not the requested {branch}")
            continue
        if problems:
            notes.append(f"{br} branch root rejected: " + "; ".join(problems))
            continue
        if any(np.allclose(x, f.state, rtol=1e-9, atol=1e-12) for f in found):
            continue
        J = model.jacobian(p, x, u)
        if free is not None:
            J = J[np.ix_(free, free)]
        ev = _sorted_eigs(J)
        found.append(
            OperatingPoint(
                p, x, u, br, ev, bool(np.all(ev.real < 0)), on_stop, res, it, fixed=drift
            )
        )
    if not found:
        raise NoEquilibriumError(
            "no equilibrium inside the physical limits: " + ("; ".join(notes) or "no candidate")
        )
    if (p.load_model == "motor" or not thesis) and found[0].branch == BRANCH_LOWER:
        notes.append(
            "regulating (upper) branch has no admissible equilibrium; the control "
            "chamber is vented to tank"
        )
    if drift:
        notes.append(
            "drift states held at their given values (not solved for, not in the eigenvalues): "
            + ", ".join(drift)
        )
    best = found[0]
    if len(found) > 1:
        others = ", ".join(f"{f.branch} (x1={f.as_dict()['x1']:.4g} Pa)" for f in found[1:])
        notes.append(f"other admissible equilibria: {others}")
    return OperatingPoint(
        best.params,
        best.state,
        best.inputs,
        best.branch,
        best.eigenvalues,
        best.stable,
        best.on_stop,
        best.residual,
        best.iterations,
        tuple(notes),
        set_name,
        drift,
    )


def _pump_only(p: Parameters) -> Parameters:
    import dataclasses

    return dataclasses.replace(p, circuit=None, load_model="testbed")


def _settle_then_newton(p: Parameters, g: np.ndarray, u: np.ndarray, free):
    """Simulate from ``g`` with the inputs held at ``u`` (0.5 s, then 2 s more) and restart
    Newton from each end state; returns ``(x, residual, iterations, what happened)``."""
    from ..model.inputs import Inputs
    from .simulation import simulate

    sysm = p.system
    inputs = Inputs.from_params(p, **{n: float(v) for n, v in zip(sysm.input_names, u)})
    x, res, it = np.full_like(g, np.nan), math.inf, 0
    start = np.array(g, dtype=float)
    done = 0.0
    for t_end in (0.5, 2.0):
        try:
            sim = simulate(p, t_end=t_end, x0=start, inputs=inputs, dt_save=t_end / 100)
        except SolverError as e:
            return x, res, it, f"settling by simulation failed ({e})"
        done += t_end
        start = sim.x[-1].copy()
        try:
            x, res, it = _newton(p, start, u, free=free)
        except SolverError:
            continue
        if np.all(np.isfinite(x)) and res <= 1e-8:
            return (
                x,
                res,
                it,
                (
                    f"settled by a {done:g} s simulation, then Newton converged "
                    f"(scaled residual {res:.2e})"
                ),
            )
    return x, res, it, f"after a {done:g} s simulation Newton reached scaled residual {res:.2e}"
