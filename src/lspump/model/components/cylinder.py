"""A single-acting view of a hydraulic cylinder load: the cap-side chamber fed by a valve
section, a piston with mass, viscous and (smoothed) Coulomb friction, an external force and
penalty end stops (docs/components.md, equations (Y1)-(Y6)).

Equations (Merritt 1967, "Hydraulic Control Systems", Sec. 5.2 (valve-controlled piston: the
continuity equation of a chamber with a moving boundary) and Manring 2005, "Hydraulic Control
Systems", Sec. 6 (actuator load models: mass, viscous and Coulomb friction)):

* (Y1) cap area A = π D²/4, annulus area A_r = π (D² − d²)/4 [m²];
* (Y2) chamber volume V = V_0 + A x [m³] (V_0 the dead volume: cap end plus line);
* (Y3) dp/dt = β/V · (q_in − A v)  (Merritt Eq. 5-22 for one chamber), with the pressure floor
  of reconciliation R10 (:func:`~lspump.model.components.orifices.floored`);
* (Y4) dx/dt = v;
* (Y5) m dv/dt = p A − p_T A_r − F − b v − F_c tanh(v/v_c) + F_stop  (Manring Sec. 6.2: the
  Coulomb friction smoothed with tanh over v_c so that the right-hand side stays smooth);
* (Y6) F_stop: penalty end stops at x = 0 and x = stroke
  (:func:`~lspump.model.components.orifices.stop_force`, stiffness k_s, damping
  2 ζ sqrt(k_s m)).

Simplification: the rod side vents to tank (p_T A_r); meter-out throttling and the rod-side
compressibility are not modelled (a meter-in, single-chamber load, as is usual for LS pump
studies where the pump sees only the meter-in side).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from ...errors import LspumpError
from .base import (
    TANK,
    Component,
    Context,
    InputSpec,
    ParamSpec,
    StateSpec,
    SurfaceSpec,
    register,
)
from .orifices import floored, stop_force

__all__ = ["Cylinder", "smooth_tanh", "stop_power", "CYLINDER_PARAMETERS"]

_TANH_CLAMP = 20.0  # tanh(20) = 1 − 8.5e-18: 1.0 in double precision


def _own(ctx: Context) -> Any:
    """The current component's own constants (``ctx.k``; set by the system for every call)."""
    return ctx.k


def smooth_tanh(z, ops):
    """tanh(z) written with ``exp`` for every back end (CasADi's exact derivative 1 at z = 0),
    the argument clamped to ±20 where tanh is ±1 to double precision (no overflow) [-].

    Parameters
    ----------
    z : value
        Argument [-].
    ops : namespace
        Math back end.
    """
    zc = ops.fmin(ops.fmax(z, -_TANH_CLAMP), _TANH_CLAMP)
    e = ops.exp(2.0 * zc)
    return (e - 1.0) / (e + 1.0)


def stop_power(pos, vel, lo, hi, k, cdamp, ops):
    """Energy terms of :func:`~lspump.model.components.orifices.stop_force` as
    ``(stored, loss)`` [W]: the contact spring stores k·δ²/2 (δ the penetration), so
    ``stored = k δ dδ/dt`` and ``loss = −F_stop·v − stored``. The loss is >= 0 in every case:
    c v² while the contact pushes, k δ |v| when the one-sided contact lets go (the spring's
    energy is then released into nothing: the penalty contact is inelastic there).

    Parameters
    ----------
    pos : value
        Position [m].
    vel : value
        Velocity [m/s].
    lo, hi : value
        Stop positions [m].
    k : value
        Contact stiffness [N/m].
    cdamp : value
        Contact damping [N s/m].
    ops : namespace
        Math back end.
    """
    f = stop_force(pos, vel, lo, hi, k, cdamp, ops)
    stored = ops.where(pos < lo, -k * (lo - pos) * vel, 0.0) + ops.where(
        pos > hi, k * (pos - hi) * vel, 0.0
    )
    return stored, -f * vel - stored


def _p(key, unit, desc, physical, typical, default, source, lo_open=False):
    return ParamSpec(key, unit, desc, physical, typical, default, source, lo_open)


#: The cylinder's parameters (also merged into a :class:`~lspump.model.components.valves.Section`
#: with a cylinder load).
CYLINDER_PARAMETERS = (
    _p(
        "bore",
        "m",
        "piston (cap) diameter D",
        (0.0, 2.0),
        (0.02, 0.4),
        None,
        "the machine's data (required)",
        True,
    ),
    _p(
        "rod",
        "m",
        "rod diameter d (< bore)",
        (0.0, 2.0),
        (0.01, 0.3),
        None,
        "the machine's data (required)",
    ),
    _p(
        "stroke",
        "m",
        "stroke (end stops at 0 and stroke)",
        (0.0, 20.0),
        (0.05, 5.0),
        None,
        "the machine's data (required)",
        True,
    ),
    _p(
        "mass",
        "kg",
        "moving mass referred to the rod (piston, rod, load)",
        (0.0, 1e6),
        (1.0, 5e4),
        None,
        "the machine's data (required)",
        True,
    ),
    _p(
        "dead_volume",
        "m^3",
        "cap-side volume at x = 0 (cap end and line from the valve)",
        (0.0, 1.0),
        (1e-6, 1e-2),
        1e-4,
        "assumed: 0.1 L (a short line and the cap end)",
        True,
    ),
    _p(
        "viscous",
        "N s/m",
        "viscous friction coefficient b",
        (0.0, 1e8),
        (0.0, 1e5),
        2000.0,
        "assumed; Manring 2005 Sec. 6.2 (viscous actuator friction)",
    ),
    _p(
        "coulomb",
        "N",
        "Coulomb (seal) friction force F_c",
        (0.0, 1e7),
        (0.0, 1e4),
        0.0,
        "assumed 0; Manring 2005 Sec. 6.2",
    ),
    _p(
        "coulomb_velocity",
        "m/s",
        "velocity v_c of the tanh smoothing of the Coulomb friction",
        (0.0, 10.0),
        (1e-5, 1e-1),
        1e-3,
        "lspump regularisation",
        True,
    ),
    _p(
        "force",
        "N",
        "external load force F (+ opposes extension), the input's default",
        (-1e8, 1e8),
        (-1e6, 1e6),
        0.0,
        "the machine's load",
    ),
    _p(
        "stop_stiffness",
        "N/m",
        "end-stop contact stiffness k_s",
        (0.0, 1e12),
        (1e6, 1e10),
        1e8,
        "lspump penalty contact (as the thesis's stops, R10)",
        True,
    ),
    _p(
        "stop_damping_ratio",
        "-",
        "end-stop damping ratio ζ (c = 2 ζ sqrt(k_s m))",
        (0.0, 100.0),
        (0.1, 10.0),
        1.0,
        "lspump penalty contact (as zeta_stop, R10)",
    ),
    _p(
        "initial_position",
        "m",
        "stroke position x at t = 0 and in trim (drift state)",
        (0.0, 20.0),
        (0.0, 5.0),
        0.0,
        "the run's start",
    ),
)


class Cylinder(Component):
    """A cylinder load fed at its cap side (Merritt 1967 Sec. 5.2; Manring 2005 Sec. 6):

    dp/dt = β/(V_0 + A x) (q_in − A v)  (Y3),  dx/dt = v  (Y4),
    m dv/dt = p A − p_T A_r − F − b v − F_c tanh(v/v_c) + F_stop  (Y5),

    A = π D²/4, A_r = π (D² − d²)/4 (Y1), F_stop the penalty stops at 0 and stroke (Y6). The rod
    side vents to tank (meter-out not modelled). States ``p`` [Pa] (the pressure of node
    ``a``, owned), ``x`` [m] (a drift state: free at an operating point), ``v`` [m/s]. Input
    ``NAME.force`` [N] (default the key ``force``). Outputs ``NAME.velocity``,
    ``NAME.position``, ``NAME.q_in``, ``NAME.F_friction``.

    Parameters
    ----------
    name : str
        Component name.
    options : mapping
        No options.
    ports : mapping
        ``{"a": node}``: the cap-side node (owned).
    """

    is_load = True
    type = "cylinder"
    description = "cylinder load: cap chamber, mass, viscous and Coulomb friction, end stops"
    port_names = ("a",)
    parameters = CYLINDER_PARAMETERS
    references = "Merritt 1967 Sec. 5.2; Manring 2005 Sec. 6; docs/components.md (Y1)-(Y6)"

    def states(self):
        return (
            StateSpec("p", "Pa", 1e6, "cylinder cap-side pressure"),
            StateSpec("x", "m", 0.1, "cylinder position", drift=True),
            StateSpec("v", "m/s", 0.1, "cylinder velocity"),
        )

    def inputs(self):
        return (
            InputSpec(
                "force", "N", "external load force (+ opposes extension)", "force", (-1e8, 1e8)
            ),
        )

    def owned_nodes(self):
        return {self.ports["a"]: "p"}

    def surfaces(self):
        return (
            SurfaceSpec("x", f"{self.name}.x=0", level=0.0, contact=f"{self.name}.retracted"),
            SurfaceSpec(
                "x",
                f"{self.name}.x=stroke",
                level_constant="stroke",
                contact=f"{self.name}.extended",
                side="above",
            ),
        )

    def check_values(self, values: Mapping[str, float]) -> None:
        """Cross-checks of the values [SI] beyond each key's range: rod < bore, initial
        position within the stroke (an error naming ``NAME.KEY``).

        Parameters
        ----------
        values : mapping
            ``{key: value [SI]}`` of the component's parameters.
        """
        bore, rod = values.get("bore"), values.get("rod")
        if bore is not None and rod is not None and not rod < bore:
            raise LspumpError(
                f"parameter {self.name}.rod = {rod:g} m must be smaller than "
                f"{self.name}.bore = {bore:g} m",
                argument=f"{self.name}.rod",
                value=rod,
                valid=f"0 .. {bore:g} m",
            )
        x0, stroke = values.get("initial_position"), values.get("stroke")
        if x0 is not None and stroke is not None and x0 > stroke:
            raise LspumpError(
                f"parameter {self.name}.initial_position = {x0:g} m is beyond "
                f"{self.name}.stroke = {stroke:g} m",
                argument=f"{self.name}.initial_position",
                value=x0,
                valid=f"0 .. {stroke:g} m",
            )

    # ----------------------------------------------------------------- helpers
    @staticmethod
    def _areas(k):
        a_cap = math.pi / 4.0 * k.bore * k.bore  # (Y1)
        a_rod = math.pi / 4.0 * (k.bore * k.bore - k.rod * k.rod)
        return a_cap, a_rod

    def initial(self, k, c):
        return {"p": float(c.get("P_tank", 0.0)), "x": float(k["initial_position"])}

    def guess(self, k, c, p):
        """Cap pressure from the static force balance at rest: p = (F + p_T A_r)/A (Y5)."""
        a_cap = math.pi / 4.0 * k["bore"] ** 2
        a_rod = math.pi / 4.0 * (k["bore"] ** 2 - k["rod"] ** 2)
        pt = float(c.get("P_tank", 0.0))
        return {"p": (k["force"] + pt * a_rod) / a_cap, "x": float(k["initial_position"]), "v": 0.0}

    # ----------------------------------------------------------------- equations
    def flows(self, ctx: Context) -> None:
        x = ctx.x
        k = _own(ctx)
        _, a_rod = self._areas(k)
        # the annulus vents to tank: its displaced flow goes into T (energy bookkeeping)
        ctx.add_flow(TANK, a_rod * x["v"])

    def rates(self, ctx: Context) -> None:
        c, ops, x = ctx.c, ctx.ops, ctx.x
        k = _own(ctx)
        p, pos, v = x["p"], x["x"], x["v"]
        a_cap, a_rod = self._areas(k)
        f_ext = ctx.u[self.input_name("force")]
        q_in = ctx.external_inflow(self.ports["a"])
        q_in = 0.0 if q_in is None else q_in
        # (Y2); a penetration of the full-stroke stop (pos < 0) never shrinks the chamber below
        # its dead volume (a positive volume whatever the contact force)
        vol = k.dead_volume + a_cap * ops.fmax(pos, 0.0)
        dp = floored(c.beta / vol * (q_in - a_cap * v), p, c, ops)  # (Y3)
        c_stop = 2.0 * k.stop_damping_ratio * ops.sqrt(k.stop_stiffness * k.mass)
        f_stop = stop_force(pos, v, 0.0, k.stroke, k.stop_stiffness, c_stop, ops)  # (Y6)
        f_fric = k.viscous * v + k.coulomb * smooth_tanh(v / k.coulomb_velocity, ops)
        p_t = ctx.p(TANK)
        dv = (p * a_cap - p_t * a_rod - f_ext - f_fric + f_stop) / k.mass  # (Y5)
        ctx.rates.update(p=dp, x=v, v=dv)  # (Y4)
        n = self.name
        ctx.outputs.update(
            {
                f"{n}.velocity": v,
                f"{n}.position": pos,
                f"{n}.q_in": q_in,
                f"{n}.F_friction": f_fric,
                f"{n}.F_stop": f_stop,
            }
        )
        ctx.s.update(cyl_vol=vol, cyl_fstop=f_stop, cyl_cstop=c_stop, cyl_qin=q_in)

    def power(self, ctx: Context) -> dict[str, Any]:
        """Energy terms [W]: port_in = p q_in − p_T A_r v; stored = V/β p dp/dt + m v dv/dt +
        contact spring; loss = b v² + F_c tanh(v/v_c) v + contact loss; useful = F v."""
        c, ops, x, s = ctx.c, ctx.ops, ctx.x, ctx.s
        k = _own(ctx)
        p, pos, v = x["p"], x["x"], x["v"]
        _, a_rod = self._areas(k)
        rp, rv = ctx.rates["p"], ctx.rates["v"]
        st_stop, loss_stop = stop_power(
            pos, v, 0.0, k.stroke, k.stop_stiffness, s["cyl_cstop"], ops
        )
        loss_visc = k.viscous * v * v
        loss_coul = k.coulomb * smooth_tanh(v / k.coulomb_velocity, ops) * v
        f_ext = ctx.u[self.input_name("force")]
        stored_fluid = s["cyl_vol"] / c.beta * p * rp
        stored_mass = k.mass * v * rv
        return {
            "port_in": p * s["cyl_qin"] - ctx.p(TANK) * a_rod * v,
            "stored": stored_fluid + stored_mass + st_stop,
            "loss": loss_visc + loss_coul + loss_stop,
            "useful": f_ext * v,
            "stored.fluid": stored_fluid,
            "stored.mass": stored_mass,
            "stored.stop": st_stop,
            "loss.viscous": loss_visc,
            "loss.coulomb": loss_coul,
            "loss.stop": loss_stop,
        }


register(Cylinder)
