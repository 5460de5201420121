"""Line components of an LS system: the LS signal line with its damping nozzle and bleed
(``ls_line``), the hose from the pump to the valve block (``hose``) and the pump-line relief
valve (``relief``) (docs/components.md, tags (C1) .. (C17)).

Sources of the equations:

* Merritt, H. E. (1967) *Hydraulic Control Systems*, Wiley: Ch. 2 (bulk modulus; the
  effective bulk modulus of a liquid in a compliant container, 1/β_e = 1/β + 1/β_c, with the
  thin-walled tube β_c = E t / D), Ch. 3 (sharp-edged orifice flow; laminar flow in a tube,
  Hagen-Poiseuille; the continuity equation of a compressible volume, dp/dt = β/V · net
  inflow).
* Manring, N. D. (2005) *Hydraulic Control Systems*, Wiley: Ch. 2 (fluid properties: bulk
  modulus, viscosity), Ch. 3 (fluid mechanics: orifice and laminar flow, control volumes).
* Krus, P., Weddfelt, K., Palmberg, J.-O. (1994) "Fast pipeline models for simulation of
  hydraulic systems", ASME J. Dyn. Syst. Meas. Control 116: lumped (N-segment) line models,
  laminar resistance and inertance per segment.
* Wu, D., Burton, R., Schoenau, G., Bitner, D. (2002) "Establishing operating points for a
  linearized model of a load sensing system", Int. J. Fluid Power 3(2) (LS pump stability):
  the LS signal line as a volume fed through an orifice from the highest load pressure, with
  a bleed to tank; the damping nozzle and the bleed are the classic cause and cure of LS
  hunting.

The orifices use the thesis's regularised sharp-edged law (Eq. 2 with reconciliation R10: the
flow is laminar, linear in Δp, within ``dp_laminar`` of zero) with each component's own
discharge coefficient; the pressure floor of R10 (:func:`~.orifices.floored`) keeps every
volume's pressure above ``P_tank − band``.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from ...errors import LspumpError
from .base import TANK, Component, Context, OptionSpec, ParamSpec, StateSpec, plus, register
from .orifices import floored

__all__ = ["LsLine", "Hose", "Relief", "orifice_cd"]


def orifice_cd(area, cd, dp, c, ops):
    """Sharp-edged orifice flow with a given discharge coefficient, regularised as the
    thesis's Eq. 2 with reconciliation R10 (Merritt 1967 Ch. 3):
    q = C_d A sqrt(2/ρ) Δp (Δp² + Δp_l²)^(-1/4) [m³/s]; turbulent (∝ sqrt|Δp|) for
    |Δp| >> Δp_l, laminar (slope C_d A sqrt(2/ρ)/sqrt(Δp_l)) for |Δp| << Δp_l.

    Parameters
    ----------
    area : value
        Opening area A [m²].
    cd : value
        Discharge coefficient C_d [-].
    dp : value
        Pressure difference upstream − downstream Δp [Pa].
    c : namespace
        Legacy constants (``s2r`` = sqrt(2/ρ) [√(m³/kg)], ``dp_lam`` = Δp_l [Pa]).
    ops : namespace
        Math back end.
    """
    return area * cd * c.s2r * dp / ops.sqrt(ops.sqrt(dp * dp + c.dp_lam * c.dp_lam))


def _need_positive(name: str, key: str, value: float, why: str) -> None:
    if not value > 0.0:
        raise LspumpError(
            f"parameter {name}.{key} = {value:g} m must be > 0 {why}",
            argument=f"{name}.{key}",
            value=value,
            valid="> 0",
        )


# ====================================================================== LS line


class LsLine(Component):
    """The LS signal line from the highest load pressure to the pump's LS port: a damping nozzle
    at the load end, the line's volume (one lumped volume, or N segments joined by laminar
    resistances) and a bleed orifice from the pump end to tank. The pump's PDFCV senses the
    pressure at the pump end (port ``b``, owned by the line).

    Equations (docs/components.md (C1)-(C6)); ``N`` = option ``segments``, ``p_a`` the pressure
    at port ``a``, ``p_1 .. p_N`` the states (``p`` when N = 1), ``p_N`` the pump end:

    * (C1) nozzle: q_n = C_d A_n sqrt(2/ρ) φ(p_a − p_1), A_n = π d_n²/4, φ the regularised
      sqrt of Eq. 2 / R10 (:func:`orifice_cd`; Merritt 1967 Ch. 3);
    * (C2) bleed: q_b = C_d A_b sqrt(2/ρ) φ(p_N − P_tank), A_b = π d_b²/4 (d_b = 0: no bleed);
    * (C3) volumes: without ``length`` and ``inner_diameter`` the one volume is ``volume``;
      with them the line holds V_line = π d²/4 · L, the segments V_i = V_line / N and the pump
      end adds ``volume`` (the PDFCV spring chamber): V_N = V_line / N + volume;
    * (C4) laminar resistance between segment centres i and i + 1 (a distance L/N apart;
      Hagen-Poiseuille, Merritt 1967 Ch. 3): q_i,i+1 = (p_i − p_i+1) / R,
      R = 128 μ (L/N) / (π d⁴), μ = ρ ν; the half segments at the two ends add no resistance
      (the nozzle dominates the load end, the spring chamber is the pump end);
    * (C5) pressure-rise rate of each volume (Merritt 1967 Ch. 3, Manring 2005):
      dp_i/dt = β / V_i · (inflow − outflow), with the pressure floor of R10;
    * (C6) steady state (N = 1, turbulent regime, same C_d): q_n = q_b gives the divider
      p = (A_n² p_a + A_b² P_tank) / (A_n² + A_b²); zero bleed: p = p_a. Small-signal pole of
      the line with the load pressure held: s = −(β/V)(∂q_n/∂p + ∂q_b/∂p) (Wu et al. 2002:
      the LS line as a first-order lag of the load pressure).

    Outputs: ``NAME.q_nozzle``, ``NAME.q_bleed`` [m³/s]. No switching surfaces (smooth).
    Simplified: the flow displaced by the PDFCV spool into its spring chamber is not fed to
    the line (the pump component does not put it into its LS node); the line is lumped (no
    wave propagation, Krus et al. 1994 for when that matters: lines longer than about a tenth
    of the wavelength at the frequency of interest).

    Parameters
    ----------
    name : str
        Component name (``ls_line``).
    options : mapping
        ``{"segments": N}`` (whole number >= 1, default 1).
    ports : mapping
        ``{"a": load-side node, "b": pump-side node}`` (``"LSH"``/``"L"`` and ``"LS"``).
    """

    type = "ls_line"
    description = "LS signal line: damping nozzle, line volume (N segments), bleed to tank"
    port_names = ("a", "b")
    references = (
        "Merritt 1967 Ch. 3; Manring 2005; Krus, Weddfelt, Palmberg 1994; "
        "Wu, Burton, Schoenau, Bitner 2002 (LS line, damping orifice and bleed)"
    )
    options = (
        OptionSpec("segments", 1, None, (1, 64), "lumped volumes of the line (laminar R between)"),
    )
    parameters = (
        ParamSpec(
            "volume",
            "m^3",
            "LS line and spring-chamber volume (with length and "
            "inner_diameter: the spring chamber only)",
            (0.0, 1e-2),
            (1e-7, 1e-3),
            None,
            "system file (required)",
            lo_open=True,
        ),
        ParamSpec(
            "nozzle_diameter",
            "m",
            "damping nozzle at the load end (sharp-edged)",
            (0.0, 0.05),
            (2e-4, 3e-3),
            None,
            "system file (required)",
            lo_open=True,
        ),
        ParamSpec(
            "bleed_diameter",
            "m",
            "bleed orifice from the pump end to tank (0: none)",
            (0.0, 0.05),
            (0.0, 1.5e-3),
            None,
            "system file (required)",
        ),
        ParamSpec(
            "discharge_coefficient",
            "-",
            "discharge coefficient of nozzle and bleed",
            (0.0, 1.0),
            (0.6, 0.8),
            0.7,
            "Merritt 1967 Ch. 3: sharp-edged orifice ≈ 0.6-0.7",
            lo_open=True,
        ),
        ParamSpec(
            "length",
            "m",
            "line length (0: not given, the line is `volume`)",
            (0.0, 100.0),
            (0.0, 10.0),
            0.0,
            "system file (optional)",
        ),
        ParamSpec(
            "inner_diameter",
            "m",
            "line inner diameter (0: not given)",
            (0.0, 0.1),
            (0.0, 0.02),
            0.0,
            "system file (optional)",
        ),
    )

    # ------------------------------------------------------------- declarations
    @property
    def n_seg(self) -> int:
        """Number of lumped volumes N."""
        return int(self.opt["segments"])

    def _names(self) -> list[str]:
        n = self.n_seg
        return ["p"] if n == 1 else [f"p{i}" for i in range(1, n + 1)]

    def states(self):
        n = self.n_seg
        return tuple(
            StateSpec(
                s,
                "Pa",
                1e6,
                "LS line pressure (pump end)"
                if i == n - 1
                else f"LS line pressure, segment {i + 1} of {n}",
            )
            for i, s in enumerate(self._names())
        )

    def owned_nodes(self):
        return {self.ports["b"]: self._names()[-1]}

    def check_values(self, k: Mapping[str, float]) -> None:
        """Value checks across keys (a line of N > 1 segments needs its length and diameter).

        Parameters
        ----------
        k : mapping
            ``{key: value [SI]}`` of the component's parameters.
        """
        given = [k["length"] > 0.0, k["inner_diameter"] > 0.0]
        if self.n_seg > 1 or any(given):
            why = (
                f"with segments = {self.n_seg} (the laminar resistance between segments)"
                if self.n_seg > 1
                else "when the other of length / inner_diameter is given"
            )
            _need_positive(self.name, "length", k["length"], why)
            _need_positive(self.name, "inner_diameter", k["inner_diameter"], why)

    def _volumes(self, k, ops):
        """(V_1 .. V_N) [m³] (C3)."""
        n = self.n_seg
        v_line = 0.25 * math.pi * k.inner_diameter * k.inner_diameter * k.length
        if n == 1:
            return [k.volume + v_line]
        seg = v_line / n
        return [seg] * (n - 1) + [seg + k.volume]

    # ------------------------------------------------------------- equations
    def flows(self, ctx: Context) -> None:
        """Phase 1: nozzle, bleed and segment flows (C1, C2, C4).

        Parameters
        ----------
        ctx : Context
            The evaluation context.
        """
        c, ops, x = ctx.c, ctx.ops, ctx.x
        k: Any = ctx.k
        p = [x[s] for s in self._names()]
        p_a = ctx.p(self.ports["a"])
        area_n = 0.25 * math.pi * k.nozzle_diameter * k.nozzle_diameter
        area_b = 0.25 * math.pi * k.bleed_diameter * k.bleed_diameter
        q_n = orifice_cd(area_n, k.discharge_coefficient, p_a - p[0], c, ops)
        q_b = orifice_cd(area_b, k.discharge_coefficient, p[-1] - c.P_tank, c, ops)
        q_seg = []
        if self.n_seg > 1:
            d = k.inner_diameter
            # conductance 1/R of one segment, R = 128 μ (L/N) / (π d⁴) (C4)
            g = math.pi * d * d * d * d * self.n_seg / (128.0 * c.rho * c.nu * k.length)
            q_seg = [g * (p[i] - p[i + 1]) for i in range(self.n_seg - 1)]
        ctx.add_flow(self.ports["a"], -q_n)
        ctx.add_flow(TANK, q_b)
        ctx.s.update(q_n=q_n, q_b=q_b, q_seg=q_seg, p_a=p_a)
        ctx.outputs[f"{self.name}.q_nozzle"] = q_n
        ctx.outputs[f"{self.name}.q_bleed"] = q_b

    def rates(self, ctx: Context) -> None:
        """Phase 2: pressure-rise rates of the segments (C5).

        Parameters
        ----------
        ctx : Context
            The evaluation context.
        """
        c, ops, x, s = ctx.c, ctx.ops, ctx.x, ctx.s
        k: Any = ctx.k
        names = self._names()
        vols = self._volumes(k, ops)
        inflow = [s["q_n"]] + list(s["q_seg"])  # into segment i
        outflow = list(s["q_seg"]) + [s["q_b"]]  # out of segment i
        ext = ctx.external_inflow(self.ports["b"])
        for i, name in enumerate(names):
            net = inflow[i] - outflow[i]
            if i == len(names) - 1:
                net = plus(net, ext)
            ctx.rates[name] = floored(c.beta / vols[i] * net, x[name], c, ops)

    def power(self, ctx: Context) -> dict[str, Any]:
        """Power terms [W]: port_in (at a, b and the bleed's tank), stored (compressibility),
        loss (nozzle, bleed, laminar resistances).

        Parameters
        ----------
        ctx : Context
            The evaluation context (after both phases).
        """
        c, ops, x, s = ctx.c, ctx.ops, ctx.x, ctx.s
        k: Any = ctx.k
        names = self._names()
        p = [x[n] for n in names]
        vols = self._volumes(k, ops)
        ext = ctx.external_inflow(self.ports["b"])
        ext = 0.0 if ext is None else ext
        q_n, q_b, q_seg = s["q_n"], s["q_b"], s["q_seg"]
        port_in = s["p_a"] * q_n + p[-1] * ext - c.P_tank * q_b
        stored = 0.0
        for i, n in enumerate(names):
            stored = stored + vols[i] / c.beta * p[i] * ctx.rates[n]
        loss_n = (s["p_a"] - p[0]) * q_n
        loss_b = (p[-1] - c.P_tank) * q_b
        loss_r = 0.0
        for i, q in enumerate(q_seg):
            loss_r = loss_r + (p[i] - p[i + 1]) * q
        return {
            "port_in": port_in,
            "stored": stored,
            "loss": loss_n + loss_b + loss_r,
            "useful": 0.0,
            "loss.nozzle": loss_n,
            "loss.bleed": loss_b,
            "loss.line": loss_r,
        }

    # ------------------------------------------------------------- starting points
    def initial(self, k, c):
        """At rest: every segment at 0 Pa (checks the values across keys first).

        Parameters
        ----------
        k : mapping
            Own parameter values [SI].
        c : mapping
            Legacy constants [SI].
        """
        self.check_values(k)
        return {}

    def guess(self, k, c, p):
        """Steady state for the node pressures ``p``: the turbulent divider (C6) at the pump
        end, the bleed flow's laminar drop along the segments.

        Parameters
        ----------
        k : mapping
            Own parameter values [SI].
        c : mapping
            Legacy constants [SI].
        p : mapping
            ``{node: pressure [Pa]}`` estimates.
        """
        self.check_values(k)
        p_t = float(c["P_tank"])
        p_a = float(p.get(self.ports["a"], p.get("P", 0.0)))
        an2 = k["nozzle_diameter"] ** 4
        ab2 = k["bleed_diameter"] ** 4
        p_end = (an2 * p_a + ab2 * p_t) / (an2 + ab2)
        names = self._names()
        if len(names) == 1:
            return {"p": float(p_end)}
        cd = k["discharge_coefficient"]
        area_b = 0.25 * math.pi * k["bleed_diameter"] ** 2
        q_b = cd * area_b * math.sqrt(2.0 / c["rho"] * max(p_end - p_t, 0.0))
        d = k["inner_diameter"]
        r_seg = 128.0 * c["rho"] * c["nu"] * k["length"] / self.n_seg / (math.pi * d**4)
        n = len(names)
        return {name: float(p_end + (n - 1 - i) * r_seg * q_b) for i, name in enumerate(names)}


# ====================================================================== hose


class Hose(Component):
    """A hose (or tube) from the pump to the valve block: N lumped segments, each with the
    compliance of its oil and wall, a laminar resistance and (optionally) the inertance of its
    oil column.

    Equations (docs/components.md (C7)-(C12)); ``N`` = option ``segments``, D the inner
    diameter, L the length, p_0 = p_a (the pump's discharge), p_1 .. p_N the segment pressures
    (p_N the valve block, port ``b``, owned), q_i the flow from segment i − 1 into i:

    * (C7) effective bulk modulus, oil in a thin-walled elastic tube (Merritt 1967 Ch. 2,
      without entrained air; Manring 2005): 1/β_e = 1/β + 1/β_c,
      β_c = E t / D (hoop strain of a thin wall: dV/V = D dp / (E t));
    * (C8) segment volume V = (π D²/4) L / N;
    * (C9) laminar resistance per segment (Hagen-Poiseuille, Merritt 1967 Ch. 3):
      R = 128 μ (L/N) / (π D⁴), μ = ρ ν;
    * (C10) inertance per segment (Krus et al. 1994): I = ρ (L/N) / A,
      A = π D²/4;
    * (C11) flows: resistance only, q_i = (p_i−1 − p_i) / R (algebraic); with inertance,
      q_i are states: I dq_i/dt = p_i−1 − p_i − R q_i (R = 0 with ``resistance = false``);
    * (C12) dp_i/dt = β_e / V · (q_i − q_i+1), q_N+1 the flow the valve block draws (the other
      components' outflow from node ``b``), with the pressure floor of R10.
      Steady state: p_a − p_N = N R q = 128 μ L q / (π D⁴).

    With both options off nothing lies between the pump and the hose volume: refused (add
    the hose's volume to ``V_pd`` instead). Simplified: laminar friction at every flow
    (turbulent hose flow, Re > ~2300, has a larger drop); no wave propagation beyond the
    lumping; the wall's own mass and damping are left out.

    Parameters
    ----------
    name : str
        Component name (``hose``).
    options : mapping
        ``segments`` (whole number >= 1), ``inertance`` (bool, default false), ``resistance``
        (bool, default true).
    ports : mapping
        ``{"a": pump node, "b": valve-block node}`` (``"P"`` and ``"VB"``).
    """

    type = "hose"
    description = "pump-to-valve-block hose: N segments, wall compliance, laminar R, inertance"
    port_names = ("a", "b")
    references = "Merritt 1967 Ch. 2-3; Manring 2005; Krus, Weddfelt, Palmberg 1994"
    options = (
        OptionSpec("segments", 1, None, (1, 64), "lumped segments"),
        OptionSpec("inertance", False, (True, False), description="flow states with inertance"),
        OptionSpec("resistance", True, (True, False), description="laminar resistance"),
    )
    parameters = (
        ParamSpec(
            "length",
            "m",
            "hose length",
            (0.0, 100.0),
            (0.2, 20.0),
            None,
            "system file (required)",
            lo_open=True,
        ),
        ParamSpec(
            "inner_diameter",
            "m",
            "hose inner diameter",
            (0.0, 0.2),
            (4e-3, 0.05),
            None,
            "system file (required)",
            lo_open=True,
        ),
        ParamSpec(
            "wall_modulus",
            "Pa",
            "effective elastic modulus E of the hose wall",
            (0.0, 1e12),
            (5e8, 2.2e11),
            2.5e9,
            "lspump choice: β_c = E t/D ≈ 1 GPa for a 1/2-inch braided hose with t = 5 mm "
            "(hoses lower the effective bulk modulus markedly, Merritt 1967 Ch. 2); steel "
            "tube: E = 2.1e11 Pa",
            lo_open=True,
        ),
        ParamSpec(
            "wall_thickness",
            "m",
            "hose wall thickness t",
            (0.0, 0.1),
            (5e-4, 0.02),
            5e-3,
            "lspump choice (with wall_modulus)",
            lo_open=True,
        ),
    )

    def __init__(self, name: str, options: Mapping[str, Any], ports: Mapping[str, str]):
        super().__init__(name, options, ports)
        if not self.opt["inertance"] and not self.opt["resistance"]:
            raise LspumpError(
                f"component {name} (hose): inertance and resistance are both off, so nothing "
                "lies between the pump and the hose's volume: set resistance = true or "
                "inertance = true, or leave the hose out and add its volume (π D²/4 · L) to "
                "the pump's discharge volume V_pd instead",
                argument=f"{name}.resistance",
                value=False,
                valid="resistance = true or inertance = true",
            )

    @property
    def n_seg(self) -> int:
        """Number of segments N."""
        return int(self.opt["segments"])

    def _p_names(self) -> list[str]:
        return [f"p{i}" for i in range(1, self.n_seg + 1)]

    def _q_names(self) -> list[str]:
        return [f"q{i}" for i in range(1, self.n_seg + 1)] if self.opt["inertance"] else []

    def states(self):
        n = self.n_seg
        ps = tuple(
            StateSpec(
                s,
                "Pa",
                1e6,
                "hose pressure at the valve block"
                if i == n - 1
                else f"hose pressure, segment {i + 1} of {n}",
            )
            for i, s in enumerate(self._p_names())
        )
        qs = tuple(
            StateSpec(s, "m^3/s", 1e-4, f"hose flow into segment {i + 1} of {n}")
            for i, s in enumerate(self._q_names())
        )
        return ps + qs

    def owned_nodes(self):
        return {self.ports["b"]: self._p_names()[-1]}

    def _terms(self, k, c):
        """(β_e [Pa], V [m³], R [Pa s/m³], I [kg/m⁴]) per segment (C7-C10)."""
        d, n = k.inner_diameter, self.n_seg
        area = 0.25 * math.pi * d * d
        seg = k.length / n
        beta_e = 1.0 / (1.0 / c.beta + d / (k.wall_modulus * k.wall_thickness))
        vol = area * seg
        res = 128.0 * c.rho * c.nu * seg / (math.pi * d * d * d * d)
        inert = c.rho * seg / area
        return beta_e, vol, res, inert

    def flows(self, ctx: Context) -> None:
        """Phase 1: the segment flows (C11) and the flow drawn from port a.

        Parameters
        ----------
        ctx : Context
            The evaluation context.
        """
        c, x = ctx.c, ctx.x
        k: Any = ctx.k
        _, _, res, _ = self._terms(k, c)
        p = [ctx.p(self.ports["a"])] + [x[s] for s in self._p_names()]
        if self.opt["inertance"]:
            q = [x[s] for s in self._q_names()]
        else:
            q = [(p[i] - p[i + 1]) / res for i in range(self.n_seg)]
        ctx.add_flow(self.ports["a"], -q[0])
        ctx.s.update(p=p, q=q)
        ctx.outputs[f"{self.name}.q_in"] = q[0]

    def rates(self, ctx: Context) -> None:
        """Phase 2: pressure rates (C12) and, with inertance, flow rates (C11).

        Parameters
        ----------
        ctx : Context
            The evaluation context.
        """
        c, ops, s = ctx.c, ctx.ops, ctx.s
        k: Any = ctx.k
        beta_e, vol, res, inert = self._terms(k, c)
        p, q = s["p"], s["q"]
        n = self.n_seg
        ext = ctx.external_inflow(self.ports["b"])
        for i, name in enumerate(self._p_names()):
            net = q[i] - q[i + 1] if i < n - 1 else plus(q[i], ext)
            ctx.rates[name] = floored(beta_e / vol * net, p[i + 1], c, ops)
        for i, name in enumerate(self._q_names()):
            drive = p[i] - p[i + 1]
            if self.opt["resistance"]:
                drive = drive - res * q[i]
            ctx.rates[name] = drive / inert

    def power(self, ctx: Context) -> dict[str, Any]:
        """Power terms [W]: port_in at a and b, stored (compressibility with β_e, kinetic
        energy of the oil columns), loss (laminar friction).

        Parameters
        ----------
        ctx : Context
            The evaluation context (after both phases).
        """
        c, s = ctx.c, ctx.s
        k: Any = ctx.k
        beta_e, vol, res, inert = self._terms(k, c)
        p, q = s["p"], s["q"]
        ext = ctx.external_inflow(self.ports["b"])
        ext = 0.0 if ext is None else ext
        stored = 0.0
        for i, name in enumerate(self._p_names()):
            stored = stored + vol / beta_e * p[i + 1] * ctx.rates[name]
        for i, name in enumerate(self._q_names()):
            stored = stored + inert * q[i] * ctx.rates[name]
        loss = 0.0
        if self.opt["resistance"]:
            for qi in q:
                loss = loss + res * qi * qi
        return {"port_in": p[0] * q[0] + p[-1] * ext, "stored": stored, "loss": loss, "useful": 0.0}

    def guess(self, k, c, p):
        """Steady state for the node pressures ``p``: every segment at the pump's pressure,
        no flow.

        Parameters
        ----------
        k : mapping
            Own parameter values [SI].
        c : mapping
            Legacy constants [SI].
        p : mapping
            ``{node: pressure [Pa]}`` estimates.
        """
        p_a = float(p.get(self.ports["a"], 0.0))
        return {**{n: p_a for n in self._p_names()}, **{n: 0.0 for n in self._q_names()}}


# ====================================================================== relief
def _ramp(x, w, ops):
    """max(x, 0) with a C¹ quadratic corner over |x| < w (C14) [Pa]: 0 for x <= −w,
    (x + w)²/(4 w) between, x for x >= w."""
    mid = (x + w) * (x + w) / (4.0 * w)
    return ops.where(x >= w, x, ops.where(x <= -w, 0.0 * x, mid))


class Relief(Component):
    """A pump-line pressure-relief valve from port ``a`` (the pump line) to ``b`` (tank):
    closed below its cracking pressure, a linear pressure-flow characteristic above it, with
    an optional first-order lag of the flow (the poppet's dynamics reduced to a time constant).

    Equations (docs/components.md (C13)-(C17)), Δp = p_a − p_b:

    * (C13) static flow q_s = r(Δp − p_cr) / G, G the ``gradient`` (pressure rise per flow
      above cracking: the pressure override of the valve's Δp-q curve linearised, the form
      in which a relief valve's catalogue characteristic is given);
    * (C14) r(x) = max(x, 0) with a C¹ quadratic corner of half-width w = ``smoothing``:
      r = 0 for x <= −w, (x + w)²/(4 w) for |x| < w, x for x >= w; so q_s >= 0 always,
      exactly 0 below p_cr − w, exactly (Δp − p_cr)/G above p_cr + w, and at most w/(4 G)
      from the sharp ramp (at x = 0);
    * (C15) without lag: q = q_s; (C16) with ``lag``: τ dq/dt = q_s − q (q a state; q >= 0
      whenever it starts >= 0);
    * (C17) the flow leaves a and enters b; loss = Δp q.

    Simplified: no hysteresis, no poppet mass or seat stop, the characteristic is linear above
    cracking (a real valve's override curve bends).

    Parameters
    ----------
    name : str
        Component name (``relief``).
    options : mapping
        ``{"lag": bool}`` (default false).
    ports : mapping
        ``{"a": pump node, "b": tank node}`` (``"P"`` and ``"T"``).
    """

    type = "relief"
    description = "pump-line relief valve: cracking pressure, pressure-flow gradient, lag"
    port_names = ("a", "b")
    references = "relief valve Δp-q characteristic linearised above cracking (catalogue form)"
    options = (OptionSpec("lag", False, (True, False), description="first-order lag of the flow"),)
    parameters = (
        ParamSpec(
            "cracking_pressure",
            "Pa",
            "cracking pressure p_cr",
            (0.0, 1e8),
            (5e6, 4.5e7),
            None,
            "system file (required)",
            lo_open=True,
        ),
        ParamSpec(
            "gradient",
            "Pa s/m^3",
            "pressure rise per flow above cracking G",
            (0.0, 1e14),
            (1e7, 1e10),
            1e6 / (100e-3 / 60.0),
            "lspump default: 10 bar at 100 L/min (a direct-acting relief valve's "
            "override, order of catalogue curves)",
            lo_open=True,
        ),
        ParamSpec(
            "time_constant",
            "s",
            "time constant τ of the flow lag (option lag)",
            (0.0, 10.0),
            (1e-4, 5e-2),
            2e-3,
            "lspump default: a few ms, the order of a direct poppet's response",
            lo_open=True,
        ),
        ParamSpec(
            "smoothing",
            "Pa",
            "half-width w of the smoothed corner at cracking",
            (0.0, 1e7),
            (1e3, 5e5),
            1e5,
            "lspump choice (1 bar)",
            lo_open=True,
        ),
    )

    def states(self):
        if self.opt["lag"]:
            return (StateSpec("q", "m^3/s", 1e-4, "relief valve flow"),)
        return ()

    def _static(self, dp, k, ops):
        return _ramp(dp - k.cracking_pressure, k.smoothing, ops) / k.gradient

    def flows(self, ctx: Context) -> None:
        """Phase 1: the valve flow from a to b (C13-C16).

        Parameters
        ----------
        ctx : Context
            The evaluation context.
        """
        ops = ctx.ops
        k: Any = ctx.k
        p_a, p_b = ctx.p(self.ports["a"]), ctx.p(self.ports["b"])
        q_s = self._static(p_a - p_b, k, ops)
        q = ctx.x["q"] if self.opt["lag"] else q_s
        ctx.add_flow(self.ports["a"], -q)
        ctx.add_flow(self.ports["b"], q)
        ctx.s.update(q=q, q_s=q_s, p_a=p_a, p_b=p_b)
        ctx.outputs[f"{self.name}.q"] = q

    def rates(self, ctx: Context) -> None:
        """Phase 2: the lag's flow rate (C16).

        Parameters
        ----------
        ctx : Context
            The evaluation context.
        """
        if self.opt["lag"]:
            k: Any = ctx.k
            ctx.rates["q"] = (ctx.s["q_s"] - ctx.x["q"]) / k.time_constant

    def power(self, ctx: Context) -> dict[str, Any]:
        """Power terms [W]: port_in = (p_a − p_b) q, all of it throttling loss.

        Parameters
        ----------
        ctx : Context
            The evaluation context (after both phases).
        """
        s = ctx.s
        return {
            "port_in": s["p_a"] * s["q"] - s["p_b"] * s["q"],
            "stored": 0.0,
            "loss": (s["p_a"] - s["p_b"]) * s["q"],
            "useful": 0.0,
        }

    def guess(self, k, c, p):
        """The static flow at the node pressures ``p`` (with the lag), else nothing.

        Parameters
        ----------
        k : mapping
            Own parameter values [SI].
        c : mapping
            Legacy constants [SI].
        p : mapping
            ``{node: pressure [Pa]}`` estimates.
        """
        if not self.opt["lag"]:
            return {}
        from types import SimpleNamespace

        from .orifices import FLOAT

        p_a = float(p.get(self.ports["a"], 0.0))
        p_b = float(p.get(self.ports["b"], c.get("P_tank", 0.0)))
        return {"q": float(self._static(p_a - p_b, SimpleNamespace(**k), FLOAT))}


for _cls in (LsLine, Hose, Relief):
    register(_cls)
