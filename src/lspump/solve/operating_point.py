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
from ..model.statics import guess_full_stroke, guess_lower, guess_upper
from ..results import Result, saved_fields

__all__ = ["OperatingPoint", "trim", "BRANCH_UPPER", "BRANCH_LOWER", "check_inputs"]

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
        Inputs (A_o [m²], omega_p [rad/s], p_load [Pa]) it was computed for.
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

    @property
    def names(self) -> tuple[str, ...]:
        return model.state_names(self.params)

    def as_dict(self) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.names, self.state)}

    @property
    def margin_pressure(self) -> float:
        d = self.as_dict()
        x3 = d.get("x3", float(self.inputs[2]))
        return d["x1"] - x3

    @property
    def swash_angle(self) -> float:
        return math.atan((self.params.y_max - self.as_dict()["x6"]) / self.params.L)

    def jacobian(self) -> np.ndarray:
        return model.jacobian(self.params, self.state, self.inputs)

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

        rows = [
            {
                "state": n,
                "value": v,
                "unit": model.STATE_UNITS[n],
                "description": model.STATE_LABELS[n],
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
        for n, v in self.as_dict().items():
            lines.append(f"  {n} = {v: .6e} {model.STATE_UNITS[n]}  ({model.STATE_LABELS[n]})")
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
    p: Parameters, x0: np.ndarray, u: np.ndarray, *, tol: float = 1e-12, max_iter: int = 40
) -> tuple[np.ndarray, float, int]:
    """Damped Newton on f(x, u) = 0 with the exact Jacobian, in state-scale units."""
    m = model.compiled(p.load_model)
    c = model.constants(p)
    xs = model.state_scale(p)
    x0 = np.array(x0, dtype=float)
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


def check_inputs(p: Parameters, u) -> np.ndarray:
    """Constant inputs ``(A_o [m²], omega_p [rad/s], p_load [Pa])`` as an array, or the set's
    own; a clear error for a wrong shape or a value outside the inputs' physical limits.

    Parameters
    ----------
    p : Parameters
        The parameter set.
    u : array_like or None
        ``(A_o [m²], omega_p [rad/s], p_load [Pa])``; ``None`` for the set's own.
    """
    from ..model.inputs import INPUT_LIMITS

    if u is None:
        return model.default_inputs(p)
    valid = "3 finite numbers (A_o [m^2], omega_p [rad/s], p_load [Pa])"
    where = {"argument": "u", "value": u, "valid": valid}
    try:
        arr = np.asarray(u, dtype=float)
    except (TypeError, ValueError):
        raise LspumpTypeError(
            f"inputs u must be 3 numbers (A_o [m^2], omega_p [rad/s], p_load [Pa]), got {u!r}",
            **where,
        ) from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise LspumpError(f"inputs u must be {valid}, got {u!r}", **where)
    for v, (name, (lo, hi)) in zip(arr, INPUT_LIMITS.items()):
        if not lo <= v <= hi:
            rng = f"{lo:g} .. {hi:g} {model.INPUT_UNITS[name]}"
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

    Parameters
    ----------
    p : Parameters
    u : array_like, optional
        ``(A_o [m²], omega_p [rad/s], p_load [Pa])``; default: the set's own values.
    x0 : array_like, optional
        A starting state for Newton (otherwise closed-form guesses for both branches).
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
    candidates: list[tuple[str, np.ndarray | None]] = []  # None: a guess built when needed
    if x0 is not None:
        candidates.append(("given", model.check_state(p, x0, "x0")))
    notes: list[str] = []
    if branch in (None, BRANCH_UPPER):
        g, x2_needed = guess_upper(p, u)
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
            g = guess_lower(p, u) if label == BRANCH_LOWER else guess_full_stroke(p, u)
        try:
            x, res, it = _newton(p, g, u)
        except SolverError:
            notes.append(
                f"{label} branch: Newton met a singular Jacobian from its closed-form start"
            )
            continue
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
        ev = _sorted_eigs(J)
        found.append(OperatingPoint(p, x, u, br, ev, bool(np.all(ev.real < 0)), on_stop, res, it))
    if not found:
        raise NoEquilibriumError(
            "no equilibrium inside the physical limits: " + ("; ".join(notes) or "no candidate")
        )
    if p.load_model == "motor" and found[0].branch == BRANCH_LOWER:
        notes.append(
            "regulating (upper) branch has no admissible equilibrium; the control "
            "chamber is vented to tank"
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
    )
