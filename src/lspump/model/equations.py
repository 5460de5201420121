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
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import LspumpError, LspumpTypeError

# the shared primitives, re-exported under their former names (tests and older code use them)
from .components.orifices import (  # noqa: F401
    FLOAT,
    NUMPY,
    TRANSITION_HALF_WIDTH,
    _casadi_ops,
    _orifice,
    _phi,
    _phi_band,
    _phi_reynolds,
    casadi_ops,
)
from .components.orifices import floored as _floored  # noqa: F401
from .components.orifices import stop_force as _stop_force  # noqa: F401
from .components.thesis import CONSTANT_NAMES, _select, _sensed_load_pressure  # noqa: F401
from .parameters import Parameters
from .system import system_for

if TYPE_CHECKING:  # annotations only: casadi is imported where the model is built
    import casadi as ca

    from .system import System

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

# Constants the equations use, computed from Parameters (derived values included): the
# constants of the thesis's components (lspump.model.components.thesis).
#: Constants of the optional model extensions (each off by default): the tail of
#: :data:`CONSTANT_NAMES`, computed by :func:`extension_constants`. Each is the parameter of the
#: same name.
EXTENSION_CONSTANT_NAMES = CONSTANT_NAMES[CONSTANT_NAMES.index("leak_discharge") :]


def state_names(p: Parameters | Any) -> tuple[str, ...]:
    """State names of a parameter set or of a model key (``"motor"``, ``"testbed"``, a circuit's
    structure): ``x1`` .. ``x8`` for the thesis's states, ``COMPONENT.STATE`` for others.

    Parameters
    ----------
    p : Parameters or str or Structure
        A parameter set, or a model key.
    """
    return system_of(p).state_names


def state_scale(p: Parameters | Any) -> np.ndarray:
    """Typical magnitude of each state in state order [SI] (:data:`STATE_SCALE` for the thesis's
    states, each component's own scale for others), for a parameter set or a model key.

    Parameters
    ----------
    p : Parameters or str or Structure
        A parameter set, or a model key (``"motor"``, ``"testbed"``, a circuit's structure).
    """
    return system_of(p).scale.copy()


def check_state(p: Parameters, x, what: str = "x") -> np.ndarray:
    """``x`` as a float array of the right length for ``p``, finite, or a clear error.

    Parameters
    ----------
    p : Parameters
        The parameter set.
    x : array_like
        The state [SI] (8 values in the motor mode, 6 in the test-bed mode, a system's own).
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
    """Flat vector of the system's constants for parameter set ``p``: the thesis's
    :data:`CONSTANT_NAMES` (derived values included), then each component parameter
    ``COMPONENT.KEY`` of ``p.circuit`` in circuit order [SI].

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
    base = [d[k] for k in CONSTANT_NAMES]
    if p.circuit is not None:
        vals = p.circuit.values()
        base += [vals[k] for k in system_of(p).component_constants]
    return np.array(base, dtype=float)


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
    """Constant inputs of a set: its FCV area, its pump speed, (test-bed) zero load pressure,
    then each component input at its default (the component parameter it names, else 0).

    Parameters
    ----------
    p : Parameters
        The parameter set.
    """
    legacy = np.array([p.A_o, p.omega_p, 0.0])
    if p.circuit is None:
        return legacy
    return system_of(p).default_inputs(legacy, constants(p))


def model_key(p: "Parameters | Any"):
    """The model key of a parameter set (``p.model_key``), or ``p`` itself when it is already a
    key (``"motor"``, ``"testbed"`` or a circuit's structure)."""
    return p.model_key if isinstance(p, Parameters) else p


def system_of(p) -> "System":
    """The :class:`~lspump.model.system.System` of a parameter set or model key."""
    return system_for(model_key(p))


def equations(x, u, cvec, ops, load_model: Any = "motor"):
    """Right-hand side and output signals of the model (Eqs. 4-22, with the optional lspump
    extensions of the module docstring; each is off when its parameter is 0): the equations of
    the components of the system ``load_model`` (:mod:`lspump.model.components`), assembled by
    :meth:`lspump.model.system.System.equations`.

    Parameters
    ----------
    x : sequence
        State (8 entries, Eq. 1; 6 in the test-bed mode; a system's own layout otherwise).
    u : sequence
        Inputs ``(A_o [m²], omega_p [rad/s], p_load [Pa], *component inputs)``.
    cvec : sequence
        Constants, ordered as the system's constant names (:func:`constants`).
    ops : namespace
        Math back end (``FLOAT``, ``NUMPY`` or CasADi).
    load_model : str or Structure
        The model key: ``"motor"``, ``"testbed"`` or a circuit's structure.

    Returns
    -------
    (list, dict)
        The state derivatives and the output signals of :data:`OUTPUT_NAMES` plus internal terms.
    """
    rates, out = system_for(load_model).equations(x, u, cvec, ops)
    ordered = {k: out[k] for k in OUTPUT_NAMES if k in out}
    ordered.update(out)
    return rates, ordered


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
    us = [U[:, i] for i in range(U.shape[1])]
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
    lm = params.model_key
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
        p_load=out["p_ls_port"],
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
    n_u = system_of(p).n_u
    if u.shape != (n_u,) or not np.all(np.isfinite(u)):
        names = ", ".join(system_of(p).input_names)
        raise LspumpError(
            f"inputs u must be {n_u} finite numbers ({names}; SI), got {u!r}",
            argument="u",
            valid=f"{n_u} finite numbers",
        )
    return x, u


@dataclass(frozen=True)
class CompiledModel:
    """CasADi functions of one model key: ``f(x,u,c)``, ``jac_x(x,u,c)``, ``jac_u(x,u,c)``."""

    load_model: Any
    n_x: int
    f: ca.Function
    jac_x: ca.Function
    jac_u: ca.Function
    x: ca.SX
    u: ca.SX
    c: ca.SX
    ode: ca.SX


@lru_cache(maxsize=32)
def compiled(load_model: Any = "motor") -> CompiledModel:
    """Build (once per model key: ``"motor"``, ``"testbed"`` or a circuit's structure) the CasADi
    model of the system's components with symbolic constants.

    The constants are symbolic parameters, so one build serves every parameter set: a sweep
    over thousands of designs never re-traces the model.
    """
    import casadi as ca

    sysm = system_for(load_model)
    n_x, n_u = sysm.n_x, sysm.n_u
    x = ca.SX.sym("x", n_x)
    u = ca.SX.sym("u", n_u)
    c = ca.SX.sym("c", len(sysm.constant_names))
    rates, _ = equations(
        [x[i] for i in range(n_x)],
        [u[i] for i in range(n_u)],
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
    return np.asarray(compiled(p.model_key).f(x, u, constants(p))).ravel()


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
    return np.asarray(compiled(p.model_key).jac_x(x, u, constants(p)))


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
    return np.asarray(compiled(p.model_key).jac_u(x, u, constants(p)))


def initial_state(p: Parameters) -> np.ndarray:
    """Default initial state of Ch. 4.1: all zero except x4 = x_null (and each component's own
    initial values).

    x6 = 0 is the full-stroke stop; with penalty stops the contact force is continuous there
    (zero at first touch), so starting at rest on the stop is well posed.

    Parameters
    ----------
    p : Parameters
        The parameter set (its system fixes the state's layout).
    """
    return system_of(p).initial_state(constants(p))
