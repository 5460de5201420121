"""The cylinder load (lspump.model.components.cylinder), alone and inside a section: the steady
state at constant force against the closed form (p = (F + b v + F_c tanh(v/v_c))/A, v = q/A
with q the metering orifice's flow), a simulation of the thesis pump with one cylinder
section reaching the velocity its margin sets, the exact Jacobian against central
differences (also at v = 0, where the smoothed Coulomb friction is steepest), the power
balance at random points and in stop contact, surfaces and bad values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from components.test_valves import (  # the shared circuit builders (tests/ is on the path)
    CYL,
    RHO,
    THESIS,
    check_jacobian,
    check_power,
    params,
    pump,
    section,
    shuttle,
    source,
    spec,
)
from scipy.optimize import brentq

import lspump.model.components.cylinder  # noqa: F401  (registers cylinder)
import lspump.model.components.valves  # noqa: F401  (registers section, shuttle)
from lspump.errors import LspumpError
from lspump.model import equations as model
from lspump.model.components.cylinder import Cylinder, smooth_tanh, stop_power
from lspump.model.components.orifices import FLOAT, stop_force
from lspump.model.system import ComponentSpec
from lspump.solve.simulation import simulate

A_CAP = math.pi / 4 * CYL["bore"] ** 2
A_ROD = math.pi / 4 * (CYL["bore"] ** 2 - CYL["rod"] ** 2)


def _steady_velocity(p_supply, force, area, b, fc, vc, p_cr):
    """v with A v = C_d A_m sqrt(2 (p_s − p − p_cr)/ρ) and p A = F + b v + F_c tanh(v/v_c)."""

    def resid(v):
        p = (force + b * v + fc * math.tanh(v / vc) + THESIS.P_tank * A_ROD) / A_CAP
        return A_CAP * v - 0.62 * area * math.sqrt(2 * max(p_supply - p - p_cr, 0.0) / RHO)

    return brentq(resid, 1e-9, 5.0, xtol=1e-14)


def test_tanh_and_stop_power_helpers():
    for z in (-50.0, -1.3, 0.0, 0.2, 7.0, 900.0):
        assert smooth_tanh(z, FLOAT) == pytest.approx(math.tanh(z), abs=1e-15)
    # contact pushing (c v² loss) and letting go (k δ |v| loss): both >= 0, balance exact
    k, c = 1e8, 1e4
    for pos, vel in ((-1e-4, -0.2), (-1e-4, 0.5), (1.0 + 1e-4, 0.2), (1.0 + 1e-4, -3.0)):
        stored, loss = stop_power(pos, vel, 0.0, 1.0, k, c, FLOAT)
        f = stop_force(pos, vel, 0.0, 1.0, k, c, FLOAT)
        assert loss >= 0.0
        assert -f * vel == pytest.approx(stored + loss, rel=1e-12)
        pen = -pos if pos < 0 else pos - 1.0
        assert stored == pytest.approx(k * pen * (-vel if pos < 0 else vel), rel=1e-12)


@pytest.mark.parametrize("coulomb", [0.0, 400.0])
def test_steady_state_at_constant_force_matches_closed_form(coulomb):
    """Supply at a constant pressure, a metering orifice with check, a cylinder at force F:
    the rates vanish at the closed-form (p, v) and a simulation from rest reaches it."""
    p_s, force, area, b = 100e5, 2e4, 2e-5, 2e4
    sec = section("boom", inlet="S", area=area, force=force, viscous=b, coulomb=coulomb)
    p = params(source("supply", "S", p_s), sec, shuttle(["boom"]))
    v = _steady_velocity(p_s, force, area, b, coulomb, 1e-3, 5e4)
    pc = (force + b * v + coulomb * math.tanh(v / 1e-3)) / A_CAP
    s = p.system
    assert s.state_names == ("boom.p", "boom.x", "boom.v")
    rates, out = s.equations(
        [pc, 0.3, v], list(model.default_inputs(p)), list(model.constants(p)), FLOAT
    )
    # dp/dt relative to β/V·q (the check's gate 1 − w²/Δp² leaves (1e4/49e5)² = 4e-6),
    # dv/dt relative to p A / m
    vol = 1e-4 + A_CAP * 0.3
    assert abs(rates[0]) <= 1e-5 * THESIS.beta / vol * A_CAP * v
    assert abs(rates[2]) <= 1e-6 * pc * A_CAP / CYL["mass"]
    assert out["boom.q"] == pytest.approx(A_CAP * v, rel=1e-5)  # v = q/A
    # the integrator reaches it from rest
    res = simulate(p, t_end=1.0)
    xf = res.x[-1]
    assert xf[2] == pytest.approx(v, rel=1e-4)
    assert xf[0] == pytest.approx(pc, rel=1e-4)
    assert xf[1] == pytest.approx(res.x[-101, 1] + v * 0.1, rel=1e-4)


def test_pump_with_one_cylinder_section_reaches_the_margin_velocity():
    """The thesis pump (margin 21 bar) with one cylinder section: the steady velocity is
    C_d A sqrt(2 (Δp_margin − p_cr)/ρ)/A_cap (to the pump's own margin error, < 6 %), exactly
    q/A for the simulated margin, and the cap pressure is (F + b v)/A."""
    force, area, b = 2e4, 2e-5, 1e5
    sec = section("boom", area=area, force=force, viscous=b, mass=50.0, stroke=2.0)
    p = params(pump(), sec, shuttle(["boom"]))
    res = simulate(p, t_end=1.0)
    s = p.system
    last = res.t >= 0.8
    v = res.x[last, s.index("boom.v")].mean()
    pc = res.x[last, s.index("boom.p")].mean()
    x1 = res.x[last, s.index("x1")].mean()
    assert res.x[last, s.index("boom.v")].std() < 3e-3 * v  # settled (to a small ripple)
    nominal = 0.62 * area * math.sqrt(2 * (THESIS.margin - 5e4) / RHO) / A_CAP
    assert v == pytest.approx(nominal, rel=0.06)
    measured = 0.62 * area * math.sqrt(2 * (x1 - pc - 5e4) / RHO) / A_CAP
    assert v == pytest.approx(measured, rel=2e-3)
    assert pc == pytest.approx((force + b * v) / A_CAP, rel=2e-3)
    # the stroke grows at v: a drift state
    xs = res.x[:, s.index("boom.x")]
    assert xs[-1] - xs[-201] == pytest.approx(v * 0.2, rel=5e-3)


def _standalone():
    """The thesis's FCV from P to node L feeding a bare cylinder component."""
    fcv = ComponentSpec("fcv", "fcv", (), (("a", "P"), ("b", "L")), ())
    cyl = spec("cylinder", "cyl", {"a": "L"}, **CYL, coulomb=300.0, force=1e4)
    return params(pump(ls="L"), fcv, cyl)


def test_standalone_cylinder_jacobian_and_power():
    p = _standalone()
    s = p.system
    assert s.state_names[6:] == ("cyl.p", "cyl.x", "cyl.v")
    assert s.node_state("L") == "cyl.p"
    rng = np.random.default_rng(5)
    check_jacobian(p, rng)
    check_power(p, rng)


def test_jacobian_at_rest_where_coulomb_friction_is_steepest():
    """At v = 0 exactly the smoothed friction's slope F_c/v_c must be in the exact Jacobian."""
    p = _standalone()
    s = p.system
    x = np.array([150e5, 30e5, p.x_null + 2e-4, 0.0, 0.01, 0.0, 80e5, 0.4, 0.0])
    jac = model.jacobian(p, x)
    iv = s.index("cyl.v")
    expected = -(2000.0 + 300.0 / 1e-3) / CYL["mass"]  # −(b + F_c/v_c)/m
    assert jac[iv, iv] == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize(
    "pos,vel", [(-2e-4, -0.1), (-2e-4, 0.3), (1.0 + 2e-4, 0.1), (1.0 + 2e-4, -0.3)]
)
def test_power_balance_in_stop_contact(pos, vel):
    p = _standalone()
    s = p.system
    x = np.array([150e5, 30e5, p.x_null + 2e-4, 0.0, 0.01, 0.0, 80e5, pos, vel])
    t = s.power(list(x), list(model.default_inputs(p)), list(model.constants(p)), FLOAT)["cyl"]
    assert t["stored.stop"] != 0.0
    assert t["loss.stop"] >= 0.0
    size = sum(abs(v) for k, v in t.items() if "." not in k)
    assert t["port_in"] == pytest.approx(t["stored"] + t["loss"] + t["useful"], abs=1e-10 * size)


def test_declarations():
    cyl = Cylinder("boom", {}, {"a": "boom.A"})
    x_spec = [st for st in cyl.states() if st.name == "x"][0]
    assert x_spec.drift
    assert not [st for st in cyl.states() if st.name != "x" and st.drift]
    p = params(pump(), section("boom"), shuttle(["boom"]))
    surf = {sp.name: sp for _, sp in p.system.surfaces()}
    assert surf["boom.x=stroke"].level_constant == "boom.stroke"
    assert surf["boom.x=0"].level == 0.0
    x0 = model.initial_state(p.replace(**{"boom.initial_position": 0.25}))
    assert x0[p.system.index("boom.x")] == 0.25
    g = cyl.guess({**CYL, "force": 3e4, "initial_position": 0.1}, {"P_tank": 0.0}, {})
    assert g["p"] == pytest.approx(3e4 / A_CAP, rel=1e-12)


def test_bad_values_name_the_key():
    p = params(pump(), section("boom"), shuttle(["boom"]))
    for key, value in (
        ("bore", 0.0),
        ("mass", 0.0),
        ("stroke", -1.0),
        ("viscous", -1.0),
        ("coulomb_velocity", 0.0),
    ):
        with pytest.raises(LspumpError, match=rf"boom\.{key}") as e:
            p.replace(**{f"boom.{key}": value})
        assert e.value.argument == f"boom.{key}"
    with pytest.raises(
        LspumpError, match=r"boom \(section\) has no parameter 'bor' \(did you mean bore\?\)"
    ):
        p.replace(**{"boom.bor": 0.1})
    cyl = Cylinder("boom", {}, {"a": "boom.A"})
    with pytest.raises(LspumpError, match=r"boom\.initial_position = 3 m is beyond"):
        cyl.check_values({"initial_position": 3.0, "stroke": 1.0})
    with pytest.raises(LspumpError, match=r"cylinder\) has no option 'thesis'"):
        Cylinder("boom", {"thesis": True}, {})
