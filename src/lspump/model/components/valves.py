"""Valves of an LS system: the pump's pressure cut-off (the A10VO DFR's DR spool), the valve
sections (metering orifice, pre or post pressure compensator, load check valve, and their
load) and the LS shuttle network (docs/components.md, equations (V1)-(V15)).

Sources: Merritt 1967, "Hydraulic Control Systems" (Sec. 3: orifice flow, spool-valve
metering, Sec. 5: valve-controlled actuators); Manring 2005, "Hydraulic Control Systems"
(Ch. 4-5: spool valves, pressure-reducing and pressure-compensating valves, load-sensing
circuits); Bosch Rexroth data sheet RE 92701 (A10VO, controller DFR: the DR pressure
controller overrides the FR flow controller, setting range 20 .. 280 bar); Wu, Burton,
Schoenau, Bitner, "Analysis of a pressure-compensated flow control valve", J. Dyn. Sys.
Meas. Control 129 (2007) (pre-compensated section); for flow sharing (LUDV, post
compensators): Findeisen, "Ölhydraulik" (5th ed., Springer 2006, Ch. 13: load-independent
flow sharing) and Rexroth's LUDV description (all compensators referenced to the highest load
pressure, so every metering orifice sees the same pressure difference).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from ...errors import LspumpError
from .base import (
    Component,
    Context,
    InputSpec,
    OptionSpec,
    ParamSpec,
    StateSpec,
    SurfaceSpec,
    register,
)
from .cylinder import Cylinder, stop_power
from .orifices import _orifice, floored, smooth_max, stop_force
from .thesis import Motor, PressureSource

__all__ = ["PressureCutoff", "Section", "Shuttle", "LS_SHARE_PREFIX"]

#: Outputs ``ls_share[IN->OUT]`` written by the :class:`Shuttle`: the share of the flow drawn
#: from its out node (an LS line's nozzle) that each input node (a section's LS node) supplies.
LS_SHARE_PREFIX = "ls_share["


def _own(ctx: Context) -> Any:
    """The current component's own constants (``ctx.k``; set by the system for every call)."""
    return ctx.k


def _softplus(z, w, ops):
    """w·log(1 + e^(z/w)) >= 0: z for z >> w, w·e^(z/w) for z << −w (the exponent clamped
    to ±40 for overflow; the excess over max(z, 0) is at most w·log 2) [Pa]."""
    zc = ops.fmin(ops.fmax(z / w, -40.0), 40.0)
    return ops.where(z / w > 40.0, z, w * ops.log1p(ops.exp(zc)))


def _gate(dp, w, ops):
    """Check-valve gate g = Δp₊²/(Δp₊² + w²), Δp₊ = max(Δp, 0): exactly 0 for Δp <= 0 (no
    reverse flow, no loss of sign), 1 − w²/Δp² for Δp >> w; C¹ at Δp = 0 [-]."""
    d = ops.fmax(dp, 0.0)
    return d * d / (d * d + w * w)


def _p(key, unit, desc, physical, typical, default, source, lo_open=False):
    return ParamSpec(key, unit, desc, physical, typical, default, source, lo_open)


# ====================================================================== pressure cut-off
class PressureCutoff(Component):
    """The pressure cut-off of the A10VO DFR controller: the DR spool in series with the LS
    (FR) spool (Bosch Rexroth RE 92701; thesis Fig. 3, Ch. 4.1).

    A 3-way spool of diameter d, area A = π d²/4, position x >= 0 from its rest stop:

    * (V1) m dv/dt = (p_P − p_T) A − A p_set − k (x − x_s) − b v + F_stop, dx/dt = v: the pump
      pressure against a spring preloaded so that the P→C edge starts to open at p_P − p_T =
      p_set (the setting) when x = x_s (the switching position ``lap``); stops at 0 and
      ``travel`` (penalty contact, stiffness k_st, damping 2 ζ sqrt(k_st m)) (Manring 2005
      Sec. 4, spool dynamics; flow forces neglected);
    * (V2) X→C: q_XC = C_d W max(x_s − x, 0) sqrt(2/ρ) sgn·sqrt|p_X − p_C| (the LS spool's
      working port reaches the control piston while x < x_s: below the setting the LS spool
      controls the pump as in the thesis); P→C: q_PC = C_d W max(x − x_s, 0) sqrt(2/ρ)
      sgn·sqrt|p_P − p_C| (destroking above the setting); orifice law Eq. 2 regularised as
      R10 (Merritt Sec. 3.3, critically centred spool);
    * (V3) leakage C→T: q_L = G_L (p_C − p_T) (laminar clearance, Merritt Sec. 3.7);
    * (V4) the node X between the two spools: dp_X/dt = β/V_X (q_X,in − q_XC) with the pressure
      floor R10; the spool's sensing face displaces A v out of P into T.

    Steady state with the pump dead-headed: the P→C edge passes the leakage, opening
    o = q_L/(C_d W sqrt(2 (p_P − p_C)/ρ)), so the pump pressure settles at
    (V5) p_P = p_T + p_set + k o / A (the droop k·o/A). The takeover band (X→C closing) is
    p_set − k x_s/A .. p_set.

    States ``x`` [m], ``v`` [m/s], ``p`` [Pa] (node X). Ports ``P``, ``X`` (owned), ``C``,
    ``T``.

    Parameters
    ----------
    name : str
        Component name.
    options : mapping
        No options.
    ports : mapping
        ``{"P": "P", "X": "X", "C": "C", "T": "T"}``.
    """

    type = "pressure_cutoff"
    description = "pressure cut-off (A10VO DFR DR spool) in series with the LS spool"
    port_names = ("P", "X", "C", "T")
    references = (
        "Bosch Rexroth RE 92701 (DFR); Merritt 1967 Sec. 3; Manring 2005 Sec. 4; "
        "docs/components.md (V1)-(V5)"
    )
    parameters = (
        _p(
            "setting",
            "Pa",
            "cut-off pressure (the P→C edge starts to open)",
            (0.0, 1e8),
            (2e6, 3.5e7),
            None,
            "RE 92701: DR setting range 20 .. 280 bar (required)",
            True,
        ),
        _p(
            "diameter",
            "m",
            "DR spool diameter d",
            (0.0, 0.1),
            (2e-3, 2e-2),
            0.007,
            "assumed equal to the thesis's PDFCV (App. C: d = 7 mm, same controller)",
            True,
        ),
        _p(
            "spring_rate",
            "N/m",
            "DR spring rate k",
            (0.0, 1e8),
            (1e3, 1e6),
            16800.0,
            "assumed equal to the thesis's PDFCV spring (App. C)",
            True,
        ),
        _p(
            "mass",
            "kg",
            "DR spool mass m",
            (0.0, 10.0),
            (1e-4, 0.1),
            0.005,
            "assumed equal to the thesis's PDFCV (App. C)",
            True,
        ),
        _p(
            "damping",
            "N s/m",
            "DR spool viscous damping b",
            (0.0, 1e5),
            (0.0, 1000.0),
            50.0,
            "assumed: a damping orifice (ζ ≈ 2.7 with the defaults; with 5 N s/m the cut-off "
            "mode of the thesis pump shows a small limit cycle)",
        ),
        _p(
            "width",
            "m",
            "metering width W (full annulus π d)",
            (0.0, 1.0),
            (1e-3, 0.1),
            math.pi * 0.007,
            "assumed: full annulus of the 7 mm spool (as the thesis's πd)",
            True,
        ),
        _p(
            "lap",
            "m",
            "switching position x_s: X→C closes, P→C opens",
            (0.0, 0.05),
            (1e-4, 3e-3),
            5e-4,
            "assumed (takeover band k x_s/A = 2.2 bar with the defaults)",
            lo_open=True,  # 0 would keep X→C shut at rest: the LS spool cut off
        ),
        _p(
            "travel",
            "m",
            "spool travel (stops at 0 and travel)",
            (0.0, 0.05),
            (5e-4, 5e-3),
            1e-3,
            "assumed equal to the thesis's spool_travel (R10)",
            True,
        ),
        _p(
            "volume",
            "m^3",
            "volume of the node X between the LS and DR spools",
            (0.0, 1e-2),
            (1e-7, 1e-4),
            1e-5,
            "assumed (controller passages)",
            True,
        ),
        _p(
            "leakage",
            "m^3/(s Pa)",
            "laminar leakage conductance C→T",
            (0.0, 1e-8),
            (0.0, 1e-11),
            1e-13,
            "assumed (0.06 L/min at 100 bar); Merritt Sec. 3.7",
        ),
        _p(
            "discharge_coefficient",
            "-",
            "discharge coefficient C_d of the edges",
            (0.0, 1.0),
            (0.5, 0.9),
            0.62,
            "thesis App. C (C_d = 0.62); Merritt Sec. 3.3",
            True,
        ),
        _p(
            "stop_stiffness",
            "N/m",
            "stop contact stiffness k_st",
            (0.0, 1e12),
            (1e6, 1e10),
            1e8,
            "lspump penalty contact (R10)",
            True,
        ),
        _p(
            "stop_damping_ratio",
            "-",
            "stop damping ratio ζ",
            (0.0, 100.0),
            (0.1, 10.0),
            1.0,
            "lspump penalty contact (R10)",
        ),
    )

    def states(self):
        return (
            StateSpec("x", "m", 1e-4, "cut-off spool position"),
            StateSpec("v", "m/s", 1e-2, "cut-off spool velocity"),
            StateSpec("p", "Pa", 1e6, "pressure between LS and cut-off spools (node X)"),
        )

    def owned_nodes(self):
        return {self.ports["X"]: "p"}

    def surfaces(self):
        n = self.name
        return (
            SurfaceSpec("x", f"{n}.x=0", level=0.0, contact=f"{n}.rest"),
            SurfaceSpec(
                "x", f"{n}.x=travel", level_constant="travel", contact=f"{n}.full", side="above"
            ),
            SurfaceSpec(
                "x", f"{n}.x=lap", level_constant="lap", contact=f"{n}.cut_off", side="above"
            ),
        )

    def check_values(self, values: Mapping[str, float]) -> None:
        """Cross-check: the switching position lies inside the travel (``NAME.lap``).

        Parameters
        ----------
        values : mapping
            ``{key: value [SI]}`` of the component's parameters.
        """
        lap, travel = values.get("lap"), values.get("travel")
        if lap is not None and travel is not None and not lap < travel:
            raise LspumpError(
                f"parameter {self.name}.lap = {lap:g} m must be smaller than "
                f"{self.name}.travel = {travel:g} m: the P→C edge would never open",
                argument=f"{self.name}.lap",
                value=lap,
                valid=f"0 .. {travel:g} m",
            )

    @staticmethod
    def _rest(k, pp):
        """Static position at p_P − p_T = ``pp`` [Pa]: the force balance (V1) at v = 0,
        on the rest stop when it would lie below 0 [m]."""
        area = math.pi / 4.0 * k["diameter"] ** 2
        f = area * (pp - k["setting"]) + k["spring_rate"] * k["lap"]
        x = f / k["spring_rate"]
        if x < 0.0:
            x = f / (k["spring_rate"] + k["stop_stiffness"])
        return min(x, k["travel"])

    def initial(self, k, c):
        return {"x": self._rest(k, 0.0), "v": 0.0, "p": float(c.get("P_tank", 0.0))}

    def guess(self, k, c, p):
        pt = float(c.get("P_tank", 0.0))
        pp = float(p.get(self.ports["P"], pt))
        return {"x": self._rest(k, pp - pt), "v": 0.0, "p": float(p.get(self.ports["C"], pt))}

    def flows(self, ctx: Context) -> None:
        c, ops, x, s = ctx.c, ctx.ops, ctx.x, ctx.s
        k = _own(ctx)
        pos, v = x["x"], x["v"]
        pp, px, pc, pt = (ctx.p(self.ports[n]) for n in ("P", "X", "C", "T"))
        area = math.pi / 4.0 * k.diameter * k.diameter
        cw = k.discharge_coefficient * k.width
        q_xc = cw * ops.fmax(k.lap - pos, 0.0) * _orifice(px - pc, c, ops)  # (V2)
        q_pc = cw * ops.fmax(pos - k.lap, 0.0) * _orifice(pp - pc, c, ops)  # (V2)
        q_l = k.leakage * (pc - pt)  # (V3)
        q_d = area * v  # sensing face displacement (V4)
        ctx.add_flow(self.ports["P"], -q_pc - q_d)
        ctx.add_flow(self.ports["C"], q_xc + q_pc - q_l)
        ctx.add_flow(self.ports["T"], q_l + q_d)
        s.update(q_xc=q_xc, q_pc=q_pc, q_l=q_l, q_d=q_d, area=area)

    def rates(self, ctx: Context) -> None:
        c, ops, x, s = ctx.c, ctx.ops, ctx.x, ctx.s
        k = _own(ctx)
        pos, v, px = x["x"], x["v"], x["p"]
        pp, pt = ctx.p(self.ports["P"]), ctx.p(self.ports["T"])
        area = s["area"]
        c_st = 2.0 * k.stop_damping_ratio * ops.sqrt(k.stop_stiffness * k.mass)
        f_st = stop_force(pos, v, 0.0, k.travel, k.stop_stiffness, c_st, ops)
        f_spring = area * k.setting + k.spring_rate * (pos - k.lap)
        dv = ((pp - pt) * area - f_spring - k.damping * v + f_st) / k.mass  # (V1)
        ext = ctx.external_inflow(self.ports["X"])
        net = (0.0 if ext is None else ext) - s["q_xc"]
        dpx = floored(c.beta / k.volume * net, px, c, ops)  # (V4)
        ctx.rates.update(x=v, v=dv, p=dpx)
        n = self.name
        ctx.outputs.update(
            {
                f"{n}.q_xc": s["q_xc"],
                f"{n}.q_pc": s["q_pc"],
                f"{n}.q_leak": s["q_l"],
                f"{n}.opening": pos - k.lap,
                f"{n}.F_stop": f_st,
            }
        )
        s.update(c_st=c_st, f_spring=f_spring, ext=0.0 if ext is None else ext)

    def power(self, ctx: Context) -> dict[str, Any]:
        """Energy terms [W] (the power convention of docs/components.md): port_in over P, X, C, T; stored = V_X/β p_X
        dp_X/dt + m v dv/dt + spring (A p_set + k (x − x_s)) v + contact; loss = the three
        throttling terms + b v² + contact loss."""
        c, ops, x, s = ctx.c, ctx.ops, ctx.x, ctx.s
        k = _own(ctx)
        pos, v, px = x["x"], x["v"], x["p"]
        pp, pc, pt = (ctx.p(self.ports[n]) for n in ("P", "C", "T"))
        q_xc, q_pc, q_l, q_d = s["q_xc"], s["q_pc"], s["q_l"], s["q_d"]
        port_in = pp * (q_pc + q_d) - pc * (q_xc + q_pc - q_l) - pt * (q_l + q_d) + px * s["ext"]
        st_stop, loss_stop = stop_power(pos, v, 0.0, k.travel, k.stop_stiffness, s["c_st"], ops)
        stored_fluid = k.volume / c.beta * px * ctx.rates["p"]
        stored = stored_fluid + k.mass * v * ctx.rates["v"] + s["f_spring"] * v + st_stop
        throttle = q_xc * (px - pc) + q_pc * (pp - pc) + q_l * (pc - pt)
        loss = throttle + k.damping * v * v + loss_stop
        return {
            "port_in": port_in,
            "stored": stored,
            "loss": loss,
            "useful": 0.0,
            "stored.fluid": stored_fluid,
            "loss.throttling": throttle,
        }


# ====================================================================== shuttle network
class Shuttle(Component):
    """The LS shuttle network: the highest of the sections' LS pressures, regularised.

    (V6) out = in1 for N = 1; otherwise a balanced tree of smooth maxima
    (:func:`~lspump.model.components.orifices.smooth_max`,
    smax(a, b) = (a + b)/2 + sqrt(((a − b)/2)² + w²)). Error bound: each smax exceeds
    max(a, b) by at most w (at a = b) and by w²/|a − b| to first order for |a − b| >> w, and
    never falls below it; a tree of depth ⌈log₂ N⌉ therefore gives
    (V7) max_i p_i <= out <= max_i p_i + ⌈log₂ N⌉ w.
    The network passes the flow an LS line draws from ``out`` on to the inputs with the shares
    (V8) s_i = ∂out/∂p_i (>= 0, Σ s_i = 1: the smooth max's weights; published as outputs
    ``ls_share[IN->OUT]`` for the sections); the regularisation's excess pressure
    (out − Σ s_i p_i) <= ⌈log₂ N⌉ w times that flow is reported as ``supplied`` power.

    Ports ``in1`` .. ``inN`` (option ``inputs`` = N), ``out`` (defined). Key ``width`` [Pa].

    Parameters
    ----------
    name : str
        Component name.
    options : mapping
        ``{"inputs": N}``.
    ports : mapping
        ``{"in1": "SEC.LS", ..., "out": "LSH"}``.
    """

    type = "shuttle"
    description = "LS shuttle network: regularised maximum of the sections' LS pressures"
    references = "Manring 2005 Ch. 5 (LS shuttle valves); docs/components.md (V6)-(V8)"
    options = (OptionSpec("inputs", 2, None, (1, 64), "number of shuttle inputs (sections)"),)
    parameters = (
        _p(
            "width",
            "Pa",
            "smoothing width w of the maximum",
            (0.0, 1e7),
            (1e2, 1e5),
            1e4,
            "lspump regularisation (0.1 bar: excess <= ⌈log2 N⌉·w)",
            True,
        ),
    )

    @property
    def port_names(self) -> tuple[str, ...]:  # type: ignore[override]
        """``in1`` .. ``inN``, ``out`` (N the option ``inputs``)."""
        n = int(getattr(self, "opt", {}).get("inputs", 2))
        return tuple(f"in{i}" for i in range(1, n + 1)) + ("out",)

    def _tree(self, vals, w, ops):
        """The balanced smooth-max tree: ``(value, [share of each input])``."""
        items = [
            (v, [1.0 if j == i else 0.0 for j in range(len(vals))]) for i, v in enumerate(vals)
        ]
        while len(items) > 1:
            nxt = []
            for j in range(0, len(items) - 1, 2):
                (a, sa), (b, sb) = items[j], items[j + 1]
                h = 0.5 * (a - b)
                r = ops.sqrt(h * h + w * w)
                wa = 0.5 + 0.5 * h / r
                wb = 0.5 - 0.5 * h / r
                val = smooth_max(a, b, w, ops)
                nxt.append((val, [wa * x + wb * y for x, y in zip(sa, sb)]))
            if len(items) % 2:
                nxt.append(items[-1])
            items = nxt
        return items[0]

    def defined_nodes(self, ctx: Context) -> None:
        n = self.opt["inputs"]
        ins = [self.ports[f"in{i}"] for i in range(1, n + 1)]
        vals = [ctx.p(node) for node in ins]
        if n == 1:
            out, shares = vals[0], [1.0]
        else:
            out, shares = self._tree(vals, _own(ctx).width, ctx.ops)
        ctx.define(self.ports["out"], out)
        for node, sh in zip(ins, shares):
            ctx.outputs[f"{LS_SHARE_PREFIX}{node}->{self.ports['out']}]"] = sh
        ctx.s.update(shares=shares, vals=vals, out=out)

    def power(self, ctx: Context) -> dict[str, Any]:
        """port_in = p_out Q − Σ p_i s_i Q (Q the flow the others put into ``out``); the
        regularisation supplies −port_in (>= 0 when the line draws flow)."""
        s = ctx.s
        q = ctx.inflow(self.ports["out"])
        weighted = 0.0
        for sh, v in zip(s["shares"], s["vals"]):
            weighted = weighted + sh * v
        port_in = (s["out"] - weighted) * q
        return {"port_in": port_in, "supplied": -port_in, "stored": 0.0, "loss": 0.0, "useful": 0.0}


# ====================================================================== valve section
#: The section's own keys (a section with its load has these plus the load's keys).
SECTION_PARAMETERS = (
    _p(
        "area",
        "m^2",
        "metering orifice area A (the input's default with area_input)",
        (0.0, 0.1),
        (1e-7, 1e-3),
        None,
        "the valve's data (required)",
    ),
    _p(
        "discharge_coefficient",
        "-",
        "discharge coefficient C_d of the metering orifice",
        (0.0, 1.0),
        (0.5, 0.9),
        0.62,
        "thesis App. C (C_d = 0.62); Merritt Sec. 3.3",
        True,
    ),
    _p(
        "compensator_setting",
        "Pa",
        "pre: metering Δp held by the compensator; post: spring "
        "offset above the highest load pressure",
        (0.0, 1e8),
        (0.0, 2e6),
        6e5,
        "assumed: 6 bar (a few bar below the pump margin); Manring 2005 Ch. 5",
    ),
    _p(
        "compensator_width",
        "Pa",
        "smoothing width of the compensator's limit",
        (0.0, 1e7),
        (1e2, 1e5),
        2e4,
        "lspump regularisation (0.2 bar)",
        True,
    ),
    _p(
        "check_cracking",
        "Pa",
        "load check valve cracking pressure",
        (0.0, 1e7),
        (0.0, 5e5),
        5e4,
        "assumed: 0.5 bar (a light load-holding check)",
    ),
    _p(
        "check_width",
        "Pa",
        "smoothing width of the check valve's opening",
        (0.0, 1e7),
        (1e2, 1e5),
        1e4,
        "lspump regularisation (0.1 bar)",
        True,
    ),
)

_LOADS = {"cylinder": Cylinder, "motor": Motor, "pressure": PressureSource}


class Section(Component):
    """One valve section with its consumer: metering orifice, optional pressure compensator,
    load check valve, and the load (cylinder, motor or pressure) owned under the same name.

    Flow from the inlet ``in`` (p_in) to the load node ``NAME.A`` (p_A), Δp = p_in − p_A:

    * (V9) metering orifice q = C_d A sqrt(2/ρ) φ(Δp_m), φ the regularised sgn·sqrt (Eq. 2,
      R10; Merritt Sec. 3.3); the area A is the key ``area`` or the input ``NAME.area``;
    * (V10) load check valve (option ``check``): Δp_m = softplus_w(Δp − p_cr) >= 0 and the
      gate g(Δp) = Δp₊²/(Δp₊² + w²) multiplies the flow: no reverse flow, exactly 0 for
      Δp <= 0, a spring-loaded drop p_cr when open (w = ``check_width``); without the check
      Δp_m = Δp (reverse flow allowed);
    * (V11) ``pre`` compensator (before the metering orifice; Manring 2005 Ch. 5, Wu et al.
      2007): a pressure-reducing valve holding the metering drop at Δp_c
      (``compensator_setting``), modelled static with a regularised limit
      Δp_m ← Δp_m Δp_c / smax(sqrt(Δp_m² + w_c²), Δp_c, w_c): = Δp_m for Δp_m << Δp_c, → Δp_c
      for Δp_m >> Δp_c (relative error w_c²/Δp_m²), so the compensated flow is
      (V12) q = C_d A sqrt(2 Δp_c/ρ) independent of the inlet pressure. Static because the
      compensator spool (a few hundred Hz) is much faster than the pump's control loop and it
      adds no stiff state; its own dynamics (a source of instability in some valves) are not
      modelled;
    * (V13) ``post`` compensator (after the metering orifice, flow sharing / LUDV, Findeisen
      2006 Ch. 13): static; it holds the pressure between the metering orifice and itself at
      p_M = p_LSH + Δp_c (p_LSH the highest load pressure, node ``LSH``; Δp_c its spring
      offset, 0 = ideal), so every section's metering orifice sees p_in − p_LSH − Δp_c: flows
      in proportion to the areas when the pump saturates. Δp_m = Δp_in,M − p_cr, always gated
      (the LUDV compensator also holds the load);
    * (V14) LS node ``NAME.LS`` = p_A (the load pressure downstream of the metering orifice
      and the check). For ``post`` this is p_A too, not p_M: with the static compensator p_M
      = p_LSH + Δp_c would make the shuttle's maximum a fixed point without solution for
      Δp_c > 0; the highest of the p_A is the pressure the real network reports (the highest
      section's compensator is open);
    * (V15) the flow an LS line draws from the shuttle's out node, times this section's share
      (:class:`Shuttle`), is taken from the load node (mass conservation of the LS flow).

    The load: :class:`~lspump.model.components.cylinder.Cylinder`,
    :class:`~lspump.model.components.thesis.Motor` (``thesis`` false: keys V_L, V_m, b_m, J_m)
    or :class:`~lspump.model.components.thesis.PressureSource` (input ``NAME.p``, default
    key ``pressure``), its node ``a`` = ``NAME.A``; its states, parameters, inputs, surfaces
    and power merge into the section's (all ``NAME.KEY``).

    Parameters
    ----------
    name : str
        Component name.
    options : mapping
        ``load``, ``compensator``, ``area_input``, ``check``.
    ports : mapping
        ``{"in": "VB" or "P"}``.
    """

    type = "section"
    description = "valve section: metering orifice, compensator, check valve and its load"
    port_names = ("in",)
    parameters = SECTION_PARAMETERS
    references = (
        "Merritt 1967 Sec. 3; Manring 2005 Ch. 5; Wu et al. 2007; Findeisen 2006 Ch. 13; "
        "docs/components.md (V9)-(V15)"
    )
    options = (
        OptionSpec(
            "load", "cylinder", ("cylinder", "motor", "pressure"), description="the consumer"
        ),
        OptionSpec(
            "compensator",
            "none",
            ("none", "pre", "post"),
            description="pressure compensator before/after the metering orifice",
        ),
        OptionSpec(
            "area_input",
            False,
            (True, False),
            description="the metering area is the input NAME.area",
        ),
        OptionSpec("check", True, (True, False), description="load check valve"),
    )

    #: the node of the highest load pressure (the shuttle network's out port)
    lsh_node = "LSH"

    def __init__(self, name: str, options: Mapping[str, Any], ports: Mapping[str, str]):
        super().__init__(name, options, ports)
        self.load_node = f"{name}.A"
        self.ls_node = f"{name}.LS"
        cls = _LOADS[self.opt["load"]]
        load_opts = {} if cls is Cylinder else {"thesis": False}
        self.load = cls(name, load_opts, {"a": self.load_node})
        #: the section's keys followed by its load's (all ``NAME.KEY``)
        self.parameters = SECTION_PARAMETERS + tuple(cls.parameters)  # type: ignore[misc]
        self._tag = f"{name}/valve"

    @classmethod
    def parameters_for(cls, options: Mapping[str, Any]) -> tuple[ParamSpec, ...]:
        """The parameters of a section with these options (its own and its load's).

        Parameters
        ----------
        options : mapping
            The section's options (``load`` default ``cylinder``).
        """
        load = options.get("load", "cylinder")
        if load not in _LOADS:
            raise LspumpError(
                f"section option load = {load!r} is not one of 'cylinder', 'motor', 'pressure'",
                argument="load",
                value=load,
                valid="cylinder, motor, pressure",
            )
        return SECTION_PARAMETERS + tuple(_LOADS[load].parameters)

    # ------------------------------------------------------------ declarations
    def states(self):
        return self.load.states()

    def inputs(self):
        own = (
            (InputSpec("area", "m^2", "metering orifice area", "area", (0.0, 0.1)),)
            if self.opt["area_input"]
            else ()
        )
        return own + tuple(self.load.inputs())

    def owned_nodes(self):
        return self.load.owned_nodes()

    def surfaces(self):
        return self.load.surfaces()

    def check_values(self, values: Mapping[str, float]) -> None:
        """Cross-checks of the values (the cylinder's rod < bore, ...), naming ``NAME.KEY``.

        Parameters
        ----------
        values : mapping
            ``{key: value [SI]}`` of the section's parameters (its load's included).
        """
        if self.opt["compensator"] == "pre" and not values.get("compensator_setting", 1.0) > 0:
            raise LspumpError(
                f"parameter {self.name}.compensator_setting = "
                f"{values.get('compensator_setting'):g} Pa must be > 0 with a pre compensator "
                "(it holds the metering drop at this value: 0 passes no flow)",
                argument=f"{self.name}.compensator_setting",
                value=values.get("compensator_setting"),
                valid="> 0 Pa",
            )
        chk = getattr(self.load, "check_values", None)
        if chk is not None:
            chk(values)

    def initial(self, k, c):
        return self.load.initial(k, c)

    def guess(self, k, c, p):
        return self.load.guess(k, c, p)

    # ------------------------------------------------------------ equations
    def defined_nodes(self, ctx: Context) -> None:
        self.load.defined_nodes(ctx)
        ctx.define(self.ls_node, ctx.p(self.load_node))  # (V14)

    def _add(self, ctx: Context, node: str, q) -> None:
        ctx.add_flow(node, q, source=self._tag)

    def flows(self, ctx: Context) -> None:
        c, ops = ctx.c, ctx.ops
        k = _own(ctx)
        area = ctx.u[self.input_name("area")] if self.opt["area_input"] else k.area
        p_in, p_a = ctx.p(self.ports["in"]), ctx.p(self.load_node)
        comp, check = self.opt["compensator"], self.opt["check"]
        cr = k.check_cracking if check else 0.0
        if comp == "post":
            p_m = ctx.p(self.lsh_node) + k.compensator_setting  # (V13)
            d_up = p_in - p_m
            dpm = _softplus(d_up - cr, k.check_width, ops)
            gate = _gate(d_up, k.check_width, ops)
        elif check:
            p_m = p_a
            dpm = _softplus(p_in - p_a - cr, k.check_width, ops)  # (V10)
            gate = _gate(p_in - p_a, k.check_width, ops)
        else:
            p_m = p_a
            dpm = p_in - p_a
            gate = 1.0
        if comp == "pre":  # (V11)
            ds, wc = k.compensator_setting, k.compensator_width
            dpm = dpm * ds / smooth_max(ops.sqrt(dpm * dpm + wc * wc), ds, wc, ops)
        q = k.discharge_coefficient * area * _orifice(dpm, c, ops) * gate  # (V9)
        ctx.add_flow(self.ports["in"], -q)
        self._add(ctx, self.load_node, q)
        self.load.flows(ctx)
        n = self.name
        ctx.outputs.update({f"{n}.q": q, f"{n}.dp_meter": dpm, f"{n}.p_m": p_m})
        ctx.s.update(sec_q=q, sec_pin=p_in)

    def rates(self, ctx: Context) -> None:
        # (V15) the LS-line flow drawn through the shuttle network, this section's share
        prefix = f"{LS_SHARE_PREFIX}{self.ls_node}->"
        q_ls = 0.0
        for key in list(ctx.outputs):
            if key.startswith(prefix):
                out_node = key[len(prefix) : -1]
                drawn = ctx.inflow(out_node)
                q_ls = q_ls + ctx.outputs[key] * drawn
        if not isinstance(q_ls, float) or q_ls != 0.0:
            self._add(ctx, self.load_node, q_ls)
        ctx.s["sec_qls"] = q_ls
        ctx.outputs[f"{self.name}.q_ls"] = q_ls
        self.load.rates(ctx)

    def power(self, ctx: Context) -> dict[str, Any]:
        """The valve part's terms plus the load's [W]: port_in = p_in q + p_A q_LS (the inlet
        and the LS flow taken at the LS port); loss.metering = (p_in − p_A) q (metering,
        compensator and check together)."""
        s = ctx.s
        p_a = ctx.p(self.load_node)
        q = s["sec_q"]
        throttle = (s["sec_pin"] - p_a) * q
        out: dict[str, Any] = dict(self.load.power(ctx))
        # the load's port_in is p_A (q + q_ls); the valve part adds (p_in − p_A) q
        out["port_in"] = out.get("port_in", 0.0) + throttle
        out["loss"] = out.get("loss", 0.0) + throttle
        out["loss.metering"] = throttle
        out.setdefault("stored", 0.0)
        out.setdefault("useful", 0.0)
        return out


for _cls in (PressureCutoff, Shuttle, Section):
    register(_cls)
