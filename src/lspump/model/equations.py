"""The nonlinear LS pump model: state vector Eq. 1, Eqs. 4-22, with documented hard limits.

The equations are written once, in :func:`equations`, against a tiny math back end (``ops``)
so the same text is evaluated three ways:

* symbolically with CasADi (``CASADI``): compiled right-hand side and the *exact* Jacobian by
  algorithmic differentiation, used by the fast integrator, the operating-point Newton solve
  and the linearization;
* with plain Python floats (``FLOAT``): the reference right-hand side (and the benchmark
  baseline), independent of CasADi;
* with NumPy arrays (``NUMPY``): the output signals (swash angle, flows, torques) evaluated
  along a whole trajectory.

States (Eq. 1), motor load (8 states)::

    x1 pump discharge pressure [Pa]    x5 PDFCV velocity [m/s]
    x2 control pressure [Pa]           x6 actuator position [m] (0 = full stroke)
    x3 load pressure [Pa]              x7 actuator velocity [m/s]
    x4 PDFCV position [m]              x8 motor speed [rad/s]

Test-bed mode (Ch. 4.1): the load dynamics (x3, x8) are removed and the measured load pressure is
an input, leaving the six states ``x1, x2, x4, x5, x6, x7``.

Inputs ``u = (A_o, omega_p, p_load)``: FCV area [m²], pump speed [rad/s], load pressure [Pa]
(used in the test-bed mode only).

Reconciliations (docs/reconciliations.md): actuator areas R1; metering opening measured from
x_null (Eqs. 9, 13) R2; the static flow force closes the valve and enters Eq. 12 as +F_f with
F_f <= 0 (Eq. 15's sign is not used) R3.

Hard nonlinearities added to the thesis equations (reconciliation R10), each a parameter:

* sqrt orifices regularised as ``Δp (Δp² + Δp_l²)^(-1/4)``: exactly ``sign(Δp)·sqrt|Δp|`` for
  ``|Δp| >> Δp_l`` (relative error < 1e-5 at the operating point), laminar (linear) near 0;
* penalty end stops for the actuator (0 <= x6 <= y_max) and the spool (x_null ± travel): a
  stiff one-sided spring-damper whose force never pulls (``max(0, k δ + c δ')``), damping ratio
  ``zeta_stop`` of critical, i.e. nearly inelastic; position and velocity stay consistent
  (no clamping, no velocity wind-up);
* a pressure floor: a falling pressure is stopped smoothly within ``p_floor_band`` below tank;
* optional margin droop (Ch. 4.1): the spool senses x3 less an LS-line loss above a knee
  (``ls_droop``, default 0 = the thesis's model).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from types import SimpleNamespace

import numpy as np

from ..errors import LspumpError, LspumpTypeError
from .parameters import Parameters

__all__ = [
    "STATE_NAMES_MOTOR", "STATE_NAMES_TESTBED", "STATE_UNITS", "STATE_LABELS", "STATE_SCALE",
    "OUTPUT_NAMES", "OUTPUT_UNITS", "INPUT_NAMES", "INPUT_UNITS", "CONSTANT_NAMES",
    "state_names", "state_scale", "constants", "default_inputs", "equations", "rhs_float",
    "outputs_numpy", "CompiledModel", "compiled", "rhs", "jacobian", "input_jacobian",
    "initial_state", "check_state",
]

STATE_NAMES_MOTOR = ("x1", "x2", "x3", "x4", "x5", "x6", "x7", "x8")
STATE_NAMES_TESTBED = ("x1", "x2", "x4", "x5", "x6", "x7")
STATE_UNITS = {"x1": "Pa", "x2": "Pa", "x3": "Pa", "x4": "m", "x5": "m/s", "x6": "m",
               "x7": "m/s", "x8": "rad/s"}
STATE_LABELS = {
    "x1": "pump discharge pressure", "x2": "control pressure", "x3": "load pressure",
    "x4": "PDFCV position", "x5": "PDFCV velocity", "x6": "actuator position",
    "x7": "actuator velocity", "x8": "motor speed",
}
#: Typical magnitude of each state [SI]: the one scale table of lspump. Integrators work on
#: x / STATE_SCALE (one absolute tolerance fits pressures of MPa and positions of 0.1 mm), Newton
#: solves measure steps and residuals in it, and frequency responses are evaluated on the
#: realisation scaled by it.
STATE_SCALE = {"x1": 1e6, "x2": 1e6, "x3": 1e6, "x4": 1e-4, "x5": 1e-2, "x6": 1e-3,
               "x7": 1e-2, "x8": 1.0}
OUTPUT_NAMES = ("swash_angle", "margin_pressure", "pump_flow", "fcv_flow", "pdfcv_flow",
                "flow_force", "swivel_torque")
OUTPUT_UNITS = {"swash_angle": "rad", "margin_pressure": "Pa", "pump_flow": "m^3/s",
                "fcv_flow": "m^3/s", "pdfcv_flow": "m^3/s", "flow_force": "N",
                "swivel_torque": "N m"}
INPUT_NAMES = ("A_o", "omega_p", "p_load")
INPUT_UNITS = {"A_o": "m^2", "omega_p": "rad/s", "p_load": "Pa"}

# Constants the equations use, computed from Parameters (derived values included).
CONSTANT_NAMES = (
    "beta", "V_pd", "V_c", "V_L", "V_d", "alpha_max", "C_d", "s2r", "A_bias", "A_control",
    "A_A", "pid", "K_SVA", "P_tank", "dp_lam", "K_ff", "x_p", "x_null", "k_spool", "K_SV",
    "m_spool", "y_p", "k_1", "K_AG", "m_act", "L", "y_max", "Ci_per_w2", "C_p", "V_m", "b_m",
    "J_m", "x4_min", "x4_max", "k_ss", "c_ss", "k_sa", "c_sa", "band", "droop", "droop_knee",
    "droop_width",
)


def state_names(p: Parameters | str) -> tuple[str, ...]:
    """State names of a parameter set or of a load model name (``"motor"``/``"testbed"``)."""
    lm = p.load_model if isinstance(p, Parameters) else p
    return STATE_NAMES_MOTOR if lm == "motor" else STATE_NAMES_TESTBED


def state_scale(p: Parameters | str) -> np.ndarray:
    """:data:`STATE_SCALE` as a vector in state order, for a parameter set or a load model."""
    return np.array([STATE_SCALE[n] for n in state_names(p)])


def check_state(p: Parameters, x, what: str = "x") -> np.ndarray:
    """``x`` as a float array of the right length for ``p``, finite, or a clear error."""
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise LspumpTypeError(f"{what} must be {p.n_states} numbers (states "
                              f"{', '.join(state_names(p))}), got {x!r}") from None
    if arr.shape != (p.n_states,):
        raise LspumpError(f"{what} must be {p.n_states} numbers (states "
                          f"{', '.join(state_names(p))}), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise LspumpError(f"{what} contains NaN or inf")
    return arr


def constants(p: Parameters) -> np.ndarray:
    """Flat vector of the constants in :data:`CONSTANT_NAMES` for parameter set ``p``."""
    m_act = p.m_1 + p.m_2
    d = {
        "beta": p.beta, "V_pd": p.V_pd, "V_c": p.V_c, "V_L": p.V_L, "V_d": p.V_d,
        "alpha_max": p.alpha_max, "C_d": p.C_d, "s2r": math.sqrt(2.0 / p.rho),
        "A_bias": p.A_bias, "A_control": p.A_control, "A_A": p.A_A, "pid": math.pi * p.d,
        "K_SVA": p.K_SVA, "P_tank": p.P_tank, "dp_lam": p.dp_laminar, "K_ff": p.K_ff,
        "x_p": p.x_p, "x_null": p.x_null, "k_spool": p.k_spool, "K_SV": p.K_SV,
        "m_spool": p.m_spool, "y_p": p.y_p, "k_1": p.k_1, "K_AG": p.K_AG, "m_act": m_act,
        "L": p.L, "y_max": p.y_max, "Ci_per_w2": p.N * p.M_p * p.r**2 / 2, "C_p": p.C_p,
        "V_m": p.V_m, "b_m": p.b_m, "J_m": p.J_m, "x4_min": p.x4_min, "x4_max": p.x4_max,
        "k_ss": p.k_stop_spool, "c_ss": 2 * p.zeta_stop * math.sqrt(p.k_stop_spool * p.m_spool),
        "k_sa": p.k_stop_actuator,
        "c_sa": 2 * p.zeta_stop * math.sqrt(p.k_stop_actuator * m_act),
        "band": p.p_floor_band, "droop": p.ls_droop, "droop_knee": p.ls_droop_knee,
        "droop_width": p.ls_droop_width,
    }
    return np.array([d[k] for k in CONSTANT_NAMES], dtype=float)


def default_inputs(p: Parameters) -> np.ndarray:
    """Constant inputs of a set: its FCV area, its pump speed and (test-bed) zero load pressure."""
    return np.array([p.A_o, p.omega_p, 0.0])


# ---------------------------------------------------------------------- math back ends
def _py_where(c, a, b):
    return a if c else b


FLOAT = SimpleNamespace(sqrt=math.sqrt, atan=math.atan, where=_py_where, fmax=max, fmin=min,
                        log1p=math.log1p, exp=math.exp, fabs=abs)
NUMPY = SimpleNamespace(sqrt=np.sqrt, atan=np.arctan, where=np.where, fmax=np.maximum,
                        fmin=np.minimum, log1p=np.log1p, exp=np.exp, fabs=np.abs)


def _casadi_ops():
    import casadi as ca

    return SimpleNamespace(sqrt=ca.sqrt, atan=ca.atan, where=ca.if_else, fmax=ca.fmax,
                           fmin=ca.fmin, log1p=ca.log1p, exp=ca.exp, fabs=ca.fabs)


def _orifice(dp, c, ops):
    """Regularised sqrt(2/ρ)·sign(Δp)·sqrt|Δp| (Eq. 2), laminar for |Δp| << Δp_l [√(m³/kg)·√Pa]."""
    return c.s2r * dp / ops.sqrt(ops.sqrt(dp * dp + c.dp_lam * c.dp_lam))


def _stop_force(pos, vel, lo, hi, k, cdamp, ops):
    """Penalty end-stop force [N]: pushes back into [lo, hi], never pulls (inelastic-ish)."""
    below = ops.fmax(0.0, k * (lo - pos) - cdamp * vel)
    above = ops.fmax(0.0, k * (pos - hi) + cdamp * vel)
    return ops.where(pos < lo, below, 0.0) - ops.where(pos > hi, above, 0.0)


def _sensed_load_pressure(x3, c, ops):
    """Load pressure reaching the PDFCV spring chamber [Pa]: x3 minus the optional LS-line loss
    ``droop · w · softplus((x3 − knee)/w)`` ≈ ``droop · max(0, x3 − knee)`` (margin droop of
    Ch. 4.1, attributed there to leakage; a leaking LS line loses sensed pressure). With
    ``droop = 0`` (default) this is x3 exactly, the thesis's Eq. 12."""
    z = (x3 - c.droop_knee) / c.droop_width
    return x3 - c.droop * c.droop_width * (ops.fmax(z, 0.0) + ops.log1p(ops.exp(-ops.fabs(z))))


def _floored(rate, pressure, c, ops):
    """dp/dt with the pressure floor: a falling pressure stops within ``band`` below P_tank."""
    s = ops.fmin(1.0, ops.fmax(0.0, (pressure - (c.P_tank - c.band)) / c.band))
    return ops.where(rate < 0.0, rate * s, rate)


def equations(x, u, cvec, ops, load_model: str = "motor"):
    """Right-hand side and output signals of the model (Eqs. 4-22).

    Parameters
    ----------
    x : sequence
        State (8 entries, Eq. 1; or 6 in the test-bed mode, see module docstring).
    u : sequence
        Inputs ``(A_o [m²], omega_p [rad/s], p_load [Pa])``.
    cvec : sequence
        Constants, ordered as :data:`CONSTANT_NAMES` (see :func:`constants`).
    ops : namespace
        Math back end (``FLOAT``, ``NUMPY`` or CasADi).

    Returns
    -------
    (list, dict)
        The state derivatives and the output signals of :data:`OUTPUT_NAMES` plus internal terms.
    """
    c = SimpleNamespace(**{k: cvec[i] for i, k in enumerate(CONSTANT_NAMES)})
    A_o, w, p_load = u[0], u[1], u[2]
    if load_model == "motor":
        x1, x2, x3, x4, x5, x6, x7, x8 = (x[i] for i in range(8))
    else:
        x1, x2, x4, x5, x6, x7 = (x[i] for i in range(6))
        x3 = p_load
        x8 = 0.0
    # Eq. 7: swash-plate angle from actuator position
    alpha = ops.atan((c.y_max - x6) / c.L)
    # Eq. 5: pump flow; Eq. 6: FCV flow
    q_pump = c.V_d * w * alpha / c.alpha_max
    q_fcv = A_o * c.C_d * _orifice(x1 - x3, c, ops)
    # Eq. 9: PDFCV flow into the control chamber; opening measured from x_null (R2)
    o = x4 - c.x_null
    leak = c.C_d * c.K_SVA * _orifice(x2 - c.P_tank, c, ops)
    q_up = c.C_d * c.pid * o * _orifice(x1 - x2, c, ops) - leak
    q_lo = c.C_d * c.pid * o * _orifice(x2 - c.P_tank, c, ops) - leak
    upper = o > 0.0
    q_pdfcv = ops.where(upper, q_up, q_lo)
    # Eq. 13: static flow force, closing in both branches (R3)
    f_flow = ops.where(upper, -c.K_ff * o * (x1 - x2), -c.K_ff * o * (x2 - c.P_tank))
    # Eqs. 17-19: swivel torque
    Ts = c.Ci_per_w2 * w * w * alpha - c.C_p * x1
    # end stops (penalty contacts)
    f_ss = _stop_force(x4, x5, c.x4_min, c.x4_max, c.k_ss, c.c_ss, ops)
    f_sa = _stop_force(x6, x7, 0.0, c.y_max, c.k_sa, c.c_sa, ops)
    # Eq. 4, Eq. 8, Eq. 10 (pressure-rise rate Eq. 3) with the pressure floor
    f1 = _floored(c.beta / c.V_pd * (q_pump - q_fcv - c.A_bias * x7), x1, c, ops)
    f2 = _floored(c.beta / c.V_c * (q_pdfcv - c.A_control * x7), x2, c, ops)
    # Eq. 14 / Eq. 12 (Eq. 15 with +F_f, R3)
    f4 = x5
    p_ls = _sensed_load_pressure(x3, c, ops)
    f5 = ((x1 - p_ls) * c.A_A - (c.x_p + x4) * c.k_spool - c.K_SV * x5 + f_flow + f_ss) / c.m_spool
    # Eq. 20 / Eq. 21
    f6 = x7
    f7 = (x2 * c.A_control - x1 * c.A_bias - (c.y_p + x6) * c.k_1 - c.K_AG * x7 - Ts / c.L
          + f_sa) / c.m_act
    outputs = {
        "swash_angle": alpha, "margin_pressure": x1 - x3, "pump_flow": q_pump,
        "fcv_flow": q_fcv, "pdfcv_flow": q_pdfcv, "flow_force": f_flow, "swivel_torque": Ts,
    }
    if load_model == "motor":
        f3 = _floored(c.beta / c.V_L * (q_fcv - c.V_m * x8), x3, c, ops)  # Eq. 10
        f8 = (x3 * c.V_m - c.b_m * x8) / c.J_m  # Eq. 22
        return [f1, f2, f3, f4, f5, f6, f7, f8], outputs
    return [f1, f2, f4, f5, f6, f7], outputs


# ---------------------------------------------------------------------- evaluators
def rhs_float(x, u, cvec, load_model: str = "motor") -> list[float]:
    """Plain-Python right-hand side (reference path; independent of CasADi)."""
    return equations(x, u, cvec, FLOAT, load_model)[0]


def outputs_numpy(X: np.ndarray, U: np.ndarray, cvec: np.ndarray, load_model: str) -> dict:
    """Output signals along a trajectory: ``X`` (n_t, n_x), ``U`` (n_t, 3)."""
    xs = [X[:, i] for i in range(X.shape[1])]
    us = [U[:, i] for i in range(3)]
    out = equations(xs, us, list(cvec), NUMPY, load_model)[1]
    n = X.shape[0]
    return {k: np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
            for k, v in out.items() if k in OUTPUT_NAMES}


def _args(p: Parameters, x, u):
    if not isinstance(p, Parameters):
        raise LspumpTypeError(f"expected lspump Parameters (lspump.load('thesis')), got "
                              f"{type(p).__name__}")
    x = check_state(p, x)
    u = default_inputs(p) if u is None else np.asarray(u, dtype=float)
    if u.shape != (3,) or not np.all(np.isfinite(u)):
        raise LspumpError(f"inputs u must be 3 finite numbers (A_o [m^2], omega_p [rad/s], "
                          f"p_load [Pa]), got {u!r}")
    return x, u


@dataclass(frozen=True)
class CompiledModel:
    """CasADi functions of one load variant: ``f(x,u,c)``, ``jac_x(x,u,c)``, ``jac_u(x,u,c)``."""

    load_model: str
    n_x: int
    f: object
    jac_x: object
    jac_u: object
    x: object
    u: object
    c: object
    ode: object


@lru_cache(maxsize=4)
def compiled(load_model: str = "motor") -> CompiledModel:
    """Build (once per load variant) the CasADi model with symbolic constants.

    The constants are symbolic parameters, so one build serves every parameter set: a sweep
    over thousands of designs never re-traces the model.
    """
    import casadi as ca

    n_x = 8 if load_model == "motor" else 6
    x = ca.SX.sym("x", n_x)
    u = ca.SX.sym("u", 3)
    c = ca.SX.sym("c", len(CONSTANT_NAMES))
    rates, _ = equations([x[i] for i in range(n_x)], [u[i] for i in range(3)],
                         [c[i] for i in range(c.shape[0])], _casadi_ops(), load_model)
    ode = ca.vertcat(*rates)
    f = ca.Function("f", [x, u, c], [ode])
    jac_x = ca.Function("jac_x", [x, u, c], [ca.jacobian(ode, x)])
    jac_u = ca.Function("jac_u", [x, u, c], [ca.jacobian(ode, u)])
    return CompiledModel(load_model, n_x, f, jac_x, jac_u, x, u, c, ode)


def rhs(p: Parameters, x, u=None) -> np.ndarray:
    """Right-hand side f(x, u) for parameter set ``p`` (compiled) [SI per second]."""
    x, u = _args(p, x, u)
    return np.asarray(compiled(p.load_model).f(x, u, constants(p))).ravel()


def jacobian(p: Parameters, x, u=None) -> np.ndarray:
    """Exact Jacobian ∂f/∂x (CasADi AD of :func:`equations`) at state ``x``."""
    x, u = _args(p, x, u)
    return np.asarray(compiled(p.load_model).jac_x(x, u, constants(p)))


def input_jacobian(p: Parameters, x, u=None) -> np.ndarray:
    """Exact ∂f/∂u with u = (A_o, omega_p, p_load)."""
    x, u = _args(p, x, u)
    return np.asarray(compiled(p.load_model).jac_u(x, u, constants(p)))


def initial_state(p: Parameters) -> np.ndarray:
    """Default initial state of Ch. 4.1: all zero except x4 = x_null.

    x6 = 0 is the full-stroke stop; with penalty stops the contact force is continuous there
    (zero at first touch), so starting at rest on the stop is well posed.
    """
    x0 = np.zeros(p.n_states)
    x0[state_names(p).index("x4")] = p.x_null
    return x0
