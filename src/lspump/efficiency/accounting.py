"""Power and energy accounting of a simulation (lspump extension, Ch. 8 item 6).

Built on :func:`lspump.model.equations.flow_breakdown`: every flow, pressure and force of the
model at each sample, the very terms of the ODE. The accounted system is the pump with its
control (PDFCV, actuators, swash plate), the FCV and the three oil volumes; the load (motor
or test-bed load valve) is outside. Pressures are taken relative to the tank (p~ = p - P_tank),
where the pump draws its oil and every leakage and control flow returns.

Power [W] into the system (``input``)

* ``displacement``: shaft torque x speed from displacement and pressure, the ideal pump torque
  ``T = V_d (alpha / alpha_max) p~1`` (Eqs. 5, 7) times ``omega_p``, i.e. ``p~1 q_pump``;
* ``control_supply``: ``p~1 q_meter_supply``. The PDFCV feeds the control chamber from the
  discharge port, but Eq. 4 (as in the thesis) does not withdraw that flow from the discharge
  volume; a real pump displaces it too, so it is charged to the input at x1;
* ``swivel``: ``-(T_s / L) x7``, the work of the swivel torque (Eqs. 17-19, 21) on the swash
  plate, supplied through the rotating group.

Power out: ``p~3 q_motor`` into the motor (Eqs. 10, 22) or ``p~load q_fcv`` into the test-bed
load valve (Ch. 4.1).

Losses [W] (each >= 0)

* ``fcv_metering``: ``(x1 - x3) q_fcv``, throttling across the FCV at the margin (Eq. 6);
* ``pdfcv_supply_edge``: ``(x1 - x2) q_meter_supply`` (Eq. 9);
* ``pdfcv_tank_edge``: ``p~2 q_meter_tank``, control oil vented to tank (Eq. 9);
* ``ksva_leakage``: ``p~2 q_ksva``, the K_SVA circumferential leakage to tank (Eq. 9);
* ``pump_leakage_discharge``, ``pump_leakage_control``: ``p~1 q_leak_discharge``,
  ``p~2 q_leak_control`` (lspump's optional leakage paths; 0 unless switched on);
* ``spool_viscous``, ``actuator_viscous``: ``K_SV x5²``, ``K_AG x7²`` (Eqs. 12, 21);
* ``spool_stops``, ``actuator_stops``: dissipation in the penalty end stops (docs/model.md).

Model terms [W] (signed; positive removes energy). The thesis's equations do not conserve
energy exactly; the accounting keeps each such term separate so the balance can close and its
size is visible:

* ``piston_ports``: ``(x1 + p~1) q_bias_piston - P_tank q_control_piston``. Eq. 4 takes
  ``A_bias x7`` out of the discharge volume when the actuator destrokes (x7 > 0), while in
  Eq. 21 the bias piston is then pushed in against x1, doing work on the oil: the two see
  opposite volume changes, and ``2 x1 A_bias x7`` (P_tank = 0) is lost or made;
* ``spool_pilot``: ``-F_pressure_spool x5``: the pilot chambers' flows ``A_A x5`` are in no
  pressure equation, so the pressure work on the spool (Eq. 12) comes from outside;
* ``flow_force``: ``-F_flow_spool x5``: the static flow force (Eq. 13) is no potential force;
* ``transient_flow_force``: ``-F_transient_spool x5`` (lspump's optional transient flow force:
  the momentum of the oil in the valve chamber is not an energy store of the model);
* ``pressure_floor``: ``-p~ q_floor`` summed over the volumes: the make-up flow by which the
  pressure floor (docs/model.md) stops a pressure falling below tank.

Stored energy [J]: oil compression ``V p~² / (2 beta)`` in V_pd, V_c and V_L (Eq. 3 with
constant volume), kinetic energy of the spool and of the actuator/swash plate, the PDFCV and
bias springs (Eqs. 12, 21) and the end-stop springs.

Balance: ``E_in - E_out - sum(losses) - sum(model terms) - (E_stored(T) - E_stored(0))``,
relative to ``E_in``, with the powers integrated by the trapezoidal rule on the output grid
and the stored energy evaluated from the end states. Identically zero for the exact
trajectory (the power identity holds term by term, :func:`power_series` checks it against the
model's right-hand side); in practice it measures the integration and quadrature error. The
steps the output grid does not resolve (end-stop impacts: a ~70 µs penalty contact) are found
by their own residual and re-integrated on a finer grid (:func:`account`, ``refine``).

Systems built from components (``p.circuit``, issue 17): the pump's part is the same, term by
term; every other component enters through its power terms (``port_in + supplied = stored +
loss + useful``, :meth:`lspump.model.system.System.power`): valves, lines and sections inside
the account (their losses, stored energy and unbalanced terms), loads (:data:`LOAD_TYPES`)
outside with their ``port_in`` as the output, as the thesis's motor. The thesis's circuits
keep the account above unchanged (:func:`_system_power_series` for the rest).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Mapping, cast

import numpy as np

from .._check import boolean, choice
from ..errors import LspumpError, LspumpTypeError, LspumpWarning
from ..model import equations as model
from ..model.parameters import Parameters
from ..results import (
    TABLE_FIELDS_KEY,
    Result,
    decode_value,
    encode_value,
    from_saved_fields,
    require_series,
    saved_fields,
    table_fields,
)
from ..solve.simulation import SimulationResult

__all__ = [
    "breakdown_series",
    "power_series",
    "account",
    "build_account",
    "EnergyAccount",
    "INPUT_TERMS",
    "LOSS_TERMS",
    "MODEL_TERMS",
    "STORED_TERMS",
    "integrate",
    "term_label",
    "LOAD_TYPES",
]

INPUT_TERMS = ("displacement", "control_supply", "swivel")
LOSS_TERMS = (
    "fcv_metering",
    "pdfcv_supply_edge",
    "pdfcv_tank_edge",
    "ksva_leakage",
    "pump_leakage_discharge",
    "pump_leakage_control",
    "spool_viscous",
    "actuator_viscous",
    "spool_stops",
    "actuator_stops",
)
MODEL_TERMS = (
    "piston_ports",
    "spool_pilot",
    "flow_force",
    "transient_flow_force",
    "pressure_floor",
)
STORED_TERMS = (
    "oil_discharge",
    "oil_control",
    "oil_load",
    "kinetic_spool",
    "kinetic_actuator",
    "spring_spool",
    "spring_bias",
    "stop_spool",
    "stop_actuator",
)
#: What each term is, for docs, summaries and plots.
TERM_LABELS = {
    "displacement": "shaft: displacement x pressure (Eq. 5)",
    "control_supply": "control supply at x1 (Eq. 9, not drawn in Eq. 4)",
    "swivel": "swivel torque on the swash plate (Eqs. 17-19)",
    "fcv_metering": "FCV metering at the margin (Eq. 6)",
    "pdfcv_supply_edge": "PDFCV supply edge (Eq. 9)",
    "pdfcv_tank_edge": "PDFCV tank edge, control oil to tank (Eq. 9)",
    "ksva_leakage": "K_SVA leakage to tank (Eq. 9)",
    "pump_leakage_discharge": "pump leakage, discharge to case (lspump option)",
    "pump_leakage_control": "leakage, control chamber to case (lspump option)",
    "spool_viscous": "PDFCV viscous damping K_SV (Eq. 12)",
    "actuator_viscous": "actuator viscous damping K_AG (Eq. 21)",
    "spool_stops": "PDFCV end-stop impacts",
    "actuator_stops": "actuator end-stop impacts",
    "piston_ports": "bias-piston volume sign, Eq. 4 vs Eq. 21",
    "spool_pilot": "pilot pressure work on the PDFCV (Eq. 12)",
    "flow_force": "static flow-force work (Eq. 13)",
    "transient_flow_force": "transient flow-force work (lspump option)",
    "pressure_floor": "pressure-floor make-up flow",
    "oil_discharge": "oil compression in V_pd",
    "oil_control": "oil compression in V_c",
    "oil_load": "oil compression in V_L",
    "kinetic_spool": "PDFCV kinetic energy",
    "kinetic_actuator": "actuator/swash-plate kinetic energy",
    "spring_spool": "PDFCV spring",
    "spring_bias": "bias spring",
    "stop_spool": "PDFCV stop penetration",
    "stop_actuator": "actuator stop penetration",
    "network": "pump delivery less the components' port power (tank reference, defined nodes)",
}


def term_label(key: str) -> str:
    """What an accounting term is: :data:`TERM_LABELS`, or for a system's component terms
    (named after the component, ``NAME`` or ``NAME.supplied``) the component's name.

    Parameters
    ----------
    key : str
        A term of :func:`power_series` (``"fcv_metering"``, ``"ls_line"``, ...).
    """
    if key in TERM_LABELS:
        return TERM_LABELS[key]
    name, _, part = key.partition(".")
    return f"component {name}" + (f" ({part})" if part else "")


#: Self-check limit: the itemised flows and forces must rebuild the model's right-hand side
#: to this fraction of each equation's scale (else a term is missing: a warning).
CHECK_TOL = 1e-8
_CHECK_SAMPLES = 16
_CHECKED_UNITS = ("m^3/s", "Pa", "N", "N m", "m/s", "rad/s")


def _const(p: Parameters) -> dict[str, float]:
    return dict(zip(model.CONSTANT_NAMES, model.constants(p)))


def breakdown_series(p: Parameters, X: np.ndarray, U: np.ndarray) -> dict[str, np.ndarray]:
    """:func:`~lspump.model.equations.flow_breakdown` along a trajectory, vectorised:
    ``X`` (n, n_x) states and ``U`` (n, 3) inputs [SI] give ``{key: array (n,)}`` with the keys
    of :data:`~lspump.model.equations.FLOW_BREAKDOWN_KEYS`, plus ``rates`` (n, n_x), the
    model's right-hand side.

    Evaluated with the NumPy back end of :func:`~lspump.model.equations.equations` (the same
    text as the ODE) and checked against ``flow_breakdown`` itself at a few samples of the
    trajectory, so the two cannot differ silently.

    Parameters
    ----------
    p : Parameters
        The parameter set of the run.
    X : ndarray
        States, shape (n, n_x) [SI].
    U : ndarray
        Inputs, shape (n, 3): A_o [m²], omega_p [rad/s], p_load [Pa].
    """
    X = np.asarray(X, dtype=float)
    U = np.asarray(U, dtype=float)
    n = X.shape[0]
    cvec = list(model.constants(p))
    lm = p.model_key
    rates, out = model.equations(
        [X[:, i] for i in range(X.shape[1])], [U[:, i] for i in range(3)], cvec, model.NUMPY, lm
    )
    names = model.state_names(p)
    st = {k: X[:, i] for i, k in enumerate(names)}
    alias = {
        "q_pump": "pump_flow",
        "q_fcv": "fcv_flow",
        "q_pdfcv": "pdfcv_flow",
        "F_flow_spool": "flow_force",
        "T_swivel": "swivel_torque",
        "margin": "margin_pressure",
    }
    extra = {
        "p_discharge": st["x1"],
        "p_control": st["x2"],
        "p_load": st["x3"] if lm == "motor" else U[:, 2],
        "p_tank": p.P_tank,
        "v_spool": st["x5"],
        "v_actuator": st["x7"],
        "omega_motor": st.get("x8", 0.0),
        "omega_pump": U[:, 1],
    }
    res: dict[str, np.ndarray] = {}
    for k in model.FLOW_BREAKDOWN_KEYS:
        if k in out:
            v = out[k]
        elif k in alias:
            v = out[alias[k]]
        elif k in extra:
            v = extra[k]
        else:
            continue
        res[k] = np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
    res["rates"] = np.column_stack(
        [np.broadcast_to(np.asarray(r, dtype=float), (n,)) for r in rates]
    )
    # the contract: identical to flow_breakdown at the state (a few samples), for the keys of
    # the units the accounting uses (to rounding, relative to the largest value of the unit)
    for i in np.unique(np.linspace(0, n - 1, min(n, _CHECK_SAMPLES)).astype(int)):
        ref = {
            k: v
            for k, v in model.flow_breakdown(p, X[i], U[i]).items()
            if model.FLOW_BREAKDOWN_KEYS[k][0] in _CHECKED_UNITS
        }
        scale: dict[str, float] = {}  # per unit: the largest magnitude at this sample
        for k, v in ref.items():
            u = model.FLOW_BREAKDOWN_KEYS[k][0]
            scale[u] = max(scale.get(u, 0.0), abs(v))
        for k, v in ref.items():
            got = res.get(k)
            tol = 1e-12 * scale[model.FLOW_BREAKDOWN_KEYS[k][0]] + 1e-300
            if got is None or not abs(got[i] - v) <= tol:
                raise LspumpError(
                    f"energy accounting: the vectorised breakdown of {k!r} "
                    f"({None if got is None else got[i]!r}) differs from "
                    f"flow_breakdown ({v!r}) at sample {i}; lspump bug"
                )
    return res


def _stop_terms(pos, vel, force, lo, hi, k):
    """End-stop spring energy ½kδ² [J] and dissipation [W] of a penalty stop whose force on
    the body is ``force`` (positive pushes to larger ``pos``): dissipation = -force·vel -
    d(½kδ²)/dt, >= 0 for the stop law of docs/model.md (c v² while pushing, k δ |v| while
    separating faster than the spring relaxes)."""
    below = np.maximum(lo - pos, 0.0)
    above = np.maximum(pos - hi, 0.0)
    energy = 0.5 * k * (below**2 + above**2)
    denergy = k * (-below * vel + above * vel)
    return energy, -force * vel - denergy


def _rel(a, scale) -> float:
    """max |a| relative to max scale (a self-check's residual)."""
    return float(np.max(np.abs(a)) / max(float(np.max(scale)), 1e-300))


def _pump_force_checks(c: dict, rate: dict, F: Mapping, f_flow, z) -> dict[str, float]:
    """The spool's and the actuator's force balances (Eqs. 12, 21) rebuilt from the itemised
    forces ``F`` (``F_pressure_spool`` ...; ``f_flow`` the static flow force) against m dv/dt:
    the self-checks ``spool_forces`` and ``actuator_forces`` of every power series."""
    return {
        "spool_forces": _rel(
            c["m_spool"] * rate["x5"]
            - (
                F["F_pressure_spool"]
                - F["F_spring_spool"]
                - F["F_damping_spool"]
                + f_flow
                + F.get("F_transient_spool", z)
                + F["F_stop_spool"]
            ),
            np.abs(F["F_pressure_spool"]) + 1e-9,
        ),
        "actuator_forces": _rel(
            c["m_act"] * rate["x7"]
            - (
                F["F_control_piston"]
                - F["F_bias_piston"]
                - F["F_spring_actuator"]
                - F["F_damping_actuator"]
                - F["F_swivel"]
                + F["F_stop_actuator"]
            ),
            np.abs(F["F_bias_piston"]) + np.abs(F["F_control_piston"]) + 1e-9,
        ),
    }


def _pump_mechanical_stored(c: dict, x4, x5, x6, x7, e_ss, e_sa) -> dict[str, Any]:
    """The pump's mechanical stored energies [J]: spool and actuator kinetic, the two springs,
    the two penalty stops (``e_ss``, ``e_sa`` from :func:`_stop_terms`)."""
    return {
        "kinetic_spool": 0.5 * c["m_spool"] * x5**2,
        "kinetic_actuator": 0.5 * c["m_act"] * x7**2,
        "spring_spool": 0.5 * c["k_spool"] * (c["x_p"] + x4) ** 2,
        "spring_bias": 0.5 * c["k_1"] * (c["y_p"] + x6) ** 2,
        "stop_spool": e_ss,
        "stop_actuator": e_sa,
    }


def power_series(p: Parameters, X: np.ndarray, U: np.ndarray) -> dict[str, Any]:
    """Every power [W] and stored energy [J] of the accounting at each sample.

    Returns ``{"input": {term: W}, "output": W, "losses": {term: W}, "model": {term: W},
    "stored": {term: J}, "stored_rate": W (d/dt of the total stored energy from the model's
    right-hand side), "flows": {...} (m³/s), "load": {...}, "check": {...}}``. ``check`` holds
    the largest mismatch of each equation rebuilt from the itemised terms, relative to its
    scale (a missing term shows there), and ``identity``: the largest ``|dE/dt - (P_in -
    P_out - losses - model terms)|`` relative to the peak input power (rounding only).

    Parameters
    ----------
    p : Parameters
        The parameter set of the run.
    X : ndarray
        States, shape (n_t, n_x) [SI].
    U : ndarray
        Inputs, shape (n_t, n_u): A_o [m²], omega_p [rad/s], p_load [Pa], then a system's
        component inputs [SI] (``p.system.input_names``).

    Notes
    -----
    For a system (``p.circuit`` set, not one of the thesis's two circuits) the pump's part is
    accounted as above (its two volumes, spool and actuator) and every other component enters
    through its own power terms (:meth:`lspump.model.system.System.power`, docs/components.md power
    convention): :func:`_system_power_series`.
    """
    if not isinstance(p, Parameters):
        raise LspumpTypeError(f"power_series: expected lspump Parameters, got {type(p).__name__}")
    from .._check import array

    nx = len(model.state_names(p.model_key))
    X = array(X, "X", shape=(None, nx))  # an IndexError deep in the model before
    U = array(U, "U", shape=(X.shape[0], p.system.n_u))
    if not p.system.is_thesis:
        return _system_power_series(p, X, U)
    b = breakdown_series(p, X, U)
    c = _const(p)
    motor = p.load_model == "motor"
    PT = p.P_tank
    p1, p2, p3 = b["p_discharge"] - PT, b["p_control"] - PT, b["p_load"] - PT
    x4, x6 = X[:, model.state_names(p).index("x4")], X[:, model.state_names(p).index("x6")]
    x5, x7 = b["v_spool"], b["v_actuator"]
    f = b["rates"]
    names = model.state_names(p)
    rate = {k: f[:, i] for i, k in enumerate(names)}
    z = np.zeros_like(p1)

    inp = {
        "displacement": p1 * b["q_pump"],
        "control_supply": p1 * b["q_meter_supply"],
        "swivel": -b["F_swivel"] * x7,
    }
    q_out = b["q_motor"] if motor else b["q_fcv"]
    out = p3 * q_out
    e_ss, d_ss = _stop_terms(x4, x5, b["F_stop_spool"], c["x4_min"], c["x4_max"], c["k_ss"])
    e_sa, d_sa = _stop_terms(x6, x7, b["F_stop_actuator"], 0.0, c["y_max"], c["k_sa"])
    loss = {
        "fcv_metering": (b["p_discharge"] - b["p_load"]) * b["q_fcv"],
        "pdfcv_supply_edge": (b["p_discharge"] - b["p_control"]) * b["q_meter_supply"],
        "pdfcv_tank_edge": p2 * b["q_meter_tank"],
        "ksva_leakage": p2 * b["q_ksva"],
        "pump_leakage_discharge": p1 * b.get("q_leak_discharge", z),
        "pump_leakage_control": p2 * b.get("q_leak_control", z),
        "spool_viscous": b["F_damping_spool"] * x5,
        "actuator_viscous": b["F_damping_actuator"] * x7,
        "spool_stops": d_ss,
        "actuator_stops": d_sa,
    }
    # make-up flow of the pressure floor in each volume: V/beta dp/dt - net inflow [m^3/s]
    beta = c["beta"]
    q_floor = {
        "discharge": c["V_pd"] / beta * rate["x1"] - b["net_discharge"],
        "control": c["V_c"] / beta * rate["x2"] - b["net_control"],
    }
    if motor:
        q_floor["load"] = c["V_L"] / beta * rate["x3"] - b["net_load"]
    floor_power = (
        p1 * q_floor["discharge"]
        + p2 * q_floor["control"]
        + (p3 * q_floor["load"] if motor else 0.0)
    )
    mdl = {
        "piston_ports": (b["p_discharge"] + p1) * b["q_bias_piston"] - PT * b["q_control_piston"],
        "spool_pilot": -b["F_pressure_spool"] * x5,
        "flow_force": -b["F_flow_spool"] * x5,
        "transient_flow_force": -b.get("F_transient_spool", z) * x5,
        "pressure_floor": -floor_power,
    }
    stored = {
        "oil_discharge": c["V_pd"] * p1**2 / (2 * beta),
        "oil_control": c["V_c"] * p2**2 / (2 * beta),
        "oil_load": c["V_L"] * p3**2 / (2 * beta) if motor else z,
        **_pump_mechanical_stored(c, x4, x5, x6, x7, e_ss, e_sa),
    }
    # d/dt of the stored energy along the model's own right-hand side
    stored_rate = (
        c["V_pd"] / beta * p1 * rate["x1"]
        + c["V_c"] / beta * p2 * rate["x2"]
        + (c["V_L"] / beta * p3 * rate["x3"] if motor else 0.0)
        + c["m_spool"] * x5 * rate["x5"]
        + c["m_act"] * x7 * rate["x7"]
        + b["F_spring_spool"] * x5
        + b["F_spring_actuator"] * x7
        + c["k_ss"] * (np.maximum(x4 - c["x4_max"], 0.0) - np.maximum(c["x4_min"] - x4, 0.0)) * x5
        + c["k_sa"] * (np.maximum(x6 - c["y_max"], 0.0) - np.maximum(-x6, 0.0)) * x7
    )
    p_in = sum(inp.values())
    budget = p_in - out - sum(loss.values()) - sum(mdl.values())
    peak = max(float(np.max(np.abs(p_in))), 1e-300)

    # self-checks: the itemised terms rebuild each equation of the model
    flows_scale = (
        np.abs(b["q_pump"])
        + np.abs(b["q_fcv"])
        + np.abs(b["q_meter_supply"])
        + np.abs(b["q_ksva"])
        + 1e-12
    )
    check = {
        "discharge_flows": _rel(
            b["net_discharge"]
            - (b["q_pump"] - b["q_fcv"] - b["q_bias_piston"] - b.get("q_leak_discharge", z)),
            flows_scale,
        ),
        "control_flows": _rel(
            b["net_control"]
            - (
                b["q_meter_supply"]
                - b["q_meter_tank"]
                - b["q_ksva"]
                - b["q_control_piston"]
                - b.get("q_leak_control", z)
            ),
            flows_scale,
        ),
        **_pump_force_checks(c, rate, b, b["F_flow_spool"], z),
        "identity": float(np.max(np.abs(stored_rate - budget)) / peak),
    }
    if motor:
        check["load_flows"] = _rel(b["net_load"] - (b["q_fcv"] - b["q_motor"]), flows_scale)
    load = {"hydraulic_in": out}
    if motor:
        x8 = b["omega_motor"]
        load.update(
            viscous=b["T_damping_motor"] * x8,
            kinetic=0.5 * c["J_m"] * x8**2,
            port_return=PT * b["q_motor"],
        )
    flows = {
        "q_pump": b["q_pump"],
        "q_meter_supply": b["q_meter_supply"],
        "q_delivered": q_out,
        "q_fcv": b["q_fcv"],
        "q_to_tank": b["q_meter_tank"]
        + b["q_ksva"]
        + b.get("q_leak_discharge", z)
        + b.get("q_leak_control", z),
    }
    omega = b["omega_pump"]
    with np.errstate(divide="ignore", invalid="ignore"):
        torque = np.where(omega > 0, p_in / np.where(omega > 0, omega, 1.0), 0.0)
    return {
        "input": inp,
        "output": out,
        "losses": loss,
        "model": mdl,
        "stored": stored,
        "stored_rate": stored_rate,
        "flows": flows,
        "load": load,
        "check": check,
        "shaft_torque": torque,
        "pressures": {"x1": b["p_discharge"], "x3": b["p_load"]},
    }


#: Component types that are loads: the thesis's definition of the output (the hydraulic power
#: into the motor, Eqs. 10, 22, or into the test-bed load, Ch. 4.1) is their ``port_in``; their
#: own terms (friction, inertia, compressibility of the load volume) are outside the account,
#: in the ``load`` group, as the thesis's motor is.
#: The built-in consumer types (each declares ``Component.is_load``; the account asks that).
LOAD_TYPES = ("motor", "cylinder", "pressure")
_COMPONENT_TERMS = ("port_in", "supplied", "stored", "loss", "useful")


def _system_power_series(p: Parameters, X: np.ndarray, U: np.ndarray) -> dict[str, Any]:
    """:func:`power_series` of a system built from components (the power convention of docs/components.md).

    The pump (the thesis's A10VO, states ``x1 x2 x4 x5 x6 x7``) is accounted term by term as
    in the thesis's circuits (inputs, PDFCV and actuator losses, model terms, stored energy
    of its two volumes, spool and actuator; the PDFCV edges between x1, its working port X
    and the tank, Eq. 9), and what it delivers through its ports, relative to the tank,
    ``-p~1 q_ext(P) - p~2 q_ext(C) (+ p~X q_pdfcv when X is not C)``, goes to the other
    components. Each other component ``NAME`` gives ``port_in + supplied = stored + loss +
    useful`` (:meth:`lspump.model.system.System.power`):

    * inside the account (valves, lines, hoses, sections): ``supplied`` is an input
      (``NAME.supplied``), ``loss`` a loss (``NAME``), ``useful`` output, ``stored`` a stored
      rate (integrated: ``stored_rates``), and ``port_in + supplied - stored - loss - useful``
      a model term (``NAME.unbalanced``: the pressure floor of its volumes, zero elsewhere);
    * a load (:data:`LOAD_TYPES`): its ``port_in`` is output (the thesis's ``p~3 q_motor``
      less nothing: the load volume's compression is the load's), its other terms go to the
      ``load`` group.

    The model term ``network`` is the pump's delivery less the other components' ``port_in``
    (zero when the tank is at 0 Pa and every defined node conserves flow).

    Parameters
    ----------
    p : Parameters
        A parameter set with a circuit.
    X : ndarray
        States, shape (n_t, n_x) in ``p.system.state_names`` order [SI].
    U : ndarray
        Inputs, shape (n_t, n_u) in ``p.system.input_names`` order [SI].
    """
    sysm = p.system
    pumps = sysm.components_of("pump")
    if len(pumps) != 1:
        raise LspumpError(
            f"energy accounting: the system has {len(pumps)} pumps; the account needs exactly "
            "one (the A10VO pump, type 'pump')"
        )
    pump = pumps[0]
    n = X.shape[0]
    cvec = list(model.constants(p))
    xs = [X[:, i] for i in range(X.shape[1])]
    us = [U[:, i] for i in range(U.shape[1])]
    rates, out = model.equations(xs, us, cvec, model.NUMPY, p.model_key)
    pw = sysm.power(xs, us, cvec, model.NUMPY)

    def arr(v):
        return np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()

    o = {k: arr(v) for k, v in out.items()}
    f = np.column_stack([arr(r) for r in rates])
    rate = {k: f[:, i] for i, k in enumerate(sysm.state_names)}
    st = {k: X[:, i] for i, k in enumerate(sysm.state_names)}
    c = dict(zip(sysm.constant_names, cvec))
    PT = float(c["P_tank"])
    beta = c["beta"]
    z = np.zeros(n)
    x1, x2, x4, x5, x6, x7 = (st[k] for k in ("x1", "x2", "x4", "x5", "x6", "x7"))
    p1, p2 = x1 - PT, x2 - PT
    own_x = pump.ports["X"] == pump.ports["C"]
    if own_x:
        pX = x2
    else:
        sx = sysm.node_state(pump.ports["X"])
        if sx is None:
            raise LspumpError(
                f"energy accounting: the pump's port X (node {pump.ports['X']!r}) is no volume "
                "of the system; the account needs its pressure as a state"
            )
        pX = st[sx]
    pXt = pX - PT
    q_pump, q_ms, q_mt, q_ks = o["pump_flow"], o["q_meter_supply"], o["q_meter_tank"], o["q_ksva"]
    q_pdfcv = o["pdfcv_flow"]
    q_ld, q_lc = o.get("q_leak_discharge", z), o.get("q_leak_control", z)
    # the flows the other components put into the pump's volumes (Eqs. 4, 8 solved for them)
    ext_p = o["net_discharge"] - q_pump + o["q_bias_piston"] + q_ld
    ext_c = o["net_control"] + o["q_control_piston"] + q_lc - (q_pdfcv if own_x else 0.0)
    delivered = -p1 * ext_p - p2 * ext_c + (0.0 if own_x else pXt * q_pdfcv)
    # option spool_displacement: the spool's ends sweep A_A x5 out of the discharge volume (the
    # pump's own term of net_discharge, not another component's) and into the LS port's node
    # (delivered there); the pressure force's work is then these two flows' power
    q_sw = c["A_A"] * x5 if pump.opt["spool_displacement"] else z
    ext_p = ext_p + q_sw
    p_ls = o["p_ls_port"] - PT
    delivered = delivered - p1 * q_sw + p_ls * q_sw

    inp = {
        "displacement": p1 * q_pump,
        "control_supply": p1 * q_ms,
        "swivel": -o["F_swivel"] * x7,
    }
    e_ss, d_ss = _stop_terms(x4, x5, o["F_stop_spool"], c["x4_min"], c["x4_max"], c["k_ss"])
    e_sa, d_sa = _stop_terms(x6, x7, o["F_stop_actuator"], 0.0, c["y_max"], c["k_sa"])
    loss = {
        "pdfcv_supply_edge": (x1 - pX) * q_ms,
        "pdfcv_tank_edge": pXt * q_mt,
        "ksva_leakage": pXt * q_ks,
        "pump_leakage_discharge": p1 * q_ld,
        "pump_leakage_control": p2 * q_lc,
        "spool_viscous": o["F_damping_spool"] * x5,
        "actuator_viscous": o["F_damping_actuator"] * x7,
        "spool_stops": d_ss,
        "actuator_stops": d_sa,
    }
    q_floor_d = c["V_pd"] / beta * rate["x1"] - o["net_discharge"]
    q_floor_c = c["V_c"] / beta * rate["x2"] - o["net_control"]
    mdl = {
        "piston_ports": (x1 + p1) * o["q_bias_piston"] - PT * o["q_control_piston"],
        "spool_pilot": -o["F_pressure_spool"] * x5 + (p1 - p_ls) * q_sw,
        "flow_force": -o["flow_force"] * x5,
        "transient_flow_force": -o.get("F_transient_spool", z) * x5,
        "pressure_floor": -(p1 * q_floor_d + p2 * q_floor_c),
    }
    stored = {
        "oil_discharge": c["V_pd"] * p1**2 / (2 * beta),
        "oil_control": c["V_c"] * p2**2 / (2 * beta),
        **_pump_mechanical_stored(c, x4, x5, x6, x7, e_ss, e_sa),
    }
    pump_rate = (
        c["V_pd"] / beta * p1 * rate["x1"]
        + c["V_c"] / beta * p2 * rate["x2"]
        + c["m_spool"] * x5 * rate["x5"]
        + c["m_act"] * x7 * rate["x7"]
        + o["F_spring_spool"] * x5
        + o["F_spring_actuator"] * x7
        + c["k_ss"] * (np.maximum(x4 - c["x4_max"], 0.0) - np.maximum(c["x4_min"] - x4, 0.0)) * x5
        + c["k_sa"] * (np.maximum(x6 - c["y_max"], 0.0) - np.maximum(-x6, 0.0)) * x7
    )
    pump_budget = sum(inp.values()) - sum(loss.values()) - sum(mdl.values()) - delivered
    peak = max(float(np.max(np.abs(sum(inp.values())))), 1e-300)

    comps: dict[str, np.ndarray] = {}
    stored_rates: dict[str, np.ndarray] = {}
    load: dict[str, np.ndarray] = {}
    output = np.zeros(n)
    port_total = np.zeros(n)
    for comp in sysm.components:
        if comp is pump:
            continue
        terms = {k: arr(pw[comp.name].get(k, 0.0)) for k in _COMPONENT_TERMS}
        for k, v in terms.items():
            comps[f"{comp.name}.{k}"] = v
        imbalance = (
            terms["port_in"] + terms["supplied"] - terms["stored"] - terms["loss"] - terms["useful"]
        )
        port_total = port_total + terms["port_in"]
        if comp.is_load:
            output = output + terms["port_in"]
            for k in ("supplied", "stored", "loss", "useful"):
                load[f"{comp.name}.{k}"] = terms[k]
            load[f"{comp.name}.unbalanced"] = imbalance
        else:
            if np.any(terms["supplied"] != 0):
                inp[f"{comp.name}.supplied"] = terms["supplied"]
            loss[comp.name] = terms["loss"]
            mdl[f"{comp.name}.unbalanced"] = imbalance
            stored_rates[comp.name] = terms["stored"]
            output = output + terms["useful"]
    mdl["network"] = delivered - port_total

    check = {
        **_pump_force_checks(c, rate, o, o["flow_force"], z),
        "pdfcv_flows": _rel(q_pdfcv - (q_ms - q_mt - q_ks), np.abs(q_ms) + np.abs(q_ks) + 1e-12),
        "identity": float(np.max(np.abs(pump_rate - pump_budget)) / peak),
    }
    flows = {
        "q_pump": q_pump,
        "q_meter_supply": q_ms,
        "q_delivered": -ext_p,
        "q_to_tank": q_mt + q_ks + q_ld + q_lc,
    }
    omega = U[:, sysm.input_names.index("omega_p")]
    p_pump = inp["displacement"] + inp["control_supply"] + inp["swivel"]
    with np.errstate(divide="ignore", invalid="ignore"):
        torque = np.where(omega > 0, p_pump / np.where(omega > 0, omega, 1.0), 0.0)
    return {
        "input": inp,
        "output": output,
        "losses": loss,
        "model": mdl,
        "stored": stored,
        "stored_rates": stored_rates,
        "stored_rate": pump_rate,
        "flows": flows,
        "load": load,
        "components": comps,
        "check": check,
        "shaft_torque": torque,
        "pressures": {"x1": x1, "LS": o["p_ls_port"]},
    }


def integrate(t: np.ndarray, y: np.ndarray, method: str = "trapezoid") -> float:
    """∫ y dt over the grid ``t``: ``"trapezoid"`` or ``"simpson"`` (composite, SciPy).

    Parameters
    ----------
    t : ndarray
        The grid [s], increasing.
    y : ndarray
        The integrand on the grid [any unit].
    method : {"trapezoid", "simpson"}
        The composite rule.
    """
    if choice(method, "method", ("trapezoid", "simpson")) == "trapezoid":
        return float(np.trapezoid(y, t))
    from scipy.integrate import simpson

    return float(simpson(y, x=t))


#: The integrated (power or flow) series of :func:`power_series`: (group, key) pairs.
def _integrands(P: dict) -> dict[tuple[str, str], np.ndarray]:
    out = {("input", k): v for k, v in P["input"].items()}
    out[("output", "output")] = P["output"]
    out.update({("losses", k): v for k, v in P["losses"].items()})
    out.update({("model", k): v for k, v in P["model"].items()})
    out.update({("flows", k): v for k, v in P["flows"].items()})
    out.update({("load", k): v for k, v in P["load"].items() if k != "kinetic"})
    out.update({("stored_rates", k): v for k, v in P.get("stored_rates", {}).items()})
    out.update({("components", k): v for k, v in P.get("components", {}).items()})
    out[("stored_rate", "stored_rate")] = P["stored_rate"]
    return out


def _step_integrals(t: np.ndarray, P: dict) -> dict[tuple[str, str], np.ndarray]:
    """∫ over each output step (trapezoid) of every integrand: arrays of length n - 1."""
    h = np.diff(t)
    return {k: 0.5 * h * (v[1:] + v[:-1]) for k, v in _integrands(P).items()}


def _step_residuals(t: np.ndarray, P: dict, steps: dict) -> np.ndarray:
    """Balance residual of each step [J]: the integrated powers less the change of stored
    energy between its end states (by the power identity, the rate's quadrature error)."""
    E = sum(P["stored"].values())
    return steps[("stored_rate", "stored_rate")] - np.diff(E)


#: Refinement defaults: the steps whose residual exceeds this fraction of the input energy are
#: re-integrated (largest first, at most this many) on a grid this much finer.
REFINE_FACTOR = 100
REFINE_MAX_STEPS = 200
REFINE_TOL = 1e-9


def _solver_of(info: dict):
    from ..solve.solver import Solver

    keys = ("rtol", "atol", "max_steps", "stald", "max_order")
    kw = {k: info[k] for k in keys if k in info}
    integ = info.get("integrator", "auto")
    return Solver(integrator=integ if integ in ("native", "casadi", "reference") else "auto", **kw)


def _refine(
    sim: SimulationResult, P: dict, steps: dict, *, factor: int, max_steps: int, tol: float
) -> list[int]:
    """Re-integrate the output steps that carry the balance residual (end-stop impacts and
    other events the output grid does not resolve) on a grid ``factor`` times finer: each
    step is simulated again from its start state with the inputs interpolated linearly across
    it, exactly as the CVODES paths see them, and its integrals replaced. Returns the refined
    step indices: every step whose residual exceeds ``tol`` of the input energy, largest
    first, at most ``max_steps``. (Spread-out quadrature errors of smooth stretches are far
    smaller per step and largely cancel; they are left alone.)"""
    from ..model.inputs import Inputs, Signal
    from ..solve.simulation import simulate

    r = np.abs(_step_residuals(sim.t, P, steps))
    e_in = abs(sum(float(np.sum(steps[("input", k)])) for k in INPUT_TERMS))
    order = np.argsort(r)[::-1]
    solver = _solver_of(sim.solver)
    done: list[int] = []
    for k in order[:max_steps]:
        if not r[k] > tol * e_in:
            break
        h = float(sim.t[k + 1] - sim.t[k])
        sig = [
            Signal(np.array([0.0, h]), sim.u[k : k + 2, i], n)
            for i, n in enumerate(sim.params.system.input_names)
        ]
        inputs = Inputs(sig[0], sig[1], sig[2], extra=tuple((s.name, s) for s in sig[3:]))
        sub = simulate(
            sim.params, t_end=h, x0=sim.x[k], inputs=inputs, dt_save=h / factor, solver=solver
        )
        fine = _step_integrals(sub.t, power_series(sim.params, sub.x, sub.u))
        for key, v in fine.items():
            steps[key][k] = float(np.sum(v))
        done.append(int(k))
    return sorted(done)


#: the groups of :func:`power_series` held by :meth:`EnergyAccount.to_frame`
_FRAME_POWERS = ("input", "output", "losses", "model", "flows", "shaft_torque")


@dataclass
class EnergyAccount(Result):
    """Power and energy accounting of one simulation (see the module docstring).

    Attributes
    ----------
    t : ndarray
        Time [s].
    powers : dict
        :func:`power_series` of the trajectory.
    phases : list of (name, t0, t1)
        Intervals reported one by one (default the whole run).
    """

    t: np.ndarray
    powers: dict
    params: Parameters
    parameter_set: str = ""
    phases: list = field(default_factory=list)
    solver: dict = field(default_factory=dict)
    title: str = ""
    steps: dict | None = field(default=None, repr=False)
    refined_steps: list = field(default_factory=list)
    _totals: dict | None = field(default=None, repr=False)

    def __post_init__(self):
        if self.steps is None:
            self.steps = _step_integrals(self.t, self.powers)

    # ------------------------------------------------------------------ numbers
    def _energy(self, key: tuple[str, str], t0=None, t1=None) -> float:
        """∫ over [t0, t1] of the integrand ``key`` [J or m³]: the sum of its step integrals
        (trapezoid, or re-integrated steps), linear within a step for ends off the grid."""
        steps = cast(dict, self.steps)  # set by __post_init__
        cum = np.concatenate([[0.0], np.cumsum(steps[key])])
        a = self.t[0] if t0 is None else t0
        e = self.t[-1] if t1 is None else t1
        return float(np.interp(e, self.t, cum) - np.interp(a, self.t, cum))

    def _stored_at(self, tt) -> dict[str, float]:
        return {k: float(np.interp(tt, self.t, v)) for k, v in self.powers["stored"].items()}

    def energies(self, t0: float | None = None, t1: float | None = None) -> dict[str, Any]:
        """Energies [J] over ``[t0, t1]`` (default the whole run): ``input`` and ``losses``
        and ``model`` per term, ``output``, ``stored_change`` per term, ``residual``.

        Parameters
        ----------
        t0, t1 : float, optional
            The interval integrated over [s], inside the run; default its start and end.
        """
        P = self.powers
        a = self.t[0] if t0 is None else t0
        e = self.t[-1] if t1 is None else t1
        inp = {k: self._energy(("input", k), a, e) for k in P["input"]}
        loss = {k: self._energy(("losses", k), a, e) for k in P["losses"]}
        mdl = {k: self._energy(("model", k), a, e) for k in P["model"]}
        out = self._energy(("output", "output"), a, e)
        s0, s1 = self._stored_at(a), self._stored_at(e)
        dst = {k: s1[k] - s0[k] for k in s0}
        # a system's components give their stored energy as a rate: integrated
        dst.update({k: self._energy(("stored_rates", k), a, e) for k in P.get("stored_rates", {})})
        e_in = sum(inp.values())
        resid = e_in - out - sum(loss.values()) - sum(mdl.values()) - sum(dst.values())
        return {
            "input": inp,
            "energy_in": e_in,
            "output": out,
            "losses": loss,
            "model": mdl,
            "stored_change": dst,
            "residual": resid,
        }

    @property
    def totals(self) -> dict[str, Any]:
        """:meth:`energies` of the whole run, cached."""
        if self._totals is None:
            self._totals = self.energies()
        return self._totals

    @property
    def energy_in(self) -> float:
        """Energy into the system [J] (shaft work, control supply, swivel work)."""
        return self.totals["energy_in"]

    @property
    def energy_out(self) -> float:
        """Hydraulic energy delivered to the load [J]."""
        return self.totals["output"]

    @property
    def efficiency(self) -> float:
        """Overall efficiency E_out / E_in [-]."""
        return self.energy_out / self.energy_in if self.energy_in > 0 else float("nan")

    @property
    def balance_error(self) -> float:
        """Residual of the energy balance relative to the input energy [-]."""
        return self.totals["residual"] / max(abs(self.energy_in), 1e-300)

    @property
    def volumetric_efficiency(self) -> float:
        """Delivered volume / displaced volume (pump displacement plus the control supply)."""
        disp = self._energy(("flows", "q_pump")) + self._energy(("flows", "q_meter_supply"))
        return self._energy(("flows", "q_delivered")) / disp if disp > 0 else float("nan")

    def quadrature_check(self) -> dict[str, float]:
        """The input and output energies by the trapezoidal and by Simpson's rule on the output
        grid (no re-integrated steps), and their largest relative difference (a check of the
        grid's resolution)."""
        P = self.powers
        p_in = sum(P["input"].values())
        r = {
            "energy_in_trapezoid_j": integrate(self.t, p_in),
            "energy_in_simpson_j": integrate(self.t, p_in, "simpson"),
            "energy_out_trapezoid_j": integrate(self.t, P["output"]),
            "energy_out_simpson_j": integrate(self.t, P["output"], "simpson"),
        }
        r["relative_difference"] = max(
            abs(r["energy_in_trapezoid_j"] - r["energy_in_simpson_j"]),
            abs(r["energy_out_trapezoid_j"] - r["energy_out_simpson_j"]),
        ) / max(abs(r["energy_in_trapezoid_j"]), 1e-300)
        return r

    def worst_step(self) -> dict[str, float]:
        """The output step that contributes most to the balance residual: its start time [s]
        and residual [J] (the powers integrated over the step less the change of stored
        energy). Stiff events the grid does not resolve (end-stop impacts) show here; a finer
        output step reduces them."""
        r = _step_residuals(self.t, self.powers, cast(dict, self.steps))  # set by __post_init__
        k = int(np.argmax(np.abs(r)))
        return {"t_s": float(self.t[k]), "residual_j": float(r[k])}

    def phase_table(self) -> list[dict[str, Any]]:
        rows = []
        for name, a, e in self.phases:
            en = self.energies(a, e)
            ein = en["energy_in"]
            rows.append(
                {
                    "name": name,
                    "t0_s": a,
                    "t1_s": e,
                    "energy_in_j": ein,
                    "energy_out_j": en["output"],
                    "efficiency": en["output"] / ein if ein > 0 else None,
                    "losses_j": en["losses"],
                    "model_terms_j": en["model"],
                    "stored_change_j": sum(en["stored_change"].values()),
                    "mean_input_power_w": ein / (e - a),
                }
            )
        return rows

    def warn_if_inconsistent(self) -> None:
        """A :class:`~lspump.errors.LspumpWarning` if the itemised terms do not rebuild the
        model's equations (a term of a new model option the accounting does not know)."""
        bad = {k: v for k, v in self.powers["check"].items() if not v <= CHECK_TOL}
        if bad:
            warnings.warn(
                "energy accounting: the itemised flows and forces do not rebuild the "
                f"model's equations ({', '.join(f'{k} {v:.2g}' for k, v in bad.items())}"
                "): the model has a term the accounting does not know; the balance "
                "error shows its size",
                LspumpWarning,
                stacklevel=2,
            )

    # ------------------------------------------------------------------ protocol
    def to_dict(self, series: bool = True) -> dict[str, Any]:
        """The ``lspump efficiency --json`` document: energies, losses, balance, phases; with
        ``series`` also the account itself (``fields``: time, power series, parameters, the
        refined steps' integrals) from which :meth:`from_dict` rebuilds it. ``series=False``:
        the report alone (the CLI's ``--json`` and ``--summary``; the series are the ``--out``
        table's).

        Parameters
        ----------
        series : bool
            Include the account's time series (what :meth:`from_dict` needs).
        """
        d = self._report()
        if series:
            d.update(saved_fields(self, skip=("steps",)))
            d["refined_step_integrals"] = self._refined_integrals()
        return d

    def _refined_integrals(self) -> Any:
        """``{integrand key: integrals of the refined steps}`` (the other steps' integrals are
        the trapezoid rule of the series, rebuilt by ``__post_init__``)."""
        idx = np.asarray(self.refined_steps, dtype=int)
        return encode_value({k: np.asarray(v)[idx] for k, v in cast(dict, self.steps).items()})

    def _restore_refined(self, doc: dict[str, Any]) -> None:
        idx = np.asarray(self.refined_steps, dtype=int)
        if idx.size:
            for k, v in decode_value(doc["refined_step_integrals"]).items():
                cast(dict, self.steps)[k][idx] = v

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "EnergyAccount":
        """The account from its :meth:`to_dict` document (one written with ``series=True``)."""
        require_series(
            d,
            f"a {cls.__name__} report (lspump efficiency --json or --summary)",
            "write the series with --out FILE.parquet to load it back",
        )
        acc = from_saved_fields(cls, d)
        acc._restore_refined(d)
        return acc

    #: the power-series groups of :meth:`to_frame` and their column prefixes
    _FRAME_GROUPS = (
        ("input", "in_", " [W]"),
        ("losses", "loss_", " [W]"),
        ("model", "model_", " [W]"),
    )

    def table_document(self) -> dict[str, Any]:
        """The Parquet table's document: the report, and the fields the table (power series of
        :meth:`to_frame`) does not hold; a :class:`CycleEfficiency`'s trajectory ``sim`` is not
        kept (the table is the account's)."""
        d = self.to_dict(series=False)
        rest = {k: v for k, v in self.powers.items() if k not in _FRAME_POWERS}
        fields = saved_fields(self, skip=("t", "powers", "steps", "sim"))["fields"]
        d[TABLE_FIELDS_KEY] = {**fields, "powers_rest": encode_value(rest)}
        d["powers_order"] = list(self.powers)
        d["refined_step_integrals"] = self._refined_integrals()
        return d

    @classmethod
    def from_frame(cls, frame, doc: dict[str, Any]) -> "EnergyAccount":
        """The account from its :meth:`to_frame` table and :meth:`table_document`."""
        if "fields" in doc:
            return cls.from_dict(doc)
        fields = table_fields(doc)
        powers: dict[str, Any] = {}
        cols = list(frame.columns)
        for group, prefix, unit in cls._FRAME_GROUPS:
            powers[group] = {
                c[len(prefix) : -len(unit)]: frame[c].to_numpy(float)
                for c in cols
                if c.startswith(prefix) and c.endswith(unit)
            }
        powers["output"] = frame["out [W]"].to_numpy(float)
        powers["shaft_torque"] = frame["shaft_torque [N m]"].to_numpy(float)
        powers["flows"] = {
            c[: -len(" [m^3/s]")]: frame[c].to_numpy(float) for c in cols if c.endswith(" [m^3/s]")
        }
        powers.update(fields.pop("powers_rest"))
        powers = {k: powers[k] for k in doc.get("powers_order", list(powers))}
        acc = cls(t=frame["t [s]"].to_numpy(float), powers=powers, **fields)
        acc._restore_refined(doc)
        return acc

    def _report(self) -> dict[str, Any]:
        T = self.totals
        P = self.powers
        p_in = sum(P["input"].values())
        dur = float(self.t[-1] - self.t[0])
        d = {
            "parameter_set": self.parameter_set,
            "load_model": self.params.load_model,
            "duration_s": dur,
            "energy_in_j": T["energy_in"],
            "energy_out_j": T["output"],
            "efficiency": self.efficiency,
            "volumetric_efficiency": self.volumetric_efficiency,
            "losses_j": T["losses"],
            "total_losses_j": sum(T["losses"].values()),
            "input_j": T["input"],
            "model_terms_j": T["model"],
            "stored_change_j": T["stored_change"],
            "balance_residual_j": T["residual"],
            "balance_error": self.balance_error,
            "balance_worst_step": self.worst_step(),
            "mean_input_power_w": T["energy_in"] / dur if dur > 0 else None,
            "mean_output_power_w": T["output"] / dur if dur > 0 else None,
            "peak_input_power_w": float(np.max(p_in)),
            "peak_output_power_w": float(np.max(P["output"])),
            "peak_shaft_torque_nm": float(np.max(np.abs(P["shaft_torque"]))),
            "volumes_m3": {
                "displaced": self._energy(("flows", "q_pump")),
                "control_supply": self._energy(("flows", "q_meter_supply")),
                "delivered": self._energy(("flows", "q_delivered")),
                "to_tank": self._energy(("flows", "q_to_tank")),
            },
            "refined_steps": len(self.refined_steps),
            "phases": self.phase_table(),
            "quadrature": self.quadrature_check(),
            "consistency": dict(P["check"]),
            "solver": dict(self.solver),
            "notes": self.notes(),
        }
        if self.params.load_model == "motor":
            L = P["load"]
            d["load"] = {
                "hydraulic_in_j": T["output"],
                "viscous_work_j": self._energy(("load", "viscous")),
                "kinetic_change_j": float(L["kinetic"][-1] - L["kinetic"][0]),
                "port_return_j": self._energy(("load", "port_return")),
            }
        if "components" in P:  # a system: every component's energies [J]
            comps: dict[str, dict[str, float]] = {}
            for key in P["components"]:
                name, _, term = key.rpartition(".")
                comps.setdefault(name, {})[f"{term}_j"] = self._energy(("components", key))
            d["components"] = comps
        return d

    def notes(self) -> list[str]:
        """Cautions on reading the totals: a cycle that does not end in its start state
        (stored energy changed by more than 1 % of the input) has an efficiency that counts
        that energy as output or loss, and can exceed 1."""
        T = self.totals
        ein = T["energy_in"]
        stored = sum(T["stored_change"].values())
        out = []
        if ein and abs(stored) > 0.01 * abs(ein):
            out.append(
                f"the cycle does not end in its start state: the stored energy (fluid "
                f"compression, kinetic) changed by {stored:.4g} J = {100 * stored / ein:.3g} % "
                "of the input, so the efficiency is not that of a closed cycle"
                + (" (here above 1)" if self.efficiency > 1 else "")
                + "; run a cycle that returns to its start, or a longer one"
            )
        return out

    def summary(self) -> str:
        T = self.totals
        ein = T["energy_in"]

        def line(label, v):
            share = f"{100 * v / ein:7.3f} %" if ein else ""
            return f"  {label:48s} {v:14.2f} J {share}"

        lines = [
            f"energy accounting{' of ' + self.title if self.title else ''} "
            f"({self.parameter_set or 'parameters'}, {self.t[-1] - self.t[0]:g} s)",
            line("energy in", ein),
        ]
        lines += [line("  " + term_label(k), v) for k, v in T["input"].items()]
        lines.append(line("energy out (hydraulic, to the load)", T["output"]))
        lines.append(line("losses", sum(T["losses"].values())))
        lines += [line("  " + term_label(k), v) for k, v in T["losses"].items() if v != 0.0]
        lines.append(line("model terms", sum(T["model"].values())))
        lines += [line("  " + term_label(k), v) for k, v in T["model"].items()]
        lines.append(line("change of stored energy", sum(T["stored_change"].values())))
        lines.append(
            f"  efficiency {self.efficiency:.4f}, volumetric efficiency "
            f"{self.volumetric_efficiency:.4f}, balance error {self.balance_error:.2e}"
        )
        if len(self.phases) > 1:
            lines.append("  phases:")
            for r in self.phase_table():
                eff = "-" if r["efficiency"] is None else f"{r['efficiency']:.4f}"
                lines.append(
                    f"    {r['name']:12s} {r['t0_s']:7.3f}-{r['t1_s']:7.3f} s  in "
                    f"{r['energy_in_j']:11.1f} J  out {r['energy_out_j']:11.1f} J  "
                    f"efficiency {eff}"
                )
        lines += [f"  note: {n}" for n in self.notes()]
        return "\n".join(lines)

    def to_frame(self):
        """Power time series [W] (and shaft torque, flows), columns named with units."""
        import pandas as pd

        P = self.powers
        cols: dict[str, Any] = {"t [s]": self.t}
        for k, v in P["input"].items():
            cols[f"in_{k} [W]"] = v
        cols["out [W]"] = P["output"]
        for k, v in P["losses"].items():
            cols[f"loss_{k} [W]"] = v
        for k, v in P["model"].items():
            cols[f"model_{k} [W]"] = v
        cols["stored [J]"] = sum(P["stored"].values())
        cols["shaft_torque [N m]"] = P["shaft_torque"]
        for k, v in P["flows"].items():
            cols[f"{k} [m^3/s]"] = v
        return pd.DataFrame(cols)

    def plot(self, directory=None) -> dict:
        """``{"power", "losses", "energy"}`` figures (and ``"phases"`` with several phases);
        with ``directory`` also written there as PNG.

        Parameters
        ----------
        directory : str or path-like, optional
            A folder the figures are also written to (PNG).
        """
        from ..plotting.efficiency import plot_efficiency

        figs = plot_efficiency(self)
        if directory is not None:
            from ..plotting.common import save_figures

            save_figures(figs, directory)
        return figs


def account(
    sim: SimulationResult, *, phases=None, title: str = "", refine: bool = True
) -> EnergyAccount:
    """Power and energy accounting of a simulation (module docstring).

    Parameters
    ----------
    sim : SimulationResult
        A run of :func:`lspump.simulate` (any inputs, any start).
    phases : sequence of (name, t0 [s], t1 [s]), optional
        Intervals to report one by one; default the whole run.
    title : str
        Name shown in summaries and figures.
    refine : bool
        Re-integrate the output steps that carry the balance residual on a grid
        :data:`REFINE_FACTOR` times finer (at most :data:`REFINE_MAX_STEPS` steps; with the
        simulation's solver): end-stop impacts last ~70 µs, less than an output step, and
        their energy is otherwise integrated with a first-order error.

    Notes
    -----
    The result's ``consistency`` entries say how well the itemised terms rebuild the model's
    equations; a mismatch above :data:`CHECK_TOL` (a term of a new model option the accounting
    does not know) raises a :class:`~lspump.errors.LspumpWarning`.
    """
    return build_account(sim, phases=phases, title=title, refine=refine)


def build_account(
    sim: SimulationResult,
    /,
    *,
    phases=None,
    title: str = "",
    refine: bool = True,
    cls=EnergyAccount,
    **extra,
) -> EnergyAccount:
    """:func:`account` returning an instance of ``cls`` (a subclass of EnergyAccount) with the
    extra fields ``extra``.

    Parameters
    ----------
    sim : SimulationResult
        The run accounted for (at least 3 samples).
    phases : sequence of (str, float, float), optional
        ``(name, t0 [s], t1 [s])`` intervals inside the run; default the whole run.
    title : str
        Name shown in summaries and figures.
    refine : bool
        Re-integrate the steps that carry the balance residual on a finer grid.
    cls : type
        The result class (:class:`EnergyAccount` or a subclass).
    **extra
        Extra fields of ``cls``.
    """
    if not isinstance(sim, SimulationResult):
        raise LspumpTypeError(
            f"account: expected a SimulationResult (lspump.simulate(...)), got {type(sim).__name__}"
        )
    if sim.t.size < 3:
        raise LspumpError("account: the simulation has fewer than 3 samples")
    refine = boolean(refine, "refine")
    ph = []
    for item in phases or [("run", float(sim.t[0]), float(sim.t[-1]))]:
        try:
            name, a, e = item
            a, e = float(a), float(e)
        except (TypeError, ValueError):
            raise LspumpTypeError(f"account: a phase is (name, t0, t1), got {item!r}") from None
        if not (
            math.isfinite(a) and math.isfinite(e) and sim.t[0] - 1e-12 <= a < e <= sim.t[-1] + 1e-12
        ):
            raise LspumpError(
                f"account: phase {name!r} [{a:g}, {e:g}] s is not inside the run "
                f"[{sim.t[0]:g}, {sim.t[-1]:g}] s"
            )
        ph.append((str(name), a, e))
    P = power_series(sim.params, sim.x, sim.u)
    steps = _step_integrals(sim.t, P)
    refined = (
        _refine(sim, P, steps, factor=REFINE_FACTOR, max_steps=REFINE_MAX_STEPS, tol=REFINE_TOL)
        if refine
        else []
    )
    acc = cls(
        sim.t,
        P,
        sim.params,
        sim.parameter_set,
        ph,
        dict(sim.solver),
        title,
        steps,
        refined,
        **extra,
    )
    acc.warn_if_inconsistent()
    return acc
