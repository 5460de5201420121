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

Optional extensions (the thesis's future work, Ch. 8; lspump extensions, docs/future-work.md),
each a parameter that is 0 by default, so that with all of them off every result is bit for bit
the thesis's model (the constants are symbolic: one compiled model serves every set, and the
Jacobian's sparsity is the same with the options on or off):

* pump leakage: laminar flows ``leak_discharge (x1 − P_tank)`` out of the discharge volume and
  ``leak_control (x2 − P_tank)`` out of the control chamber to the case [m³/s];
* transient flow force (Ch. 3): the damping-length term ``−ρ L_e (∂q_e/∂x4) x5`` of each metering
  edge e (Merritt's ``ρ L dq/dt`` at constant pressure difference) [N], ``damping_length_supply``
  and ``damping_length_tank``. The pressure-rate part ``ρ L (∂q/∂Δp) dΔp/dt`` (Manring and
  Zhang) is left out: it would couple f5 to f1 and f2 (a different Jacobian structure for every
  set) and it is small on the hunting cycles (docs/future-work.md);
* orifice laminar-turbulent transition from ``Re_critical`` and each orifice's hydraulic diameter
  (:func:`_phi_reynolds`), instead of the fixed ``dp_laminar`` band;
* spool overlap ``spool_overlap``: each metering edge opens only beyond that distance from
  x_null (a closed-centre valve's dead zone).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from types import SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np

from ..errors import LspumpError, LspumpTypeError
from .parameters import Parameters

if TYPE_CHECKING:  # annotations only: casadi is imported where the model is built
    import casadi as ca

__all__ = [
    "STATE_NAMES_MOTOR",
    "STATE_NAMES_TESTBED",
    "STATE_UNITS",
    "STATE_LABELS",
    "STATE_SCALE",
    "OUTPUT_NAMES",
    "OUTPUT_UNITS",
    "INPUT_NAMES",
    "INPUT_UNITS",
    "CONSTANT_NAMES",
    "state_names",
    "state_scale",
    "constants",
    "default_inputs",
    "equations",
    "rhs_float",
    "outputs_numpy",
    "CompiledModel",
    "compiled",
    "rhs",
    "jacobian",
    "input_jacobian",
    "initial_state",
    "check_state",
    "flow_breakdown",
    "FLOW_BREAKDOWN_KEYS",
    "EXTENSION_CONSTANT_NAMES",
    "EXTENSION_PARAMETERS",
    "extension_constants",
    "casadi_ops",
]

STATE_NAMES_MOTOR = ("x1", "x2", "x3", "x4", "x5", "x6", "x7", "x8")
STATE_NAMES_TESTBED = ("x1", "x2", "x4", "x5", "x6", "x7")
STATE_UNITS = {
    "x1": "Pa",
    "x2": "Pa",
    "x3": "Pa",
    "x4": "m",
    "x5": "m/s",
    "x6": "m",
    "x7": "m/s",
    "x8": "rad/s",
}
STATE_LABELS = {
    "x1": "pump discharge pressure",
    "x2": "control pressure",
    "x3": "load pressure",
    "x4": "PDFCV position",
    "x5": "PDFCV velocity",
    "x6": "actuator position",
    "x7": "actuator velocity",
    "x8": "motor speed",
}
#: Typical magnitude of each state [SI]: the one scale table of lspump. Integrators work on
#: x / STATE_SCALE (one absolute tolerance fits pressures of MPa and positions of 0.1 mm), Newton
#: solves measure steps and residuals in it, and frequency responses are evaluated on the
#: realisation scaled by it.
STATE_SCALE = {
    "x1": 1e6,
    "x2": 1e6,
    "x3": 1e6,
    "x4": 1e-4,
    "x5": 1e-2,
    "x6": 1e-3,
    "x7": 1e-2,
    "x8": 1.0,
}
OUTPUT_NAMES = (
    "swash_angle",
    "margin_pressure",
    "pump_flow",
    "fcv_flow",
    "pdfcv_flow",
    "flow_force",
    "swivel_torque",
)
OUTPUT_UNITS = {
    "swash_angle": "rad",
    "margin_pressure": "Pa",
    "pump_flow": "m^3/s",
    "fcv_flow": "m^3/s",
    "pdfcv_flow": "m^3/s",
    "flow_force": "N",
    "swivel_torque": "N m",
}
INPUT_NAMES = ("A_o", "omega_p", "p_load")
INPUT_UNITS = {"A_o": "m^2", "omega_p": "rad/s", "p_load": "Pa"}

# Constants the equations use, computed from Parameters (derived values included).
CONSTANT_NAMES = (
    "beta",
    "V_pd",
    "V_c",
    "V_L",
    "V_d",
    "alpha_max",
    "C_d",
    "s2r",
    "A_bias",
    "A_control",
    "A_A",
    "pid",
    "K_SVA",
    "P_tank",
    "dp_lam",
    "K_ff",
    "x_p",
    "x_null",
    "k_spool",
    "K_SV",
    "m_spool",
    "y_p",
    "k_1",
    "K_AG",
    "m_act",
    "L",
    "y_max",
    "Ci_per_w2",
    "C_p",
    "V_m",
    "b_m",
    "J_m",
    "x4_min",
    "x4_max",
    "k_ss",
    "c_ss",
    "k_sa",
    "c_sa",
    "band",
    "droop",
    "droop_knee",
    "droop_width",
    # optional extensions (Ch. 8 future work, lspump extensions): parameters used as they are
    "leak_discharge",
    "leak_control",
    "damping_length_supply",
    "damping_length_tank",
    "Re_critical",
    "nu",
    "spool_overlap",
    "rho",
)
#: Constants of the optional model extensions (each off by default): the tail of
#: :data:`CONSTANT_NAMES`, computed by :func:`extension_constants`. Each is the parameter of the
#: same name.
EXTENSION_CONSTANT_NAMES = CONSTANT_NAMES[CONSTANT_NAMES.index("leak_discharge") :]


def state_names(p: Parameters | str) -> tuple[str, ...]:
    """State names of a parameter set or of a load model name (``"motor"``/``"testbed"``).

    Parameters
    ----------
    p : Parameters or str
        A parameter set, or a load model name.
    """
    lm = p.load_model if isinstance(p, Parameters) else p
    return STATE_NAMES_MOTOR if lm == "motor" else STATE_NAMES_TESTBED


def state_scale(p: Parameters | str) -> np.ndarray:
    """:data:`STATE_SCALE` as a vector in state order, for a parameter set or a load model.

    Parameters
    ----------
    p : Parameters or str
        A parameter set, or a load model name (``"motor"``, ``"testbed"``).
    """
    return np.array([STATE_SCALE[n] for n in state_names(p)])


def check_state(p: Parameters, x, what: str = "x") -> np.ndarray:
    """``x`` as a float array of the right length for ``p``, finite, or a clear error.

    Parameters
    ----------
    p : Parameters
        The parameter set.
    x : array_like
        The state [SI] (8 values in the motor mode, 6 in the test-bed mode).
    what : str
        What names it in messages.
    """
    valid = f"{p.n_states} numbers (states {', '.join(state_names(p))})"
    where = {"argument": what, "value": x, "valid": valid}
    if isinstance(x, (str, bytes)):
        raise LspumpTypeError(f"{what} must be {valid}, got {x!r}", **where)
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise LspumpTypeError(f"{what} must be {valid}, got {x!r}", **where) from None
    if arr.shape != (p.n_states,):
        raise LspumpError(f"{what} must be {valid}, got shape {arr.shape}", **where)
    if not np.all(np.isfinite(arr)):
        raise LspumpError(f"{what} contains NaN or inf", **where)
    return arr


def constants(p: Parameters) -> np.ndarray:
    """Flat vector of the constants in :data:`CONSTANT_NAMES` for parameter set ``p``.

    Parameters
    ----------
    p : Parameters
        The parameter set.
    """
    m_act = p.m_1 + p.m_2
    d = {
        "beta": p.beta,
        "V_pd": p.V_pd,
        "V_c": p.V_c,
        "V_L": p.V_L,
        "V_d": p.V_d,
        "alpha_max": p.alpha_max,
        "C_d": p.C_d,
        "s2r": math.sqrt(2.0 / p.rho),
        "A_bias": p.A_bias,
        "A_control": p.A_control,
        "A_A": p.A_A,
        "pid": math.pi * p.d,
        "K_SVA": p.K_SVA,
        "P_tank": p.P_tank,
        "dp_lam": p.dp_laminar,
        "K_ff": p.K_ff,
        "x_p": p.x_p,
        "x_null": p.x_null,
        "k_spool": p.k_spool,
        "K_SV": p.K_SV,
        "m_spool": p.m_spool,
        "y_p": p.y_p,
        "k_1": p.k_1,
        "K_AG": p.K_AG,
        "m_act": m_act,
        "L": p.L,
        "y_max": p.y_max,
        "Ci_per_w2": p.N * p.M_p * p.r**2 / 2,
        "C_p": p.C_p,
        "V_m": p.V_m,
        "b_m": p.b_m,
        "J_m": p.J_m,
        "x4_min": p.x4_min,
        "x4_max": p.x4_max,
        "k_ss": p.k_stop_spool,
        "c_ss": 2 * p.zeta_stop * math.sqrt(p.k_stop_spool * p.m_spool),
        "k_sa": p.k_stop_actuator,
        "c_sa": 2 * p.zeta_stop * math.sqrt(p.k_stop_actuator * m_act),
        "band": p.p_floor_band,
        "droop": p.ls_droop,
        "droop_knee": p.ls_droop_knee,
        "droop_width": p.ls_droop_width,
    }
    d.update(extension_constants({k: getattr(p, k) for k in EXTENSION_PARAMETERS}, FLOAT))
    return np.array([d[k] for k in CONSTANT_NAMES], dtype=float)


#: Parameters the extension constants are computed from (:func:`extension_constants`).
EXTENSION_PARAMETERS = EXTENSION_CONSTANT_NAMES


def extension_constants(P, ops) -> dict:
    """The constants of the optional extensions (:data:`EXTENSION_CONSTANT_NAMES`) from the
    parameters ``P`` (``{key: value or symbol}`` with the keys of :data:`EXTENSION_PARAMETERS`)
    and a math back end: one text for the numeric constants and the symbolic ones of
    :mod:`lspump.stability.sensitivity`.

    Parameters
    ----------
    P : dict
        ``{key: value or symbol}`` with the keys of :data:`EXTENSION_PARAMETERS` [SI].
    ops : namespace
        The math back end (``FLOAT``, ``NUMPY`` or CasADi).
    """
    return {k: P[k] for k in EXTENSION_CONSTANT_NAMES}


def default_inputs(p: Parameters) -> np.ndarray:
    """Constant inputs of a set: its FCV area, its pump speed and (test-bed) zero load pressure.

    Parameters
    ----------
    p : Parameters
        The parameter set.
    """
    return np.array([p.A_o, p.omega_p, 0.0])


# ---------------------------------------------------------------------- math back ends
def _py_where(c, a, b):
    return a if c else b


def _select(cond, branch_true, branch_false, ops):
    """``ops.where(cond, branch_true(), branch_false())``, calling only the branch taken when
    ``cond`` is a plain bool (float and NumPy back ends with numeric constants): the option
    branches of :func:`equations` then cost nothing when the option is off. Symbolic (CasADi)
    conditions get both branches and ``if_else``."""
    if isinstance(cond, (bool, np.bool_)):
        return branch_true() if cond else branch_false()
    return ops.where(cond, branch_true(), branch_false())


FLOAT = SimpleNamespace(
    sqrt=math.sqrt,
    atan=math.atan,
    where=_py_where,
    fmax=max,
    fmin=min,
    log1p=math.log1p,
    exp=math.exp,
    fabs=abs,
)
NUMPY = SimpleNamespace(
    sqrt=np.sqrt,
    atan=np.arctan,
    where=np.where,
    fmax=np.maximum,
    fmin=np.minimum,
    log1p=np.log1p,
    exp=np.exp,
    fabs=np.abs,
)


def _casadi_ops():
    import casadi as ca

    return SimpleNamespace(
        sqrt=ca.sqrt,
        atan=ca.atan,
        where=ca.if_else,
        fmax=ca.fmax,
        fmin=ca.fmin,
        log1p=ca.log1p,
        exp=ca.exp,
        fabs=ca.fabs,
    )


def casadi_ops():
    """The CasADi math back end of :func:`equations` (for symbolic constants and terms)."""
    return _casadi_ops()


def _orifice(dp, c, ops):
    """Regularised sqrt(2/ρ)·sign(Δp)·sqrt|Δp| (Eq. 2), laminar for |Δp| << Δp_l [√(m³/kg)·√Pa]."""
    return c.s2r * dp / ops.sqrt(ops.sqrt(dp * dp + c.dp_lam * c.dp_lam))


#: Half-width δ of the laminar-turbulent blend in z = Re_t/Re_cr (lspump extension): laminar
#: for z <= 1 − δ, turbulent for z >= 1 + δ, a quadratic fillet between.
TRANSITION_HALF_WIDTH = 0.5
_TINY_DP = 1e-12  # [Pa] keeps sqrt|Δp| finite (value and derivative) in branches not taken


def _phi_band(dp, c, ops):
    """Fixed-band orifice law (Eq. 2 regularised, reconciliation R10) as ``(φ, ∂φ/∂Δp, ∂φ/∂D_h)``:
    φ = Δp (Δp² + Δp_l²)^(-1/4) [√Pa], ∂φ/∂Δp = (Δp²/2 + Δp_l²)(Δp² + Δp_l²)^(-5/4) [1/√Pa],
    ∂φ/∂D_h = 0; the flow is C_d A sqrt(2/ρ) φ [m³/s]."""
    r = dp * dp + c.dp_lam * c.dp_lam
    q = ops.sqrt(ops.sqrt(r))
    return dp / q, (0.5 * dp * dp + c.dp_lam * c.dp_lam) / (r * q), 0.0 * dp


def _phi_reynolds(dp, dh, c, ops):
    """Orifice law with a laminar-turbulent transition from ``Re_critical`` and the hydraulic
    diameter ``dh`` [m] (lspump extension, as Simscape's orifice blocks), as
    ``(φ, ∂φ/∂Δp, ∂φ/∂D_h)``; the flow is C_d A sqrt(2/ρ) φ [m³/s].

    z = Re_t/Re_cr with Re_t = C_d D_h sqrt(2|Δp|/ρ)/ν the Reynolds number of the turbulent law
    (so z = κ sqrt|Δp|, κ = C_d D_h sqrt(2/ρ)/(ν Re_cr) [1/√Pa]); φ = sign(Δp) sqrt|Δp| h(z) with

    * h = z for z <= 1 − δ: laminar, φ = κ Δp, i.e. flow = 2 C_d² A D_h Δp / (ρ ν Re_cr), the
      laminar orifice flow of Simscape's hydraulic orifice (equal to Eq. 2 at Re_t = Re_cr);
    * h = 1 for z >= 1 + δ: turbulent, Eq. 2 exactly;
    * h = z − (z − 1 + δ)²/(4δ) between: value and slope continuous at both ends (C¹, monotone).

    Every branch stays finite (value and derivatives) for all Δp and D_h >= 0, so the exact
    Jacobian of the selected branch is never polluted by an untaken one.
    """
    re = ops.where(c.Re_critical > 0.0, c.Re_critical, 1.0)
    kp = c.C_d * c.s2r / (c.nu * re)  # ∂z/∂(D_h sqrt|Δp|) [1/(m √Pa)]
    kappa = kp * dh
    s = ops.sqrt(ops.fmax(ops.fabs(dp), _TINY_DP))
    z = kappa * s
    d = TRANSITION_HALF_WIDTH
    za = 1.0 - d
    sg = dp / s  # sign(Δp) sqrt|Δp|
    h = z - (z - za) * (z - za) / (4.0 * d)
    hp = 1.0 - (z - za) / (2.0 * d)
    lam = (kappa * dp, kappa, kp * dp)
    tur = (sg, 0.5 / s, 0.0 * dp)
    tra = (sg * h, 0.5 * h / s + 0.5 * hp * kappa, kp * dp * hp)
    laminar, turbulent = z <= za, z >= 1.0 + d
    return tuple(
        ops.where(laminar, a, ops.where(turbulent, b, t)) for a, b, t in zip(lam, tur, tra)
    )


def _phi(dp, dh, c, ops):
    """``(φ [√Pa], ∂φ/∂Δp [1/√Pa], ∂φ/∂D_h [√Pa/m])`` of the active orifice law (Eq. 2 with
    the flow C_d A sqrt(2/ρ) φ): the Reynolds transition when ``Re_critical > 0`` (lspump
    extension), else the fixed band of reconciliation R10."""
    on = c.Re_critical > 0.0
    if isinstance(on, (bool, np.bool_)):
        return _phi_reynolds(dp, dh, c, ops) if on else _phi_band(dp, c, ops)
    rey, band = _phi_reynolds(dp, dh, c, ops), _phi_band(dp, c, ops)
    return tuple(ops.where(on, a, b) for a, b in zip(rey, band))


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
    """Right-hand side and output signals of the model (Eqs. 4-22, with the optional lspump
    extensions of the module docstring; each is off when its parameter is 0).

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
    load_model : {"motor", "testbed"}
        The load variant.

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
    rey = c.Re_critical > 0.0  # laminar-turbulent orifice transition (lspump extension)
    # Eq. 5: pump flow; Eq. 6: FCV flow (round orifice: D_h = sqrt(4 A_o / π))
    q_pump = c.V_d * w * alpha / c.alpha_max
    dh_fcv = ops.sqrt(ops.fmax(A_o, 1e-30) * (4.0 / math.pi))
    q_fcv = _select(
        rey,
        lambda: c.C_d * A_o * c.s2r * _phi_reynolds(x1 - x3, dh_fcv, c, ops)[0],
        lambda: A_o * c.C_d * _orifice(x1 - x3, c, ops),
        ops,
    )
    # Eq. 9: PDFCV flow into the control chamber; opening measured from x_null (R2). Metering
    # openings of the two edges: o_s >= 0 (supply, x1 -> x2) and o_t <= 0 (tank, x2 -> P_tank);
    # with the optional overlap each edge opens only beyond spool_overlap (a dead zone, lspump
    # extension; 0 = the thesis's critical centre, o_s = o for o > 0, o_t = o for o <= 0).
    o = x4 - c.x_null
    o_s = ops.fmax(o - c.spool_overlap, 0.0)
    o_t = ops.fmin(o + c.spool_overlap, 0.0)
    dp_s, dp_t = x1 - x2, x2 - c.P_tank
    # K_SVA: an annular clearance of area K_SVA around the spool: gap K_SVA/(π d), D_h = 2 gap
    leak = _select(
        rey,
        lambda: c.C_d * c.K_SVA * c.s2r * _phi_reynolds(dp_t, 2.0 * c.K_SVA / c.pid, c, ops)[0],
        lambda: c.C_d * c.K_SVA * _orifice(dp_t, c, ops),
        ops,
    )
    # metering edges: annular slots of width |o_e| (D_h = 2 |o_e|)
    phi_s, phi_s_dp, phi_s_dh = _phi(dp_s, 2.0 * o_s, c, ops)
    phi_t, phi_t_dp, phi_t_dh = _phi(dp_t, -2.0 * o_t, c, ops)
    m_sup = _select(
        rey,
        lambda: c.C_d * c.pid * o_s * c.s2r * phi_s,
        lambda: c.C_d * c.pid * o_s * _orifice(dp_s, c, ops),
        ops,
    )  # >= 0 for x1 > x2
    m_tank = _select(
        rey,
        lambda: c.C_d * c.pid * o_t * c.s2r * phi_t,
        lambda: c.C_d * c.pid * o_t * _orifice(dp_t, c, ops),
        ops,
    )  # <= 0 for x2 > P_tank
    q_up = m_sup - leak
    q_lo = m_tank - leak
    upper = o > 0.0
    q_pdfcv = ops.where(upper, q_up, q_lo)
    # Eq. 13: static flow force on the metering opening, closing in both branches (R3)
    f_flow = ops.where(upper, -c.K_ff * o_s * (x1 - x2), -c.K_ff * o_t * (x2 - c.P_tank))
    # Eqs. 17-19: swivel torque
    Ts = c.Ci_per_w2 * w * w * alpha - c.C_p * x1
    # end stops (penalty contacts)
    f_ss = _stop_force(x4, x5, c.x4_min, c.x4_max, c.k_ss, c.c_ss, ops)
    f_sa = _stop_force(x6, x7, 0.0, c.y_max, c.k_sa, c.c_sa, ops)
    # optional laminar pump leakage to the case at P_tank (lspump extension) [m³/s]
    q_leak_d = c.leak_discharge * (x1 - c.P_tank)
    q_leak_c = c.leak_control * (x2 - c.P_tank)
    # Eq. 4, Eq. 8, Eq. 10 (pressure-rise rate Eq. 3) with the pressure floor
    net_d = q_pump - q_fcv - c.A_bias * x7 - q_leak_d
    net_c = q_pdfcv - c.A_control * x7 - q_leak_c
    f1 = _floored(c.beta / c.V_pd * net_d, x1, c, ops)
    f2 = _floored(c.beta / c.V_c * net_c, x2, c, ops)
    # optional transient flow force (Ch. 3, the damping-length term; lspump extension):
    # F = −ρ Σ_e L_e ∂m_e/∂x4 · x5 over the two edges, m_e the signed metering flow; L_e > 0
    # opposes x5 (damping). The pressure-rate part of dm_e/dt is left out (module docstring).
    d_os = ops.where(o - c.spool_overlap > 0.0, x5, 0.0)  # d o_s / dt
    d_ot = ops.where(o + c.spool_overlap < 0.0, x5, 0.0)  # d o_t / dt
    dm_sup = c.C_d * c.pid * c.s2r * (phi_s + 2.0 * o_s * phi_s_dh) * d_os
    dm_tank = c.C_d * c.pid * c.s2r * (phi_t - 2.0 * o_t * phi_t_dh) * d_ot
    f_tr = -c.rho * (c.damping_length_supply * dm_sup + c.damping_length_tank * dm_tank)
    # Eq. 14 / Eq. 12 (Eq. 15 with +F_f, R3)
    f4 = x5
    p_ls = _sensed_load_pressure(x3, c, ops)
    f5 = (
        (x1 - p_ls) * c.A_A - (c.x_p + x4) * c.k_spool - c.K_SV * x5 + f_flow + f_ss + f_tr
    ) / c.m_spool
    # Eq. 20 / Eq. 21
    f6 = x7
    f7 = (
        x2 * c.A_control - x1 * c.A_bias - (c.y_p + x6) * c.k_1 - c.K_AG * x7 - Ts / c.L + f_sa
    ) / c.m_act
    outputs = {
        "swash_angle": alpha,
        "margin_pressure": x1 - x3,
        "pump_flow": q_pump,
        "fcv_flow": q_fcv,
        "pdfcv_flow": q_pdfcv,
        "flow_force": f_flow,
        "swivel_torque": Ts,
        # internal terms of flow_breakdown (the same expressions as the rates above)
        "q_meter_supply": m_sup,
        "q_meter_tank": -m_tank,
        "q_ksva": leak,
        "q_bias_piston": c.A_bias * x7,
        "q_control_piston": c.A_control * x7,
        "q_leak_discharge": q_leak_d,
        "q_leak_control": q_leak_c,
        "net_discharge": net_d,
        "net_control": net_c,
        "dq_meter_supply_dt": dm_sup,
        "dq_meter_tank_dt": -dm_tank,
        "p_sensed": p_ls,
        "F_pressure_spool": (x1 - p_ls) * c.A_A,
        "F_spring_spool": (c.x_p + x4) * c.k_spool,
        "F_damping_spool": c.K_SV * x5,
        "F_stop_spool": f_ss,
        "F_transient_spool": f_tr,
        "F_control_piston": x2 * c.A_control,
        "F_bias_piston": x1 * c.A_bias,
        "F_spring_actuator": (c.y_p + x6) * c.k_1,
        "F_damping_actuator": c.K_AG * x7,
        "F_swivel": Ts / c.L,
        "F_stop_actuator": f_sa,
        "opening_supply": o_s,
        "opening_tank": -o_t,
    }
    if load_model == "motor":
        net_L = q_fcv - c.V_m * x8
        f3 = _floored(c.beta / c.V_L * net_L, x3, c, ops)  # Eq. 10
        f8 = (x3 * c.V_m - c.b_m * x8) / c.J_m  # Eq. 22
        outputs.update(
            q_motor=c.V_m * x8, net_load=net_L, T_motor=x3 * c.V_m, T_damping_motor=c.b_m * x8
        )
        return [f1, f2, f3, f4, f5, f6, f7, f8], outputs
    return [f1, f2, f4, f5, f6, f7], outputs


# ---------------------------------------------------------------------- evaluators
def rhs_float(x, u, cvec, load_model: str = "motor") -> list[float]:
    """Plain-Python right-hand side of Eqs. 4-22 (reference path; independent of CasADi).

    Parameters
    ----------
    x : sequence of float
        State (Eq. 1 order) [SI].
    u : sequence of float
        Inputs ``(A_o [m²], omega_p [rad/s], p_load [Pa])``.
    cvec : sequence of float
        The constants in :data:`CONSTANT_NAMES` order (:func:`constants`) [SI].
    load_model : {"motor", "testbed"}
        The load variant (8 states with the motor; 6 on the test bed, where x3 is the
        measured input p_load and x8 does not exist).
    """
    return equations(x, u, cvec, FLOAT, load_model)[0]


def outputs_numpy(X: np.ndarray, U: np.ndarray, cvec: np.ndarray, load_model: str) -> dict:
    """Output signals of Eqs. 4-22 along a trajectory (:data:`OUTPUT_NAMES`: the swash angle of
    Eq. 7, the margin pressure, the flows of Eqs. 5, 6 and 9, the flow force of Eq. 13, the
    swivel torque) [SI].

    Parameters
    ----------
    X : ndarray
        States, shape (n_t, n_x) [SI].
    U : ndarray
        Inputs, shape (n_t, 3): A_o [m²], omega_p [rad/s], p_load [Pa].
    cvec : ndarray
        The constants in :data:`CONSTANT_NAMES` order (:func:`constants`) [SI].
    load_model : {"motor", "testbed"}
        The load variant of the states.
    """
    xs = [X[:, i] for i in range(X.shape[1])]
    us = [U[:, i] for i in range(3)]
    out = equations(xs, us, list(cvec), NUMPY, load_model)[1]
    n = X.shape[0]
    return {
        k: np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
        for k, v in out.items()
        if k in OUTPUT_NAMES
    }


#: Keys of :func:`flow_breakdown`: ``{key: (unit, meaning)}`` (motor-only keys marked).
FLOW_BREAKDOWN_KEYS = {
    # volumetric flows [m^3/s], each >= 0 in its named direction in normal operation
    "q_pump": ("m^3/s", "pump displacement flow into the discharge volume, Eq. 5"),
    "q_fcv": ("m^3/s", "discharge volume -> load through the FCV, Eq. 6 (negative: back-flow)"),
    "q_meter_supply": (
        "m^3/s",
        "PDFCV supply edge, discharge -> control chamber (open for "
        "x4 > x_null), Eq. 9; not drawn from the discharge volume in Eq. 4",
    ),
    "q_meter_tank": (
        "m^3/s",
        "PDFCV tank edge, control chamber -> tank (open for x4 <= x_null), Eq. 9",
    ),
    "q_ksva": ("m^3/s", "K_SVA circumferential leakage, control chamber -> tank, Eq. 9"),
    "q_pdfcv": (
        "m^3/s",
        "net PDFCV flow into the control chamber = q_meter_supply - "
        "q_meter_tank - q_ksva (the output pdfcv_flow), Eq. 9",
    ),
    "q_bias_piston": (
        "m^3/s",
        "A_bias x7: taken from the discharge volume by the bias piston (x7 > 0 destrokes), Eq. 4",
    ),
    "q_control_piston": (
        "m^3/s",
        "A_control x7: taken from the control chamber by the control piston, Eq. 8",
    ),
    "q_leak_discharge": (
        "m^3/s",
        "pump leakage discharge volume -> case, leak_discharge (x1 - "
        "P_tank) (lspump extension; 0 by default)",
    ),
    "q_leak_control": (
        "m^3/s",
        "leakage control chamber -> case, leak_control (x2 - P_tank) "
        "(lspump extension; 0 by default)",
    ),
    "q_motor": ("m^3/s", "motor flow V_m x8 out of the load volume, Eq. 10 (motor only)"),
    "net_discharge": ("m^3/s", "net inflow of the discharge volume: dx1/dt = beta/V_pd * this"),
    "net_control": ("m^3/s", "net inflow of the control chamber: dx2/dt = beta/V_c * this"),
    "net_load": ("m^3/s", "net inflow of the load volume: dx3/dt = beta/V_L * this (motor only)"),
    # pressures [Pa]
    "p_discharge": ("Pa", "x1"),
    "p_control": ("Pa", "x2"),
    "p_load": ("Pa", "x3 (motor) or the load-pressure input (test bed)"),
    "p_tank": ("Pa", "P_tank, also the case pressure"),
    "p_sensed": (
        "Pa",
        "load pressure in the PDFCV spring chamber (x3 less the optional LS-line droop)",
    ),
    "margin": ("Pa", "x1 - x3"),
    # forces [N] (+ = toward larger x4 / x6) and torques [N m], speeds
    "F_pressure_spool": ("N", "(x1 - p_sensed) A_A on the PDFCV, Eq. 12"),
    "F_spring_spool": ("N", "(x_p + x4) k_spool, opposing +x4, Eq. 12"),
    "F_damping_spool": ("N", "K_SV x5, opposing +x4, Eq. 12"),
    "F_flow_spool": ("N", "static flow force on the PDFCV (<= 0, closing), Eq. 13"),
    "F_stop_spool": ("N", "PDFCV end-stop contact force"),
    "F_transient_spool": (
        "N",
        "transient flow force -rho (L_s dq_meter_supply/dt - L_t "
        "dq_meter_tank/dt) (lspump extension; 0 by default), enters with +",
    ),
    "dq_meter_supply_dt": (
        "m^3/s^2",
        "opening-rate part of dq_meter_supply/dt: (dq_meter_supply/dx4) x5",
    ),
    "dq_meter_tank_dt": (
        "m^3/s^2",
        "opening-rate part of dq_meter_tank/dt: (dq_meter_tank/dx4) x5",
    ),
    "opening_supply": ("m", "metering opening of the supply edge, max(x4 - x_null - overlap, 0)"),
    "opening_tank": ("m", "metering opening of the tank edge, max(x_null - overlap - x4, 0)"),
    "F_control_piston": ("N", "x2 A_control, Eq. 21"),
    "F_bias_piston": ("N", "x1 A_bias, opposing +x6, Eq. 21"),
    "F_spring_actuator": ("N", "(y_p + x6) k_1, opposing +x6, Eq. 21"),
    "F_damping_actuator": ("N", "K_AG x7, opposing +x6, Eq. 21"),
    "F_swivel": ("N", "T_s / L, opposing +x6, Eqs. 17-19, 21"),
    "F_stop_actuator": ("N", "actuator end-stop contact force"),
    "T_swivel": ("N m", "swivel torque T_s, Eqs. 17-19"),
    "T_motor": ("N m", "x3 V_m, motor torque, Eq. 22 (motor only)"),
    "T_damping_motor": ("N m", "b_m x8, Eq. 22 (motor only)"),
    "v_spool": ("m/s", "x5"),
    "v_actuator": ("m/s", "x7"),
    "omega_motor": ("rad/s", "x8 (0 in the test-bed mode)"),
    "omega_pump": ("rad/s", "pump speed input"),
    "swash_angle": ("rad", "Eq. 7"),
}
_BREAKDOWN_FROM_OUTPUTS = {
    "q_pump": "pump_flow",
    "q_fcv": "fcv_flow",
    "q_pdfcv": "pdfcv_flow",
    "F_flow_spool": "flow_force",
    "T_swivel": "swivel_torque",
    "margin": "margin_pressure",
    "swash_angle": "swash_angle",
}


def flow_breakdown(params: Parameters, x, u=None) -> dict[str, float]:
    """Every volumetric flow [m³/s], pressure [Pa], force [N] and torque [N m] of the model at
    state ``x`` and inputs ``u`` (default: the set's own), for power accounting.

    Keys and sign conventions: :data:`FLOW_BREAKDOWN_KEYS` (``q_motor``, ``net_load``,
    ``T_motor``, ``T_damping_motor`` only for the motor load). The values are the very terms of
    :func:`equations` (evaluated with plain floats), so they cannot drift from the ODE:

    * ``dx1/dt = beta/V_pd * net_discharge``, ``net_discharge = q_pump - q_fcv - q_bias_piston
      - q_leak_discharge`` (Eq. 4);
    * ``dx2/dt = beta/V_c * net_control``, ``net_control = q_meter_supply - q_meter_tank -
      q_ksva - q_control_piston - q_leak_control`` (Eqs. 8-9);
    * ``dx3/dt = beta/V_L * net_load``, ``net_load = q_fcv - q_motor`` (Eq. 10),

    except where the pressure floor acts (a falling pressure within ``p_floor_band`` below
    P_tank). As in the thesis, Eq. 4 does not subtract ``q_meter_supply`` from the discharge
    volume (the PDFCV supply is tapped downstream of it); an energy balance should count it as
    leaving at x1.

    Parameters
    ----------
    params : Parameters
        The parameter set.
    x : array_like
        State (Eq. 1 order) [SI].
    u : array_like, optional
        Inputs ``(A_o [m²], omega_p [rad/s], p_load [Pa])``; default the set's constants.
    """
    x, u = _args(params, x, u)
    lm = params.load_model
    out = equations(list(map(float, x)), list(map(float, u)), list(constants(params)), FLOAT, lm)[1]
    names = state_names(params)
    st = dict(zip(names, map(float, x)))
    res = {}
    for k in FLOW_BREAKDOWN_KEYS:
        if k in out:
            res[k] = out[k]
        elif k in _BREAKDOWN_FROM_OUTPUTS:
            res[k] = out[_BREAKDOWN_FROM_OUTPUTS[k]]
    res.update(
        p_discharge=st["x1"],
        p_control=st["x2"],
        p_load=st["x3"] if lm == "motor" else float(u[2]),
        p_tank=params.P_tank,
        v_spool=st["x5"],
        v_actuator=st["x7"],
        omega_motor=st.get("x8", 0.0),
        omega_pump=float(u[1]),
    )
    return {k: float(res[k]) for k in FLOW_BREAKDOWN_KEYS if k in res}


def _args(p: Parameters, x, u):
    if not isinstance(p, Parameters):
        raise LspumpTypeError(
            f"expected lspump Parameters (lspump.load('thesis')), got {type(p).__name__}"
        )
    x = check_state(p, x)
    u = default_inputs(p) if u is None else np.asarray(u, dtype=float)
    if u.shape != (3,) or not np.all(np.isfinite(u)):
        raise LspumpError(
            f"inputs u must be 3 finite numbers (A_o [m^2], omega_p [rad/s], "
            f"p_load [Pa]), got {u!r}"
        )
    return x, u


@dataclass(frozen=True)
class CompiledModel:
    """CasADi functions of one load variant: ``f(x,u,c)``, ``jac_x(x,u,c)``, ``jac_u(x,u,c)``."""

    load_model: str
    n_x: int
    f: ca.Function
    jac_x: ca.Function
    jac_u: ca.Function
    x: ca.SX
    u: ca.SX
    c: ca.SX
    ode: ca.SX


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
    rates, _ = equations(
        [x[i] for i in range(n_x)],
        [u[i] for i in range(3)],
        [c[i] for i in range(c.shape[0])],
        _casadi_ops(),
        load_model,
    )
    ode = ca.vertcat(*rates)
    f = ca.Function("f", [x, u, c], [ode])
    jac_x = ca.Function("jac_x", [x, u, c], [ca.jacobian(ode, x)])
    jac_u = ca.Function("jac_u", [x, u, c], [ca.jacobian(ode, u)])
    return CompiledModel(load_model, n_x, f, jac_x, jac_u, x, u, c, ode)


def rhs(p: Parameters, x, u=None) -> np.ndarray:
    """Right-hand side f(x, u) of Eqs. 4-22 for parameter set ``p`` (compiled) [SI per second].

    Parameters
    ----------
    p : Parameters
        The parameter set.
    x : array_like
        State (Eq. 1 order) [SI].
    u : array_like, optional
        Inputs ``(A_o [m²], omega_p [rad/s], p_load [Pa])``; default the set's constants.
    """
    x, u = _args(p, x, u)
    return np.asarray(compiled(p.load_model).f(x, u, constants(p))).ravel()


def jacobian(p: Parameters, x, u=None) -> np.ndarray:
    """Exact Jacobian ∂f/∂x of Eqs. 4-22 (Eq. 24; CasADi AD of :func:`equations`, not the
    App. B partials) at state ``x`` [SI per second per SI unit of each state].

    Parameters
    ----------
    p : Parameters
        The parameter set.
    x : array_like
        State (Eq. 1 order) [SI].
    u : array_like, optional
        Inputs ``(A_o [m²], omega_p [rad/s], p_load [Pa])``; default the set's constants.
    """
    x, u = _args(p, x, u)
    return np.asarray(compiled(p.load_model).jac_x(x, u, constants(p)))


def input_jacobian(p: Parameters, x, u=None) -> np.ndarray:
    """Exact ∂f/∂u of Eqs. 4-22 with u = (A_o, omega_p, p_load) (the B matrix of Eq. 24's
    linearization).

    Parameters
    ----------
    p : Parameters
        The parameter set.
    x : array_like
        State (Eq. 1 order) [SI].
    u : array_like, optional
        Inputs ``(A_o [m²], omega_p [rad/s], p_load [Pa])``; default the set's constants.
    """
    x, u = _args(p, x, u)
    return np.asarray(compiled(p.load_model).jac_u(x, u, constants(p)))


def initial_state(p: Parameters) -> np.ndarray:
    """Default initial state of Ch. 4.1: all zero except x4 = x_null.

    x6 = 0 is the full-stroke stop; with penalty stops the contact force is continuous there
    (zero at first touch), so starting at rest on the stop is well posed.

    Parameters
    ----------
    p : Parameters
        The parameter set (its load model fixes the state's length).
    """
    x0 = np.zeros(p.n_states)
    x0[state_names(p).index("x4")] = p.x_null
    return x0
