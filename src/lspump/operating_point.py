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

from . import model
from .errors import NoEquilibriumError, SolverError
from .parameters import Parameters

BRANCH_UPPER = "upper"  # x4 > x_null: discharge -> control chamber (regulating)
BRANCH_LOWER = "lower"  # x4 < x_null: control chamber vented to tank

_SCALES = {"x1": 1e7, "x2": 1e6, "x3": 1e7, "x4": 1e-4, "x5": 1e-3, "x6": 1e-2, "x7": 1e-2,
           "x8": 10.0}


@dataclass(frozen=True)
class OperatingPoint:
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

    def to_json(self, parameter_set: str = "") -> dict[str, Any]:
        """The ``lspump trim --json`` contract."""
        return {
            "parameter_set": parameter_set,
            "branch": self.branch,
            "state": self.as_dict(),
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "stable": bool(self.stable),
            "on_stop": self.on_stop,
            "margin_pressure": self.margin_pressure,
            "swash_angle": self.swash_angle,
            "notes": list(self.notes),
        }

    def to_frame(self):
        import pandas as pd

        rows = [{"state": n, "value": v, "unit": model.STATE_UNITS[n],
                 "description": model.STATE_LABELS[n]} for n, v in self.as_dict().items()]
        return pd.DataFrame(rows)

    def summary(self) -> str:
        lines = [f"branch: {self.branch} (x4 {'>' if self.branch == BRANCH_UPPER else '<'} "
                 f"x_null = {self.params.x_null:.5e} m)"
                 + (f", resting on stop {self.on_stop}" if self.on_stop else "")]
        for n, v in self.as_dict().items():
            lines.append(f"  {n} = {v: .6e} {model.STATE_UNITS[n]}  ({model.STATE_LABELS[n]})")
        lines.append(f"  margin = {self.margin_pressure:.6e} Pa, swash angle = "
                     f"{self.swash_angle:.6f} rad")
        lines.append("eigenvalues [rad/s]:")
        for e in self.eigenvalues:
            lines.append(f"  {e.real: .4f} {'+' if e.imag >= 0 else '-'} {abs(e.imag):.4f}j")
        lines.append(f"stable: {self.stable}")
        lines.extend(f"note: {n}" for n in self.notes)
        return "\n".join(lines)


def _sorted_eigs(J: np.ndarray) -> np.ndarray:
    ev = np.linalg.eigvals(J)
    return ev[np.lexsort((ev.imag, np.abs(ev.imag)))]


def _newton(p: Parameters, x0: np.ndarray, u: np.ndarray, *, tol: float = 1e-12,
            max_iter: int = 40) -> tuple[np.ndarray, float, int]:
    """Damped Newton on f(x, u) = 0 with the exact Jacobian and variable scaling."""
    m = model.compiled(p.load_model)
    c = model.constants(p)
    xs = np.array([_SCALES[n] for n in model.state_names(p)])
    x0 = np.array(x0, dtype=float)
    w = 1.0 / np.maximum(np.abs(np.asarray(m.jac_x(x0, u, c))) @ xs, 1e-300)  # residual in
    # "state-scale" units
    return _damped_newton(lambda x: w * np.asarray(m.f(x, u, c)).ravel(),
                          lambda x: w[:, None] * np.asarray(m.jac_x(x, u, c)), x0, xs,
                          tol=tol, max_iter=max_iter, what="operating point")


def _damped_newton(residual, jacobian, x0: np.ndarray, scale: np.ndarray, *, tol: float,
                   max_iter: int, what: str) -> tuple[np.ndarray, float, int]:
    """Newton with step halving on a square system, in variables scaled by ``scale``.

    ``residual(x)`` (already row-scaled) and its exact ``jacobian(x)``; a step is halved up to
    20 times until the residual norm decreases. Stops when the norm is below ``tol`` or the
    scaled step below 1e-13. Returns ``(x, residual norm, iterations)``; the caller judges
    convergence. A singular Jacobian is a :class:`SolverError` naming ``what``."""
    x = np.array(x0, dtype=float)
    f = residual(x)
    nrm = np.linalg.norm(f)
    for it in range(1, max_iter + 1):
        try:
            dz = np.linalg.solve(jacobian(x) * scale[None, :], -f)
        except np.linalg.LinAlgError:
            raise SolverError(f"{what}: singular Jacobian during Newton") from None
        dx = dz * scale
        lam = 1.0
        for _ in range(20):
            xn = x + lam * dx
            fn = residual(xn)
            nn = np.linalg.norm(fn)
            if np.isfinite(nn) and nn < (1 - 1e-4 * lam) * nrm or nn < tol:
                break
            lam *= 0.5
        x, f, nrm = xn, fn, nn
        if nrm < tol or np.max(np.abs(lam * dz)) < 1e-13:
            return x, nrm, it
    return x, nrm, max_iter


def _load_state(p: Parameters, q: float, p_load: float) -> tuple[float, float]:
    """Load pressure and motor speed that pass flow q (Eqs. 10, 22 at rest), or the test-bed
    load pressure input."""
    if p.load_model == "motor":
        x8 = q / p.V_m
        return p.b_m * x8 / p.V_m, x8
    return p_load, 0.0


def _guess_upper(p: Parameters, u: np.ndarray) -> tuple[np.ndarray | None, float]:
    """Closed-form start for the regulating branch (margin ≈ Δp_margin, x4 slightly > x_null).

    Returns the guess (``None`` if the branch is impossible) and the control pressure the
    actuator force balance (Eq. 21) requires there.
    """
    A_o, w, p_load = u
    s2r = math.sqrt(2 / p.rho)
    dp = p.margin
    q = A_o * p.C_d * s2r * math.sqrt(dp)
    x3, x8 = _load_state(p, q, p_load)
    x1 = x3 + dp
    a = min(q * p.alpha_max / (p.V_d * w), math.atan(p.y_max / p.L))
    x6 = p.y_max - p.L * math.tan(a)
    ts = p.N * p.M_p * p.r**2 * w**2 / 2 * a - p.C_p * x1
    x2 = (x1 * p.A_bias + (p.y_p + x6) * p.k_1 + ts / p.L) / p.A_control
    if x2 < p.P_tank:
        return None, x2
    x2c = max(x2, p.P_tank + 1e3)
    o = p.K_SVA * math.sqrt(max(x2c - p.P_tank, 1.0)) / (math.pi * p.d * math.sqrt(max(x1 - x2c, 1.0)))
    x4 = p.x_null + max(o, 1e-8)
    return _pack(p, x1, x2c, x3, x4, x6, x8), x2


def _guess_lower(p: Parameters, u: np.ndarray) -> np.ndarray:
    """Closed-form start for the vented branch (x2 = P_tank; margin from the actuator balance)."""
    A_o, w, p_load = u
    s2r = math.sqrt(2 / p.rho)
    amax_geo = math.atan(p.y_max / p.L)

    def state_for(dp):
        q = A_o * p.C_d * s2r * math.sqrt(max(dp, 0.0))
        x3, x8 = _load_state(p, q, p_load)
        a = min(q * p.alpha_max / (p.V_d * w), amax_geo)
        x6 = p.y_max - p.L * math.tan(a)
        return x3 + dp, x3, x6, x8, a

    def act(dp):
        x1, _, x6, _, a = state_for(dp)
        ts = p.N * p.M_p * p.r**2 * w**2 / 2 * a - p.C_p * x1
        return p.P_tank * p.A_control - x1 * p.A_bias - (p.y_p + x6) * p.k_1 - ts / p.L

    lo, hi = 1.0, max(p.margin, 1e5)
    grid = np.geomspace(lo, 10 * hi, 200)
    vals = [act(g) for g in grid]
    dp = p.margin / 2
    for i in range(len(grid) - 1):
        if vals[i] * vals[i + 1] <= 0:
            from scipy.optimize import brentq

            dp = brentq(act, grid[i], grid[i + 1])
            break
    x1, x3, x6, x8, _ = state_for(dp)
    x4 = dp * p.A_A / p.k_spool - p.x_p
    return _pack(p, x1, p.P_tank, x3, x4, x6, x8)


def _guess_full_stroke(p: Parameters, u: np.ndarray) -> np.ndarray:
    """Start for a pump saturated at full stroke (x6 on its stop, spool vented)."""
    A_o, w, p_load = u
    a = math.atan(p.y_max / p.L)
    q = p.V_d * w * a / p.alpha_max
    dp = (q / max(A_o * p.C_d * math.sqrt(2 / p.rho), 1e-300)) ** 2
    x3, x8 = _load_state(p, q, p_load)
    x1 = x3 + dp
    ts = p.C_i * a - p.C_p * x1
    f_stop = x1 * p.A_bias + p.y_p * p.k_1 + ts / p.L - p.P_tank * p.A_control
    x6 = -max(f_stop, 0.0) / p.k_stop_actuator
    x4 = max(dp * p.A_A / p.k_spool - p.x_p, p.x4_min - 1e-6)
    return _pack(p, x1, p.P_tank, x3, x4, x6, x8)


def _pack(p, x1, x2, x3, x4, x6, x8) -> np.ndarray:
    if p.load_model == "motor":
        return np.array([x1, x2, x3, x4, 0.0, x6, 0.0, x8])
    return np.array([x1, x2, x4, 0.0, x6, 0.0])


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
        problems.append(f"control pressure x2 = {d['x2']:.4g} Pa below tank pressure "
                        f"{p.P_tank:.4g} Pa")
    if d["x1"] < p.P_tank - 1.0:
        problems.append(f"discharge pressure x1 = {d['x1']:.4g} Pa below tank pressure")
    return branch, on_stop, problems


def trim(p: Parameters, u=None, *, x0=None, branch: str | None = None,
         all_branches: bool = False) -> OperatingPoint:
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
    u = model.default_inputs(p) if u is None else np.asarray(u, dtype=float)
    candidates: list[tuple[str, np.ndarray]] = []
    if x0 is not None:
        candidates.append(("given", np.asarray(x0, float)))
    notes: list[str] = []
    if branch in (None, BRANCH_UPPER):
        g, x2_needed = _guess_upper(p, u)
        if g is not None:
            candidates.append((BRANCH_UPPER, g))
        else:
            notes.append(
                f"upper (regulating) branch: holding the actuator (Eq. 21) at margin "
                f"{p.margin:.4g} Pa needs control pressure x2 = {x2_needed:.4g} Pa, below tank "
                f"pressure {p.P_tank:.4g} Pa: the bias force is too weak, no equilibrium with "
                "the control chamber pressurised")
    if branch in (None, BRANCH_LOWER):
        candidates.append((BRANCH_LOWER, None))  # guess built only if needed
        candidates.append(("full-stroke", None))
    found: list[OperatingPoint] = []
    for label, g in candidates:
        if found and not all_branches:
            break
        if g is None:
            g = _guess_lower(p, u) if label == BRANCH_LOWER else _guess_full_stroke(p, u)
        x, res, it = _newton(p, g, u)
        if not np.all(np.isfinite(x)) or res > 1e-8:
            notes.append(f"{label} branch: no root found from its closed-form start "
                         f"(Newton stalled at scaled residual {res:.2e})")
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
        notes.append("regulating (upper) branch has no admissible equilibrium; the control "
                     "chamber is vented to tank")
    best = found[0]
    if len(found) > 1:
        others = ", ".join(f"{f.branch} (x1={f.as_dict()['x1']:.4g} Pa)" for f in found[1:])
        notes.append(f"other admissible equilibria: {others}")
    return OperatingPoint(best.params, best.state, best.inputs, best.branch, best.eigenvalues,
                          best.stable, best.on_stop, best.residual, best.iterations, tuple(notes))


def derive_y_p(p: Parameters, control_pressure: float) -> float:
    """Bias-spring pre-load y_p such that the regulating equilibrium has x2 = ``control_pressure``.

    NOTES.md item 4: y_p is not printed in the thesis. With x2 fixed at the App. B value
    (1.1879e6 Pa) the static equations (f1 = f2 = f3 = f5 = f7 = f8 = 0, x5 = x7 = 0) determine
    x1, x3, x4, x6, x8 and y_p; they are solved here with the exact Jacobian of the motor model.
    """
    pm = p.replace(load_model="motor", y_p=0.0)
    u = model.default_inputs(pm)
    m = model.compiled("motor")
    g, _ = _guess_upper(pm, u)
    if g is None:
        raise SolverError("deriving y_p: the regulating branch has no closed-form start")
    x = g.copy()
    x[1] = control_pressure
    # initial y_p from the actuator force balance at the guess
    a = math.atan((pm.y_max - x[5]) / pm.L)
    ts = pm.C_i * a - pm.C_p * x[0]
    yp0 = (control_pressure * pm.A_control - x[0] * pm.A_bias - ts / pm.L) / pm.k_1 - x[5]
    idx = [0, 2, 3, 5, 7]  # x1, x3, x4, x6, x8
    rows = [0, 1, 2, 4, 6, 7]
    scale = np.array([1e7, 1e7, 1e-4, 1e-2, 10.0, 1e-2])
    dyp = np.zeros(6)
    dyp[4] = -pm.k_1 / (pm.m_1 + pm.m_2)  # ∂f7/∂y_p, Eq. 21

    def unpack(v):  # unknowns v = (x1, x3, x4, x6, x8, y_p)
        xx = x.copy()
        xx[idx] = v[:5]
        return xx, model.constants(pm.replace(y_p=v[5]))

    def f_rows(v):
        xx, c = unpack(v)
        return np.asarray(m.f(xx, u, c)).ravel()[rows]

    def j_rows(v):
        xx, c = unpack(v)
        return np.column_stack([np.asarray(m.jac_x(xx, u, c))[np.ix_(rows, idx)], dyp])

    v0 = np.concatenate([x[idx], [yp0]])
    w = 1.0 / np.maximum(np.abs(j_rows(v0)) @ scale, 1e-300)  # rows in state-scale units
    v, nrm, it = _damped_newton(lambda v: w * f_rows(v), lambda v: w[:, None] * j_rows(v), v0,
                                scale, tol=1e-13, max_iter=60, what="deriving y_p")
    yp = v[5]
    if not nrm <= 1e-9 or unpack(v)[0][3] <= pm.x_null:
        raise SolverError(f"deriving y_p from control pressure {control_pressure:.6g} Pa failed: "
                          f"scaled residual {nrm:.3g} after {it} Newton iterations")
    return float(yp)
