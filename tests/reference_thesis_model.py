"""A frozen copy of the thesis model as one function (lspump's model before the component
model): the reference that the component assemblies must reproduce bit for bit
(tests/test_system.py). Test code only; not maintained beyond that role."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from lspump.model.equations import CONSTANT_NAMES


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
