"""The valve components (``pressure_cutoff``, ``section``, ``shuttle``;
lspump.model.components.valves) against closed forms: the pre-compensated flow
C_d A sqrt(2 Δp_c/ρ) independent of the inlet pressure, flow sharing of post compensators,
the check valve, the shuttle's maximum within its documented bound (V7) and its shares equal
to finite-difference derivatives, the cut-off's steady state at a dead-headed load against the
closed-form droop (V5) and its transparency below the setting; the exact CasADi Jacobian
against central differences of the float right-hand side for every option; every component's
power balance at random points; bad values and options naming NAME.KEY."""

from __future__ import annotations

import dataclasses
import itertools
import math
import zlib

import numpy as np
import pytest

import lspump
import lspump.model.components.cylinder  # noqa: F401  (registers cylinder)
import lspump.model.components.valves  # noqa: F401  (registers pressure_cutoff, section, shuttle)
from lspump.errors import LspumpError
from lspump.model import equations as model
from lspump.model.components.base import COMPONENT_TYPES
from lspump.model.components.orifices import FLOAT
from lspump.model.components.valves import LS_SHARE_PREFIX, Section, Shuttle
from lspump.model.system import Circuit, ComponentSpec
from lspump.solve.simulation import simulate

THESIS = lspump.load("thesis")
RHO = THESIS.rho
CYL = {"bore": 0.08, "rod": 0.045, "stroke": 1.0, "mass": 200.0}
MOTOR = {"V_L": THESIS.V_L, "V_m": THESIS.V_m, "b_m": THESIS.b_m, "J_m": THESIS.J_m}


def spec(typ, name, ports, options=None, **values):
    """A ComponentSpec with every parameter at its default unless given [SI]."""
    options = dict(options or {})
    inst = COMPONENT_TYPES[typ](name, options, dict(ports))
    vals = []
    for ps in inst.parameters:
        v = values.pop(ps.key, ps.default)
        assert v is not None, f"{name}.{ps.key} is required"
        vals.append((ps.key, float(v)))
    assert not values, f"unknown keys {values}"
    return ComponentSpec(
        typ, name, tuple(sorted(options.items())), tuple(sorted(ports.items())), tuple(vals)
    )


def pump(x_port="C", ls="LSH"):
    return ComponentSpec(
        "pump", "pump", (), (("C", "C"), ("LS", ls), ("P", "P"), ("X", x_port)), ()
    )


def section(
    name, load="cylinder", inlet="P", compensator="none", check=True, area_input=False, **values
):
    load_values = {"cylinder": CYL, "motor": MOTOR, "pressure": {"pressure": 5e6}}[load]
    vals = {"area": 2e-5, **load_values, **values}
    opts = {"load": load, "compensator": compensator, "check": check, "area_input": area_input}
    return spec("section", name, {"in": inlet}, opts, **vals)


def shuttle(names, width=1e4):
    ports = {f"in{i + 1}": f"{n}.LS" for i, n in enumerate(names)}
    ports["out"] = "LSH"
    return spec("shuttle", "shuttle", ports, {"inputs": len(names)}, width=width)


def source(name, node, pressure):
    return spec("pressure", name, {"a": node}, {"thesis": False}, pressure=pressure)


def params(*components):
    return dataclasses.replace(THESIS, circuit=Circuit(tuple(components)))


def evaluate(p, x, u=None):
    """Rates and outputs of the float back end at ``x``."""
    s = p.system
    u = model.default_inputs(p) if u is None else u
    return s.equations(list(x), list(u), list(model.constants(p)), FLOAT)


# ------------------------------------------------------------------------------ random states
def random_state(p, rng, cutoff_open=None):
    """A state away from every kink (stops, valve branches, the pressure floor) [SI]."""
    s = p.system
    x = np.zeros(s.n_x)
    for i, n in enumerate(s.state_names):
        short = n.rpartition(".")[2]
        comp = s.state_component[n]
        if n == "x1":
            v = rng.uniform(150e5, 180e5)
        elif n == "x2":
            v = rng.uniform(20e5, 60e5)
        elif n == "x4":
            v = p.x_null + rng.choice([-1, 1]) * rng.uniform(1e-4, 3e-4)
        elif n in ("x5", "x7"):
            v = rng.uniform(-0.02, 0.02)
        elif n == "x6":
            v = rng.uniform(0.2, 0.8) * p.y_max
        elif comp == "cutoff":
            lap = p.circuit.values()["cutoff.lap"]
            if short == "x":
                open_ = cutoff_open if cutoff_open is not None else rng.random() < 0.5
                v = lap * (1.0 + rng.uniform(0.1, 0.8)) if open_ else lap * rng.uniform(0.1, 0.8)
            elif short == "v":
                v = rng.uniform(-0.01, 0.01)
            else:
                v = rng.uniform(10e5, 40e5)
        elif short == "p":
            v = rng.uniform(50e5, 120e5)
        elif short == "x":
            v = rng.uniform(0.1, 0.9) * CYL["stroke"]
        elif short in ("v", "omega"):
            v = rng.uniform(-0.3, 0.3) if short == "v" else rng.uniform(-50, 50)
        else:
            v = rng.uniform(50e5, 120e5)
        x[i] = v
    return x


def check_jacobian(p, rng, n_points=3, **kw):
    """Exact (CasADi) ∂f/∂x against central differences of the float right-hand side."""
    s = p.system
    c = list(model.constants(p))
    u = list(model.default_inputs(p))
    for _ in range(n_points):
        x = random_state(p, rng, **kw)
        exact = model.jacobian(p, x) * s.scale[None, :]
        fd = np.zeros_like(exact)
        for j in range(s.n_x):
            h = 1e-6 * s.scale[j]
            xp, xm = x.copy(), x.copy()
            xp[j] += h
            xm[j] -= h
            fp = np.array(s.equations(list(xp), u, c, FLOAT)[0], dtype=float)
            fm = np.array(s.equations(list(xm), u, c, FLOAT)[0], dtype=float)
            fd[:, j] = (fp - fm) / (2 * h) * s.scale[j]
        for i, name in enumerate(s.state_names):
            ref = np.max(np.abs(exact[i])) + 1e-300
            err = np.max(np.abs(exact[i] - fd[i])) / ref
            assert err < 2e-5, (name, err, exact[i], fd[i])


def check_power(p, rng, n_points=4, **kw):
    """Each component's balance port_in + supplied = stored + loss + useful [W], loss >= 0."""
    s = p.system
    c = list(model.constants(p))
    u = list(model.default_inputs(p))
    n_checked = 0
    for _ in range(n_points):
        x = random_state(p, rng, **kw)
        terms = s.power(list(x), u, c, FLOAT)
        for comp, t in terms.items():
            if not t:
                continue
            lhs = t["port_in"] + t.get("supplied", 0.0)
            rhs = t["stored"] + t["loss"] + t["useful"]
            size = sum(abs(v) for k, v in t.items() if "." not in k) + 1e-30
            assert abs(lhs - rhs) <= 1e-10 * size, (comp, lhs, rhs, t)
            assert t["loss"] >= -1e-12 * size, (comp, t["loss"])
            n_checked += 1
    assert n_checked >= n_points


# ------------------------------------------------------------------------------ shuttle
@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 8])
def test_shuttle_max_within_documented_bound(n):
    """(V7): max <= out <= max + ceil(log2 N) w, exact for N = 1; ties are the worst case."""
    w = 1e4
    rng = np.random.default_rng(n)
    sh = Shuttle(
        "shuttle", {"inputs": n}, {**{f"in{i + 1}": f"s{i}.LS" for i in range(n)}, "out": "LSH"}
    )
    assert sh.port_names == tuple(f"in{i + 1}" for i in range(n)) + ("out",)
    depth = math.ceil(math.log2(n)) if n > 1 else 0
    for trial in range(20):
        vals = rng.uniform(0.0, 300e5, n)
        if trial % 4 == 0:
            vals[:] = vals[0]  # all equal: the largest excess
        out, shares = sh._tree(list(vals), w, FLOAT) if n > 1 else (vals[0], [1.0])
        assert vals.max() <= out <= vals.max() + depth * w + 1e-6
        if n == 1:
            assert out == vals[0]
        if trial % 4 == 0 and n > 1:
            # equal inputs: every level of a full tree adds exactly w (less for odd leftovers)
            assert out - vals.max() >= w * 0.999
        # shares are the derivatives of out (central differences) and sum to 1
        assert sum(shares) == pytest.approx(1.0, abs=1e-12)
        for i in range(n):
            h = 10.0
            vp, vm = vals.copy(), vals.copy()
            vp[i] += h
            vm[i] -= h
            op = sh._tree(list(vp), w, FLOAT)[0] if n > 1 else vp[0]
            om = sh._tree(list(vm), w, FLOAT)[0] if n > 1 else vm[0]
            assert (op - om) / (2 * h) == pytest.approx(shares[i], abs=1e-6)


def test_shuttle_far_apart_excess_is_w_squared_over_gap():
    """smax(a, b) − max(a, b) → w²/|a − b| for |a − b| >> w (the docstring's first order)."""
    sh = Shuttle("shuttle", {"inputs": 2}, {"in1": "a", "in2": "b", "out": "LSH"})
    w, a, gap = 1e4, 100e5, 20e5
    out, _ = sh._tree([a, a - gap], w, FLOAT)
    assert out - a == pytest.approx(w * w / gap, rel=1e-3)


def test_shuttle_ports_follow_the_option_and_bad_option():
    sh = Shuttle("net", {"inputs": 3}, {})
    assert sh.port_names == ("in1", "in2", "in3", "out")
    with pytest.raises(LspumpError, match=r"net \(shuttle\): option inputs = 0") as e:
        Shuttle("net", {"inputs": 0}, {})
    assert e.value.argument == "net.inputs"


# ------------------------------------------------------------------------------ sections
def _flow(p, x=None):
    rates, out = evaluate(p, np.zeros(p.system.n_x) if x is None else x)
    return out


def _supply_section(p_in, p_load, **kw):
    """A pressure source at the inlet node S and a section with a pressure load."""
    sec = section("sec", load="pressure", inlet="S", pressure=p_load, **kw)
    return params(source("supply", "S", p_in), sec, shuttle(["sec"]))


@pytest.mark.parametrize("check", [False, True])
def test_pre_compensated_flow_is_independent_of_inlet_pressure(check):
    """(V12) q = C_d A sqrt(2 Δp_c/ρ) for every inlet pressure above the setting; errors
    bounded by the regularisations: w_c²/Δp² (limit), (Δp_l/Δp_c)²/4 (laminar band)."""
    area, cd, ds, p_load = 2e-5, 0.62, 6e5, 80e5
    closed = cd * area * math.sqrt(2 * ds / RHO)
    flows = []
    for dp in (15e5, 40e5, 120e5):
        p = _supply_section(
            p_load + dp,
            p_load,
            compensator="pre",
            check=check,
            compensator_setting=ds,
            discharge_coefficient=cd,
            area=area,
        )
        q = _flow(p)["sec.q"]
        bound = (2e4 / (dp - ds)) ** 2 + (THESIS.dp_laminar / ds) ** 2 / 4 + 1e-4
        assert q == pytest.approx(closed, rel=bound)
        flows.append(q)
    assert max(flows) - min(flows) <= 1e-3 * closed
    # below the setting the compensator is open: the plain orifice (with the check's drop)
    dp = 2e5
    p = _supply_section(
        p_load + dp,
        p_load,
        compensator="pre",
        check=check,
        compensator_setting=ds,
        discharge_coefficient=cd,
        area=area,
    )
    dpm = dp - (5e4 if check else 0.0)
    plain = cd * area * math.sqrt(2 * dpm / RHO)
    assert _flow(p)["sec.q"] == pytest.approx(plain, rel=0.02)


def test_check_valve_blocks_reverse_flow_and_subtracts_cracking():
    """(V10): q = 0 exactly for p_in <= p_A; q = C_d A sqrt(2 (Δp − p_cr)/ρ) open."""
    p = _supply_section(50e5, 80e5, check=True)
    assert _flow(p)["sec.q"] == 0.0
    p = _supply_section(50e5, 80e5, check=False)
    q_rev = _flow(p)["sec.q"]
    assert q_rev == pytest.approx(-0.62 * 2e-5 * math.sqrt(2 * 30e5 / RHO), rel=1e-4)
    p = _supply_section(100e5, 80e5, check=True, check_cracking=1e5)
    bound = (1e4 / 20e5) ** 2 + 1e-4
    assert _flow(p)["sec.q"] == pytest.approx(0.62 * 2e-5 * math.sqrt(2 * 19e5 / RHO), rel=bound)


def test_post_compensators_share_flow_in_proportion_to_area():
    """(V13): with post compensators every metering orifice sees p_in − p_LSH − Δp_c, so the
    flows are in the ratio of the areas whatever the load pressures (flow sharing)."""
    p_in, s_off = 150e5, 1e5
    a1, a2 = 3e-5, 1e-5
    comps = [source("supply", "S", p_in)]
    loads = (60e5, 120e5, 90e5)
    areas = (a1, a2, 2e-5)
    for i, (pl, a) in enumerate(zip(loads, areas)):
        comps.append(
            section(
                f"s{i}",
                load="pressure",
                inlet="S",
                compensator="post",
                pressure=pl,
                area=a,
                compensator_setting=s_off,
            )
        )
    comps.append(shuttle([f"s{i}" for i in range(3)], width=1e3))
    out = _flow(params(*comps))
    lsh = max(loads)  # + at most ceil(log2 3) w = 2e3 Pa
    for i, a in enumerate(areas):
        closed = 0.62 * a * math.sqrt(2 * (p_in - lsh - s_off - 5e4) / RHO)
        assert out[f"s{i}.q"] == pytest.approx(closed, rel=5e-4)
    assert out["s0.q"] / out["s1.q"] == pytest.approx(a1 / a2, rel=1e-9)
    # each compensator throttles p_M − p_A >= Δp_c: the pressure between orifice and compensator
    for i, pl in enumerate(loads):
        assert out[f"s{i}.p_m"] >= pl + s_off


def test_area_input_replaces_the_key():
    p = _supply_section(100e5, 80e5, check=False, area_input=True, area=1e-5)
    s = p.system
    assert "sec.area" in s.input_names
    u = model.default_inputs(p)
    assert u[s.input_names.index("sec.area")] == 1e-5
    u[s.input_names.index("sec.area")] = 4e-5
    _, out = s.equations([], list(u), list(model.constants(p)), FLOAT)
    assert out["sec.q"] == pytest.approx(0.62 * 4e-5 * math.sqrt(2 * 20e5 / RHO), rel=1e-4)


def test_section_merges_its_load_under_its_name():
    for load, states, keys in (
        ("cylinder", ("boom.p", "boom.x", "boom.v"), ("bore", "mass", "stroke")),
        ("motor", ("boom.p", "boom.omega"), ("V_L", "J_m")),
        ("pressure", (), ("pressure",)),
    ):
        p = params(pump(), section("boom", load=load), shuttle(["boom"]))
        s = p.system
        assert s.state_names[6:] == states
        for k in ("area", "compensator_setting", "check_cracking") + keys:
            assert f"boom.{k}" in s.constant_names
        assert all(s.state_component[n] == "boom" for n in states)
        assert {p.key for p in Section.parameters_for({"load": load})} == {
            p.key for p in s.component("boom").parameters
        }
        if load == "cylinder":
            assert s.node_state("boom.A") == "boom.p"
            assert "boom.force" in s.input_names
            assert [sp.name for _, sp in s.surfaces()][-2:] == ["boom.x=0", "boom.x=stroke"]
        if load == "pressure":
            assert "boom.p" in s.input_names


# ------------------------------------------------------------------------------ Jacobians
SECTION_OPTIONS = [
    dict(load=ld, compensator=cp, check=ck)
    for ld, cp, ck in itertools.product(
        ("cylinder", "motor", "pressure"), ("none", "pre", "post"), (True,)
    )
] + [
    dict(load="cylinder", compensator="none", check=False),
    dict(load="motor", compensator="pre", check=False, area_input=True),
    dict(load="cylinder", compensator="post", check=False),
]


@pytest.mark.parametrize("opts", SECTION_OPTIONS, ids=lambda o: "-".join(map(str, o.values())))
def test_section_jacobian_exact_vs_central_differences(opts):
    rng = np.random.default_rng(zlib.crc32(repr(sorted(opts.items())).encode()))
    other = section(
        "arm", load="cylinder", compensator=opts["compensator"], area=1e-5, coulomb=300.0
    )
    p = params(pump(), section("boom", **opts), other, shuttle(["boom", "arm"]))
    check_jacobian(p, rng)


@pytest.mark.parametrize("cut_open", [False, True])
def test_cutoff_jacobian_exact_vs_central_differences(cut_open):
    rng = np.random.default_rng(7 + cut_open)
    p = params(
        pump(x_port="X"),
        spec("pressure_cutoff", "cutoff", {"P": "P", "X": "X", "C": "C", "T": "T"}, setting=200e5),
        section("boom", compensator="pre"),
        shuttle(["boom"]),
    )
    check_jacobian(p, rng, cutoff_open=cut_open)


# ------------------------------------------------------------------------------ power
@pytest.mark.parametrize("opts", SECTION_OPTIONS, ids=lambda o: "-".join(map(str, o.values())))
def test_power_balance_closes(opts):
    rng = np.random.default_rng(11)
    p = params(
        pump(x_port="X"),
        spec("pressure_cutoff", "cutoff", {"P": "P", "X": "X", "C": "C", "T": "T"}, setting=160e5),
        section("boom", **opts),
        section("arm", compensator=opts["compensator"], area=1e-5, coulomb=300.0),
        shuttle(["boom", "arm"]),
    )
    check_power(p, rng)


def test_ls_line_flow_is_drawn_from_the_loads():
    """(V15) with an LS line the nozzle flow leaves the loads in the shuttle's shares: mass
    conservation (Σ q_LS = −q_nozzle) and the shuttle's supplied power <= ⌈log2 N⌉ w |Q|."""
    if "ls_line" not in COMPONENT_TYPES:
        import lspump.model.components.lines  # noqa: F401
    line = spec(
        "ls_line",
        "ls",
        {"a": "LSH", "b": "LS"},
        volume=5e-6,
        nozzle_diameter=0.8e-3,
        bleed_diameter=0.6e-3,
    )
    w = 1e4
    p = params(
        pump(ls="LS"), section("boom"), section("arm", area=1e-5), shuttle(["boom", "arm"], w), line
    )
    s = p.system
    rng = np.random.default_rng(3)
    for _ in range(3):
        x = random_state(p, rng)
        x[s.index("ls.p")] = 20e5  # the line below the loads: flow drawn from LSH
        rates, out = s.equations(
            list(x), list(model.default_inputs(p)), list(model.constants(p)), FLOAT
        )
        q_n = out["ls.q_nozzle"]
        assert q_n > 0
        assert out["boom.q_ls"] + out["arm.q_ls"] == pytest.approx(-q_n, rel=1e-12)
        shares = [out[k] for k in out if k.startswith(LS_SHARE_PREFIX)]
        assert len(shares) == 2 and sum(shares) == pytest.approx(1.0, abs=1e-12)
        sh = s.power(list(x), list(model.default_inputs(p)), list(model.constants(p)), FLOAT)[
            "shuttle"
        ]
        assert 0.0 <= sh["supplied"] <= w * q_n * (1 + 1e-9)
    check_power(p, rng)


# ------------------------------------------------------------------------------ cut-off
def _cutoff_circuit(setting, load_pressure, **cut):
    return params(
        pump(x_port="X"),
        spec(
            "pressure_cutoff",
            "cutoff",
            {"P": "P", "X": "X", "C": "C", "T": "T"},
            setting=setting,
            **cut,
        ),
        section("load", load="pressure", pressure=load_pressure),
        shuttle(["load"]),
    )


def test_cutoff_dead_headed_steady_state_matches_closed_form_droop():
    """A load above the setting (the check valve closed: dead-headed): the DR spool takes
    over, the pump destrokes, its flow falls to the cut-off's leakage, and x1 settles at
    p_T + setting + k·o/A with o = q_L / (C_d W sqrt(2 (x1 − x2)/ρ)) (V5)."""
    setting, k_s, lap, G = 200e5, 16800.0, 5e-4, 1e-11  # a larger leakage: a visible droop
    p = _cutoff_circuit(setting, 300e5, leakage=G)
    res = simulate(p, t_end=1.0)
    s = p.system
    xf = res.x[-1]
    st = dict(zip(s.state_names, xf))
    x1, x2 = st["x1"], st["x2"]
    d = 0.007
    area, width = math.pi * d * d / 4, math.pi * d
    q_leak = G * (x2 - THESIS.P_tank)
    opening = q_leak / (0.62 * width * math.sqrt(2 * (x1 - x2) / RHO))
    droop = k_s * opening / area
    assert droop > 1e3  # a measurable droop (> 0.01 bar)
    assert x1 == pytest.approx(THESIS.P_tank + setting + droop, abs=0.02 * droop + 50.0)
    assert st["cutoff.x"] - lap == pytest.approx(opening, rel=0.02)
    # settled: the pump flow equals the P→C flow, which equals the leakage
    _, out = evaluate(p, xf)
    assert out["pump_flow"] == pytest.approx(out["cutoff.q_pc"], rel=0.02)
    assert out["cutoff.q_pc"] == pytest.approx(q_leak, rel=0.02)
    assert out["load.q"] == 0.0  # the check valve holds the load
    assert out["cutoff.q_xc"] == 0.0  # the LS spool is cut off


def test_cutoff_is_transparent_below_its_setting():
    """A load well below the setting: the same steady state as the pump without a cut-off."""
    sec = section("load", load="pressure", pressure=60e5, area=2e-5)
    with_cut = params(
        pump(x_port="X"),
        spec("pressure_cutoff", "cutoff", {"P": "P", "X": "X", "C": "C", "T": "T"}, setting=250e5),
        sec,
        shuttle(["load"]),
    )
    without = params(pump(), sec, shuttle(["load"]))
    a = simulate(with_cut, t_end=1.0)
    b = simulate(without, t_end=1.0)
    ia, ib = with_cut.system.index("x1"), without.system.index("x1")
    x1a, x1b = a.x[-200:, ia].mean(), b.x[-200:, ib].mean()
    assert x1a == pytest.approx(x1b, rel=2e-3)
    assert x1b - 60e5 == pytest.approx(THESIS.margin, rel=0.1)
    assert a.x[-1, with_cut.system.index("cutoff.x")] < 0.0  # on its rest stop


# ------------------------------------------------------------------------------ bad input
def test_bad_values_and_options_name_the_key():
    p = _cutoff_circuit(200e5, 300e5)
    with pytest.raises(LspumpError, match=r"cutoff\.setting") as e:
        p.replace(**{"cutoff.setting": -1.0})
    assert e.value.argument == "cutoff.setting"
    with pytest.raises(LspumpError, match=r"load\.area"):
        p.replace(**{"load.area": 1.0})
    with pytest.raises(LspumpError, match=r"load\.pressure"):
        p.replace(**{"load.pressure": 1e9})
    with pytest.raises(LspumpError, match=r"boom \(section\): option compensator = 'mid'") as e:
        Section("boom", {"compensator": "mid"}, {"in": "P"})
    assert e.value.argument == "boom.compensator"
    with pytest.raises(LspumpError, match=r"option load = 'spring'") as e:
        Section("boom", {"load": "spring"}, {"in": "P"})
    assert e.value.argument == "boom.load"
    with pytest.raises(LspumpError, match="load = 'spring'"):
        Section.parameters_for({"load": "spring"})
    cut = p.system.component("cutoff")
    with pytest.raises(LspumpError, match=r"cutoff\.lap = 0\.002 m must be smaller") as e:
        cut.check_values({"lap": 2e-3, "travel": 1e-3})
    assert e.value.argument == "cutoff.lap"
    boom = params(pump(), section("boom"), shuttle(["boom"])).system.component("boom")
    with pytest.raises(LspumpError, match=r"boom\.rod = 0\.1 m must be smaller") as e:
        boom.check_values({"bore": 0.08, "rod": 0.1})
    assert e.value.argument == "boom.rod"


def test_motor_section_without_check_reproduces_the_thesis_circuit():
    """A section with a motor load, no check valve and the thesis's C_d and A_o is the
    thesis's fcv + motor circuit (Eqs. 6, 10, 22) with other state names: the simulations
    agree to the integrator's tolerance."""
    sec = section(
        "boom", load="motor", check=False, area=THESIS.A_o, discharge_coefficient=THESIS.C_d
    )
    p = params(pump(), sec, shuttle(["boom"]))
    a = simulate(p, t_end=0.5)
    b = simulate(THESIS, t_end=0.5)
    s = p.system
    ref = THESIS.system
    for mine, theirs in (("x1", "x1"), ("x6", "x6"), ("boom.p", "x3"), ("boom.omega", "x8")):
        xa, xb = a.x[:, s.index(mine)], b.x[:, ref.index(theirs)]
        assert np.max(np.abs(xa - xb)) <= 2e-5 * np.max(np.abs(xb)), mine  # rtol 1e-6
