"""Static relations of the model: closed-form starting points of the equilibrium branches, and
the bias-spring pre-load y_p that the thesis does not print (docs/reconciliations.md R4).

These are properties of the equations (Eqs. 4-22 at rest), so they live with the model; the
equilibrium solve itself is :func:`lspump.solve.operating_point.trim`.
"""

from __future__ import annotations

import math

import numpy as np

from .._numerics import damped_newton
from ..errors import SolverError
from . import equations as model
from .parameters import Parameters

__all__ = ["derive_y_p", "guess_upper", "guess_lower", "guess_full_stroke", "pack_state"]


def load_state(p: Parameters, q: float, p_load: float) -> tuple[float, float]:
    """Load pressure and motor speed that pass flow q (Eqs. 10, 22 at rest), or the test-bed
    load pressure input."""
    if p.load_model == "motor":
        x8 = q / p.V_m
        return p.b_m * x8 / p.V_m, x8
    return p_load, 0.0


def guess_upper(p: Parameters, u: np.ndarray) -> tuple[np.ndarray | None, float]:
    """Closed-form start for the regulating branch (margin ≈ Δp_margin, x4 slightly > x_null).

    Returns the guess (``None`` if the branch is impossible) and the control pressure the
    actuator force balance (Eq. 21) requires there.

    Parameters
    ----------
    p : Parameters
        The parameter set.
    u : ndarray
        Constant inputs ``(A_o [m²], omega_p [rad/s], p_load [Pa])``.
    """
    A_o, w, p_load = u
    s2r = math.sqrt(2 / p.rho)
    dp = p.margin
    q = A_o * p.C_d * s2r * math.sqrt(dp)
    x3, x8 = load_state(p, q, p_load)
    x1 = x3 + dp
    q_leak = p.leak_discharge * (x1 - p.P_tank)  # optional pump leakage (0 by default)
    a = min((q + q_leak) * p.alpha_max / (p.V_d * w), math.atan(p.y_max / p.L))
    x6 = p.y_max - p.L * math.tan(a)
    ts = p.N * p.M_p * p.r**2 * w**2 / 2 * a - p.C_p * x1
    x2 = (x1 * p.A_bias + (p.y_p + x6) * p.k_1 + ts / p.L) / p.A_control
    if x2 < p.P_tank:
        return None, x2
    x2c = max(x2, p.P_tank + 1e3)
    o = (
        p.K_SVA
        * math.sqrt(max(x2c - p.P_tank, 1.0))
        / (math.pi * p.d * math.sqrt(max(x1 - x2c, 1.0)))
    )
    x4 = p.x_null + p.spool_overlap + max(o, 1e-8)  # the supply edge opens beyond the overlap
    return pack_state(p, x1, x2c, x3, x4, x6, x8), x2


def guess_lower(p: Parameters, u: np.ndarray) -> np.ndarray:
    """Closed-form start for the vented branch (x2 = P_tank; margin from the actuator balance).

    Parameters
    ----------
    p : Parameters
        The parameter set.
    u : ndarray
        Constant inputs ``(A_o [m²], omega_p [rad/s], p_load [Pa])``.
    """
    A_o, w, p_load = u
    s2r = math.sqrt(2 / p.rho)
    amax_geo = math.atan(p.y_max / p.L)

    def state_for(dp):
        q = A_o * p.C_d * s2r * math.sqrt(max(dp, 0.0))
        x3, x8 = load_state(p, q, p_load)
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
    return pack_state(p, x1, p.P_tank, x3, x4, x6, x8)


def guess_full_stroke(p: Parameters, u: np.ndarray) -> np.ndarray:
    """Start for a pump saturated at full stroke (x6 on its stop, spool vented).

    Parameters
    ----------
    p : Parameters
        The parameter set.
    u : ndarray
        Constant inputs ``(A_o [m²], omega_p [rad/s], p_load [Pa])``.
    """
    A_o, w, p_load = u
    a = math.atan(p.y_max / p.L)
    q = p.V_d * w * a / p.alpha_max
    dp = (q / max(A_o * p.C_d * math.sqrt(2 / p.rho), 1e-300)) ** 2
    x3, x8 = load_state(p, q, p_load)
    x1 = x3 + dp
    ts = p.C_i * a - p.C_p * x1
    f_stop = x1 * p.A_bias + p.y_p * p.k_1 + ts / p.L - p.P_tank * p.A_control
    x6 = -max(f_stop, 0.0) / p.k_stop_actuator
    x4 = max(dp * p.A_A / p.k_spool - p.x_p, p.x4_min - 1e-6)
    return pack_state(p, x1, p.P_tank, x3, x4, x6, x8)


def pack_state(p, x1, x2, x3, x4, x6, x8) -> np.ndarray:
    """The full state vector (Eq. 1 order, velocities x5 = x7 = 0) of a static solution.

    Parameters
    ----------
    p : Parameters
        The set (its load model decides the layout).
    x1, x2, x3 : float
        Discharge, control and load pressure [Pa] (x3 dropped in the test-bed mode).
    x4 : float
        PDFCV position [m].
    x6 : float
        Swash-plate actuator position [m].
    x8 : float
        Motor speed [rad/s] (dropped in the test-bed mode).
    """
    if p.load_model == "motor":
        return np.array([x1, x2, x3, x4, 0.0, x6, 0.0, x8])
    return np.array([x1, x2, x4, 0.0, x6, 0.0])


def derive_y_p(p: Parameters, control_pressure: float) -> float:
    """Bias-spring pre-load y_p such that the regulating equilibrium has x2 = ``control_pressure``.

    Reconciliation R4: y_p is not printed in the thesis. With x2 fixed at the App. B value
    (1.1879e6 Pa) the static equations (f1 = f2 = f3 = f5 = f7 = f8 = 0, x5 = x7 = 0) determine
    x1, x3, x4, x6, x8 and y_p; they are solved here with the exact Jacobian of the motor model.

    Parameters
    ----------
    p : Parameters
        The set (motor mode) whose other values are kept.
    control_pressure : float
        The control pressure x2 of the regulating equilibrium [Pa], > 0.
    """
    pm = p.replace(load_model="motor", y_p=0.0)
    u = model.default_inputs(pm)
    m = model.compiled("motor")
    g, _ = guess_upper(pm, u)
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
    scale = np.r_[model.state_scale("motor")[idx], 1e-2]  # states, then y_p [m]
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
    v, nrm, it = damped_newton(
        lambda v: w * f_rows(v),
        lambda v: w[:, None] * j_rows(v),
        v0,
        scale,
        tol=1e-13,
        max_iter=60,
        what="deriving y_p",
    )
    yp = v[5]
    if not nrm <= 1e-9 or unpack(v)[0][3] <= pm.x_null:
        raise SolverError(
            f"deriving y_p from control pressure {control_pressure:.6g} Pa failed: "
            f"scaled residual {nrm:.3g} after {it} Newton iterations"
        )
    return float(yp)
