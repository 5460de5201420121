"""The thesis's components: the A10VO LS pump, the flow control valve, the motor load and the
test bed's measured load pressure (Eqs. 4-22, App. B, App. C).

Assembled by :data:`lspump.model.system.THESIS_CIRCUITS` they give the thesis's two circuits:
``pump + fcv + motor`` (8 states, Eq. 1) and ``pump + fcv + pressure`` (the test bed, Ch. 4.1:
6 states, the load pressure an input). The operations are those of the thesis model text,
in the same order, so that the assembled circuits reproduce the model of
:mod:`lspump.model.equations` bit for bit (tested against a frozen copy of the monolithic
model). The states keep the thesis's names ``x1`` .. ``x8``; the constants are those of
:data:`lspump.model.equations.CONSTANT_NAMES`.

Reconciliations (docs/reconciliations.md): actuator areas R1; metering opening measured from
x_null (Eqs. 9, 13) R2; static flow force closing, +F_f in Eq. 12, R3; hard limits R10.
"""

from __future__ import annotations

import math
from typing import Any

from .base import (
    TANK,
    Component,
    Context,
    InputSpec,
    OptionSpec,
    ParamSpec,
    StateSpec,
    SurfaceSpec,
    plus,
)
from .orifices import _orifice, _phi, _phi_reynolds, floored, stop_force

__all__ = ["Pump", "Fcv", "Motor", "PressureSource", "CONSTANT_NAMES"]

#: The constants the thesis's components read (``ctx.c``), computed from Parameters by
#: :func:`lspump.model.equations.constants` (derived values included).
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


def _sensed_load_pressure(x3, c, ops):
    """Load pressure reaching the PDFCV spring chamber [Pa]: x3 minus the optional LS-line loss
    ``droop · w · softplus((x3 − knee)/w)`` ≈ ``droop · max(0, x3 − knee)`` (margin droop of
    Ch. 4.1, attributed there to leakage; a leaking LS line loses sensed pressure). With
    ``droop = 0`` (default) this is x3 exactly, the thesis's Eq. 12."""
    z = (x3 - c.droop_knee) / c.droop_width
    return x3 - c.droop * c.droop_width * (ops.fmax(z, 0.0) + ops.log1p(ops.exp(-ops.fabs(z))))


def _select(cond, branch_true, branch_false, ops):
    """``ops.where(cond, branch_true(), branch_false())``, calling only the branch taken when
    ``cond`` is a plain bool (float and NumPy back ends with numeric constants): the option
    branches cost nothing when the option is off. Symbolic (CasADi) conditions get both
    branches and ``if_else``."""
    if isinstance(cond, bool) or type(cond).__name__ == "bool_":
        return branch_true() if cond else branch_false()
    return ops.where(cond, branch_true(), branch_false())


class Pump(Component):
    """The A10VO LS pump: discharge volume (x1, Eq. 4), control chamber (x2, Eq. 8), PDFCV spool
    (x4, x5: Eqs. 9, 12-15), swash-plate actuators (x6, x7: Eqs. 7, 16-21), pump flow (Eq. 5).

    Ports: ``P`` discharge (owns x1), ``C`` control chamber (owns x2), ``X`` the PDFCV's working
    port (``C`` in the thesis; a pressure cut-off puts its own node between), ``LS`` the
    PDFCV's spring chamber (the thesis's load node; an LS line's end). Inputs ``omega_p``.

    Option ``spool_displacement`` (off in the thesis's circuits): the spool's two ends sweep
    A_A x5 [m³/s] out of the spring chamber (into the LS port's node) and out of the discharge
    node, the flow an LS line's damping nozzle throttles (lspump extension; the thesis's
    Eqs. 4 and 10 neglect it beside V_pd and V_L).
    """

    type = "pump"
    description = "A10VO LS pump: PDFCV, bias and control actuators, swash plate (Eqs. 4-21)"
    port_names = ("P", "C", "X", "LS")
    legacy = True
    options = (
        OptionSpec(
            "spool_displacement",
            False,
            (True, False),
            description="the PDFCV's ends sweep A_A x5 into the LS port's node and out of "
            "the discharge node (x5 > 0 compresses the spring chamber; neglected by the "
            "thesis, whose spring chamber is the large load volume; with an LS line it is "
            "the flow the damping nozzle throttles)",
        ),
    )
    references = "Thesis Eqs. 4-21, App. B; docs/reconciliations.md R1-R3, R10"

    def states(self):
        return (
            StateSpec("x1", "Pa", 1e6, "pump discharge pressure"),
            StateSpec("x2", "Pa", 1e6, "control pressure"),
            StateSpec("x4", "m", 1e-4, "PDFCV position"),
            StateSpec("x5", "m/s", 1e-2, "PDFCV velocity"),
            StateSpec("x6", "m", 1e-3, "actuator position"),
            StateSpec("x7", "m/s", 1e-2, "actuator velocity"),
        )

    def inputs(self):
        return (InputSpec("omega_p", "rad/s", "pump speed", "omega_p", (0.0, 2000.0)),)

    def owned_nodes(self):
        return {self.ports["P"]: "x1", self.ports["C"]: "x2"}

    def surfaces(self):
        return (
            SurfaceSpec("x4", "x4=x4_min", level_constant="x4_min", contact="spool_low"),
            SurfaceSpec(
                "x4", "x4=x4_max", level_constant="x4_max", contact="spool_high", side="above"
            ),
            SurfaceSpec("x6", "x6=0", level=0.0, contact="actuator_full_stroke"),
            SurfaceSpec(
                "x6",
                "x6=y_max",
                level_constant="y_max",
                contact="actuator_zero_stroke",
                side="above",
            ),
            SurfaceSpec("x4", "x4=x_null", level_constant="x_null", contact="vented_branch"),
        )

    def loop_breaks(self):
        # R7: the actuator case routes df1/dx6, the spool case df2/dx4
        return {"actuator": ("x6", ("x1",)), "spool": ("x4", ("x2",))}

    def initial(self, k, c):
        return {"x4": c["x_null"]}

    def flows(self, ctx: Context) -> None:
        c, ops, x, s = ctx.c, ctx.ops, ctx.x, ctx.s
        w = ctx.u["omega_p"]
        x1, x4, x5, x6 = x["x1"], x["x4"], x["x5"], x["x6"]
        px = ctx.p(self.ports["X"])  # x2 in the thesis (X = C)
        p_t = ctx.p(TANK) if self.ports["X"] != self.ports["C"] else c.P_tank
        # Eq. 7: swash-plate angle from actuator position
        alpha = ops.atan((c.y_max - x6) / c.L)
        rey = c.Re_critical > 0.0  # laminar-turbulent orifice transition (lspump extension)
        # Eq. 5: pump flow
        q_pump = c.V_d * w * alpha / c.alpha_max
        # Eq. 9: PDFCV flow into the control chamber; opening measured from x_null (R2). Metering
        # openings of the two edges: o_s >= 0 (supply, x1 -> x2) and o_t <= 0 (tank, x2 ->
        # P_tank); with the optional overlap each edge opens only beyond spool_overlap (a dead
        # zone, lspump extension; 0 = the thesis's critical centre).
        o = x4 - c.x_null
        o_s = ops.fmax(o - c.spool_overlap, 0.0)
        o_t = ops.fmin(o + c.spool_overlap, 0.0)
        dp_s, dp_t = x1 - px, px - p_t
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
        f_flow = ops.where(upper, -c.K_ff * o_s * (x1 - px), -c.K_ff * o_t * (px - p_t))
        if self.ports["X"] != self.ports["C"]:
            ctx.add_flow(self.ports["X"], q_pdfcv)
        if self.opt["spool_displacement"]:
            # x5 > 0 moves the spool into its spring chamber (the LS side, Eq. 12's p_ls end)
            ctx.add_flow(self.ports["LS"], c.A_A * x5)  # (its discharge-side twin: rates)
        # optional transient flow force (Ch. 3, the damping-length term; lspump extension):
        # dm_e/dt ≈ ∂m_e/∂x4 · x5 over the two edges, m_e the signed metering flow; L_e > 0
        # opposes x5 (damping). The pressure-rate part of dm_e/dt is left out.
        d_os = ops.where(o - c.spool_overlap > 0.0, x5, 0.0)  # d o_s / dt
        d_ot = ops.where(o + c.spool_overlap < 0.0, x5, 0.0)  # d o_t / dt
        dm_sup = c.C_d * c.pid * c.s2r * (phi_s + 2.0 * o_s * phi_s_dh) * d_os
        dm_tank = c.C_d * c.pid * c.s2r * (phi_t - 2.0 * o_t * phi_t_dh) * d_ot
        s.update(
            alpha=alpha,
            q_pump=q_pump,
            q_pdfcv=q_pdfcv,
            f_flow=f_flow,
            m_sup=m_sup,
            m_tank=m_tank,
            leak=leak,
            o_s=o_s,
            o_t=o_t,
            dm_sup=dm_sup,
            dm_tank=dm_tank,
        )

    def rates(self, ctx: Context) -> None:
        c, ops, x, s = ctx.c, ctx.ops, ctx.x, ctx.s
        w = ctx.u["omega_p"]
        x1, x2, x4, x5, x6, x7 = (x[n] for n in ("x1", "x2", "x4", "x5", "x6", "x7"))
        p_load = ctx.p(self.ports["LS"])  # x3 in the thesis
        alpha, q_pump, q_pdfcv, f_flow = s["alpha"], s["q_pump"], s["q_pdfcv"], s["f_flow"]
        # Eqs. 17-19: swivel torque
        Ts = c.Ci_per_w2 * w * w * alpha - c.C_p * x1
        # end stops (penalty contacts)
        f_ss = stop_force(x4, x5, c.x4_min, c.x4_max, c.k_ss, c.c_ss, ops)
        f_sa = stop_force(x6, x7, 0.0, c.y_max, c.k_sa, c.c_sa, ops)
        # optional laminar pump leakage to the case at P_tank (lspump extension) [m³/s]
        q_leak_d = c.leak_discharge * (x1 - c.P_tank)
        q_leak_c = c.leak_control * (x2 - c.P_tank)
        # Eq. 4, Eq. 8, Eq. 10 (pressure-rise rate Eq. 3) with the pressure floor
        net_d = plus(q_pump, ctx.external_inflow(self.ports["P"])) - c.A_bias * x7 - q_leak_d
        if self.opt["spool_displacement"]:  # the spool's discharge-side end sweeps A_A x5
            net_d = net_d - c.A_A * x5
        own = self.ports["X"] == self.ports["C"]
        into_c = ctx.external_inflow(self.ports["C"])
        net_c = (plus(q_pdfcv, into_c) if own else into_c) - c.A_control * x7 - q_leak_c
        f1 = floored(c.beta / c.V_pd * net_d, x1, c, ops)
        f2 = floored(c.beta / c.V_c * net_c, x2, c, ops)
        f_tr = -c.rho * (
            c.damping_length_supply * s["dm_sup"] + c.damping_length_tank * s["dm_tank"]
        )
        # Eq. 14 / Eq. 12 (Eq. 15 with +F_f, R3)
        p_ls = _sensed_load_pressure(p_load, c, ops)
        f5 = (
            (x1 - p_ls) * c.A_A - (c.x_p + x4) * c.k_spool - c.K_SV * x5 + f_flow + f_ss + f_tr
        ) / c.m_spool
        # Eq. 20 / Eq. 21
        f7 = (
            x2 * c.A_control - x1 * c.A_bias - (c.y_p + x6) * c.k_1 - c.K_AG * x7 - Ts / c.L + f_sa
        ) / c.m_act
        ctx.rates.update(x1=f1, x2=f2, x4=x5, x5=f5, x6=x7, x7=f7)
        ctx.outputs.update(
            {
                "swash_angle": alpha,
                "margin_pressure": x1 - p_load,
                "pump_flow": q_pump,
                "pdfcv_flow": q_pdfcv,
                "flow_force": f_flow,
                "swivel_torque": Ts,
                "q_meter_supply": s["m_sup"],
                "q_meter_tank": -s["m_tank"],
                "q_ksva": s["leak"],
                "q_bias_piston": c.A_bias * x7,
                "q_control_piston": c.A_control * x7,
                "q_leak_discharge": q_leak_d,
                "q_leak_control": q_leak_c,
                "net_discharge": net_d,
                "net_control": net_c,
                "dq_meter_supply_dt": s["dm_sup"],
                "dq_meter_tank_dt": -s["dm_tank"],
                "p_sensed": p_ls,
                "p_ls_port": p_load,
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
                "opening_supply": s["o_s"],
                "opening_tank": -s["o_t"],
            }
        )


class Fcv(Component):
    """The thesis's flow control valve: a sharp-edged orifice of area ``A_o`` (an input) from the
    pump line ``a`` to the load ``b`` (Eq. 6; D_h = sqrt(4 A_o/π) for the Reynolds option)."""

    type = "fcv"
    description = "the thesis's flow control valve: orifice of area A_o (Eq. 6)"
    port_names = ("a", "b")
    legacy = True
    references = "Thesis Eq. 6"

    def inputs(self):
        return (InputSpec("A_o", "m^2", "FCV area", "A_o", (0.0, 0.1)),)

    def flows(self, ctx: Context) -> None:
        c, ops = ctx.c, ctx.ops
        A_o = ctx.u["A_o"]
        pa, pb = ctx.p(self.ports["a"]), ctx.p(self.ports["b"])
        rey = c.Re_critical > 0.0
        dh_fcv = ops.sqrt(ops.fmax(A_o, 1e-30) * (4.0 / math.pi))
        q_fcv = _select(
            rey,
            lambda: c.C_d * A_o * c.s2r * _phi_reynolds(pa - pb, dh_fcv, c, ops)[0],
            lambda: A_o * c.C_d * _orifice(pa - pb, c, ops),
            ops,
        )
        ctx.add_flow(self.ports["a"], -q_fcv)
        ctx.add_flow(self.ports["b"], q_fcv)
        ctx.outputs["fcv_flow"] = q_fcv
        ctx.s["q"] = q_fcv

    def power(self, ctx: Context):
        q = ctx.s["q"]
        pa, pb = ctx.p(self.ports["a"]), ctx.p(self.ports["b"])
        return {"port_in": pa * q - pb * q, "stored": 0.0, "loss": (pa - pb) * q, "useful": 0.0}


class Motor(Component):
    """A hydraulic motor load: the load volume V_L between the valve and the motor (x3,
    Eq. 10) and a motor of displacement V_m with inertia J_m and viscous damping b_m (x8,
    Eq. 22), its outlet at tank pressure 0 as in the thesis. Port ``a``: the load node (owned).

    With ``thesis = true`` (the thesis's circuit) the states are ``x3``, ``x8`` and the values
    are the parameter set's ``V_L``, ``V_m``, ``b_m``, ``J_m``; otherwise (a section's motor)
    the states are ``NAME.p``, ``NAME.omega`` and the values the component's own.
    """

    is_load = True
    type = "motor"
    description = "motor load: load volume V_L and motor V_m, J_m, b_m (Eqs. 10, 22)"
    port_names = ("a",)
    legacy = True
    references = "Thesis Eqs. 10, 22, App. C"
    options = (OptionSpec("thesis", False, (True, False), description="the thesis's x3, x8"),)
    parameters = (
        ParamSpec(
            "V_L",
            "m^3",
            "load volume between valve and motor",
            (1e-8, 1.0),
            (1e-6, 1e-2),
            2e-4,
            "App. C: Load Pressure Discharge Volume",
            lo_open=True,
        ),
        ParamSpec(
            "V_m",
            "m^3/rad",
            "motor displacement",
            (1e-9, 1e-2),
            (1e-7, 1e-4),
            1.5915e-6,
            "App. C: motor displacement (10 cc/rev)",
            lo_open=True,
        ),
        ParamSpec(
            "b_m",
            "N m s/rad",
            "motor viscous damping",
            (0.0, 1e4),
            (0.0, 10.0),
            0.01,
            "App. C: motor damping",
        ),
        ParamSpec(
            "J_m",
            "kg m^2",
            "motor and load inertia",
            (1e-8, 1e4),
            (1e-5, 10.0),
            0.05,
            "App. C: motor inertia",
            lo_open=True,
        ),
    )

    def is_legacy(self) -> bool:
        return bool(self.opt["thesis"])

    def states(self):
        if self.legacy:
            return (
                StateSpec("x3", "Pa", 1e6, "load pressure"),
                StateSpec("x8", "rad/s", 1.0, "motor speed"),
            )
        return (
            StateSpec("p", "Pa", 1e6, "motor inlet (load) pressure"),
            StateSpec("omega", "rad/s", 1.0, "motor speed"),
        )

    def owned_nodes(self):
        return {self.ports["a"]: "x3" if self.legacy else "p"}

    def rates(self, ctx: Context) -> None:
        c, ops, x = ctx.c, ctx.ops, ctx.x
        k: Any = c if self.legacy else ctx.k
        names = ("x3", "x8") if self.legacy else ("p", "omega")
        x3, x8 = x[names[0]], x[names[1]]
        ext = ctx.external_inflow(self.ports["a"])
        net_L = (0.0 if ext is None else ext) - k.V_m * x8
        f3 = floored(c.beta / k.V_L * net_L, x3, c, ops)  # Eq. 10
        f8 = (x3 * k.V_m - k.b_m * x8) / k.J_m  # Eq. 22
        ctx.rates.update({names[0]: f3, names[1]: f8})
        if self.legacy:
            ctx.outputs.update(
                q_motor=c.V_m * x8, net_load=net_L, T_motor=x3 * c.V_m, T_damping_motor=c.b_m * x8
            )
        else:
            ctx.outputs.update(
                {
                    f"{self.name}.q": k.V_m * x8,
                    f"{self.name}.torque": x3 * k.V_m,
                    f"{self.name}.net": net_L,  # net inflow before the pressure floor
                }
            )

    def power(self, ctx: Context):
        c, x = ctx.c, ctx.x
        k: Any = c if self.legacy else ctx.k
        names = ("x3", "x8") if self.legacy else ("p", "omega")
        p, w = x[names[0]], x[names[1]]
        q_in = ctx.external_inflow(self.ports["a"])
        q_in = 0.0 if q_in is None else q_in
        rp, rw = ctx.rates[names[0]], ctx.rates[names[1]]
        stored = k.V_L / c.beta * p * rp + k.J_m * w * rw
        return {
            "port_in": p * q_in,  # hydraulic power delivered at port a [W]
            "stored": stored,
            "loss": k.b_m * w * w,
            "useful": 0.0,
        }


class PressureSource(Component):
    """A prescribed pressure at a node: the test bed's measured load pressure (Ch. 4.1, the input
    ``p_load``, with ``thesis = true``), or a section's pressure load (the input ``NAME.p``,
    default its parameter ``pressure``). Port ``a``: the node it defines."""

    is_load = True
    type = "pressure"
    description = "a prescribed (measured) pressure at a node: the test bed's load (Ch. 4.1)"
    port_names = ("a",)
    legacy = True
    options = (OptionSpec("thesis", False, (True, False), description="the input is p_load"),)
    parameters = (
        ParamSpec(
            "pressure",
            "Pa",
            "the prescribed pressure (the input's default)",
            (-1e5, 1e8),
            (0.0, 4.5e7),
            0.0,
            "test-bed load pressure, Ch. 4.1",
        ),
    )
    references = "Thesis Ch. 4.1"

    def is_legacy(self) -> bool:
        return bool(self.opt["thesis"])

    def inputs(self):
        if self.legacy:
            return (InputSpec("p_load", "Pa", "load pressure", "", (-1e5, 1e8)),)
        return (InputSpec("p", "Pa", "prescribed pressure", "pressure", (-1e5, 1e8)),)

    def defined_nodes(self, ctx: Context) -> None:
        ctx.define(self.ports["a"], ctx.u["p_load" if self.legacy else self.input_name("p")])

    def power(self, ctx: Context):
        p = ctx.p(self.ports["a"])
        q = ctx.inflow(self.ports["a"])  # absorbed by the source (the test bed's load)
        return {"port_in": p * q, "stored": 0.0, "loss": 0.0, "useful": p * q}
