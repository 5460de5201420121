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

__all__ = [
    "derive_y_p",
    "guess_upper",
    "guess_lower",
    "guess_full_stroke",
    "pack_state",
    "guess_system",
    "node_estimates",
    "PUMP_STATES",
]

#: The thesis pump's states, present in every system (the pump is always the A10VO of the
#: thesis): the part of a system's trim start that the closed-form guesses give.
PUMP_STATES = ("x1", "x2", "x4", "x5", "x6", "x7")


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
    i1, i2, i6 = (model.state_names("motor").index(n) for n in ("x1", "x2", "x6"))
    x[i2] = control_pressure
    # initial y_p from the actuator force balance at the guess
    a = math.atan((pm.y_max - x[i6]) / pm.L)
    ts = pm.C_i * a - pm.C_p * x[i1]
    yp0 = (control_pressure * pm.A_control - x[i1] * pm.A_bias - ts / pm.L) / pm.k_1 - x[i6]
    names = model.state_names("motor")
    idx = [names.index(n) for n in ("x1", "x3", "x4", "x6", "x8")]  # unknowns (and y_p)
    rows = [names.index(n) for n in ("x1", "x2", "x3", "x5", "x7", "x8")]  # f1 f2 f3 f5 f7 f8
    scale = np.r_[model.state_scale("motor")[idx], 1e-2]  # states, then y_p [m]
    dyp = np.zeros(6)
    dyp[rows.index(names.index("x7"))] = -pm.k_1 / (pm.m_1 + pm.m_2)  # ∂f7/∂y_p, Eq. 21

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
    if not nrm <= 1e-9 or unpack(v)[0][model.state_names("motor").index("x4")] <= pm.x_null:
        raise SolverError(
            f"deriving y_p from control pressure {control_pressure:.6g} Pa failed: "
            f"scaled residual {nrm:.3g} after {it} Newton iterations"
        )
    return float(yp)


def _pump_view(p: Parameters) -> Parameters:
    """The thesis's test-bed circuit with ``p``'s pump (the closed-form guesses of the pump
    states given a load pressure)."""
    import dataclasses

    return dataclasses.replace(p, circuit=None, load_model="testbed")


def node_estimates(p: Parameters, pump: dict[str, float], p_load: float) -> dict[str, float]:
    """Estimated pressure of every node of ``p``'s system [Pa] for a trim start: the pump's
    ports from its guessed states (``P`` = x1, ``C`` and ``X`` = x2, ``LS`` = ``p_load``), the
    tank at P_tank, a load-side node (``LSH``, ``NAME.LS``, ``NAME.A``, a node whose volume
    is a load's: motor, cylinder, pressure) at ``p_load``, every other node (the valve block, hose segments) at x1.

    Parameters
    ----------
    p : Parameters
        The parameter set (with a circuit).
    pump : dict
        The guessed pump states ``{x1 [Pa], x2 [Pa], ...}``.
    p_load : float
        The estimated pressure at the pump's LS port [Pa].
    """
    from .components.base import TANK

    sysm = p.system
    (pc,) = sysm.components_of("pump")
    est: dict[str, float] = {}
    for node in sysm.nodes:
        low = node == "LSH" or node.endswith(".LS") or node.endswith(".A")
        st = sysm.node_state(node)
        if st is not None and sysm.component(sysm.state_component[st]).is_load:
            low = True
        est[node] = p_load if low else pump["x1"]
    est[pc.ports["X"]] = pump["x2"]
    est[pc.ports["C"]] = pump["x2"]
    est[pc.ports["P"]] = pump["x1"]
    est[pc.ports["LS"]] = p_load
    est[TANK] = p.P_tank
    return est


def guess_system(p: Parameters, u: np.ndarray, label: str, fixed=None) -> np.ndarray | None:
    """A trim start for a system of components (``p.circuit`` set): the thesis pump's
    closed-form guess of ``label`` (``"upper"``: :func:`guess_upper`, ``"lower"``:
    :func:`guess_lower`, ``"full-stroke"``: :func:`guess_full_stroke`, each on the test-bed
    circuit with the estimated LS-port pressure as its load), each other component's
    :meth:`~lspump.model.components.base.Component.guess` from the node pressures of
    :func:`node_estimates`, then the non-pump states solved with the pump states held
    (Newton with the exact Jacobian, rows and columns of the non-pump states), the LS-port
    pressure updated from that solution and the whole repeated (a fixed-point iteration, at
    most 6 rounds, until the LS-port pressure moves less than 1 Pa). States named in
    ``fixed`` (drift states) keep their values from ``fixed`` (``{name: value}``) or the
    component's guess. ``None`` when the upper branch is impossible (:func:`guess_upper`).

    Parameters
    ----------
    p : Parameters
        The parameter set (with a circuit).
    u : ndarray
        Constant inputs in the system's order [SI].
    label : {"upper", "lower", "full-stroke"}
        The pump's branch guess.
    fixed : dict, optional
        ``{state name: value [SI]}`` held (drift states).
    """
    sysm = p.system
    names = sysm.state_names
    fixed = dict(fixed or {})
    pv = _pump_view(p)
    cd = dict(zip(sysm.constant_names, map(float, model.constants(p))))
    m = model.compiled(p.model_key)
    c = model.constants(p)
    free = [
        i
        for i, n in enumerate(names)
        if n not in PUMP_STATES and n not in fixed and not _is_drift(sysm, n)
    ]
    xs = sysm.scale
    p_ls = 0.0
    x = None
    for _ in range(6):
        ut = np.array([u[0], u[1], p_ls])
        if label == "upper":
            g, _x2 = guess_upper(pv, ut)
            if g is None:
                return None
        elif label == "lower":
            g = guess_lower(pv, ut)
        else:
            g = guess_full_stroke(pv, ut)
        pump = dict(zip(model.STATE_NAMES_TESTBED, map(float, g)))
        est = node_estimates(p, pump, p_ls)
        own: dict[str, float] = {}
        for comp in sysm.components:
            if comp.type == "pump":
                continue
            k = (
                {q.key: cd[f"{comp.name}.{q.key}"] for q in comp.parameters}
                if not comp.legacy
                else {}
            )
            for st, v in comp.guess(k, cd, est).items():
                own[comp.state_name(st)] = float(v)
        x = np.array(
            [pump[n] if n in pump else fixed.get(n, own.get(n, 0.0)) for n in names], dtype=float
        )
        if free:
            x = _solve_subset(m, x, u, c, free, xs)
        out = model.equations(list(x), list(u), list(c), model.FLOAT, p.model_key)[1]
        new = float(out["p_ls_port"])
        done = abs(new - p_ls) < 1.0
        p_ls = new
        if done:
            break
    return x


def _is_drift(sysm, name: str) -> bool:
    comp = sysm.component(sysm.state_component[name])
    own = name if comp.legacy else name[len(comp.name) + 1 :]
    return any(s.name == own and s.drift for s in comp.states())


def _solve_subset(m, x, u, c, idx, xs) -> np.ndarray:
    """Newton on the rows and columns ``idx`` of f(x) = 0, the other states held; ``x``
    unchanged when it fails."""
    idx = np.asarray(idx)
    scale = xs[idx]

    def full(v):
        xx = x.copy()
        xx[idx] = v
        return xx

    def f(v):
        return np.asarray(m.f(full(v), u, c)).ravel()[idx]

    def j(v):
        return np.asarray(m.jac_x(full(v), u, c))[np.ix_(idx, idx)]

    v0 = x[idx].copy()
    w = 1.0 / np.maximum(np.abs(j(v0)) @ scale, 1e-300)
    try:
        v, nrm, _ = damped_newton(
            lambda v: w * f(v),
            lambda v: w[:, None] * j(v),
            v0,
            scale,
            tol=1e-12,
            max_iter=40,
            what="trim start",
        )
    except SolverError:
        return x
    if not np.all(np.isfinite(v)) or not nrm < 1e-6:
        return x
    return full(v)
