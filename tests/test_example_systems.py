"""The example systems of ``examples/systems/`` (issue 17, item 5): both files load, ``system
show --json`` lists what the file's tables say (counted here from the TOML text, not from
lspump), their simulations finish, and their operating points obey closed forms:

* cylinder at constant velocity carries its load: p_cap = (F + b v) / A_cap (Merritt 1967
  Sec. 5.2, force balance of (Y5) at dv/dt = 0, rod side at tank = 0);
* a pre-compensated section passes q = C_d A sqrt(2 Δp_c / ρ) whatever its load (Manring 2005
  Ch. 5; (V12)): v = q / A_cap for a cylinder, ω = q / V_m and p = b_m ω / V_m for a motor;
* the LS line's pump end is the nozzle-bleed divider p_LS = (d_n⁴ p_L + d_b⁴ P_T) /
  (d_n⁴ + d_b⁴) (two turbulent orifices with one C_d in series, (C6)), its flow the bleed's
  C_d A_b sqrt(2 p_LS / ρ);
* the hose's drop is Hagen-Poiseuille, 128 μ L q / (π D⁴) (Merritt 1967 Ch. 3);
* the pump regulates its discharge to the sensed pressure plus its margin: the margin it
  holds through the LS line equals the margin of the thesis's own circuit (the same pump and
  spool force balance, Eq. 12), so the pump pressure is the highest load pressure plus that
  margin less the bleed's drop;
* the pressure cut-off holds the pump at its setting (V5: p_set + k o / A, o the tiny
  leakage opening) when a load asks for more.
"""

from __future__ import annotations

import json
import math
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

import lspump
from lspump.errors import ParameterRangeWarning

ROOT = Path(__file__).resolve().parents[1] / "examples" / "systems"
THESIS = ROOT / "thesis_ls_line_cylinder.toml"
EXCAVATOR = ROOT / "excavator.toml"
CYCLE = ROOT / "excavator_cycle.toml"

RHO = 850.0  # thesis App. C oil density [kg/m^3]


def _si(entry) -> float:
    """A value of the example files in SI, read here independently of lspump's reader: the
    files use only these units."""
    factor = {
        "mm": 1e-3,
        "m": 1.0,
        "L": 1e-3,
        "mm^2": 1e-6,
        "bar": 1e5,
        "kg": 1.0,
        "N": 1.0,
        "N s/m": 1.0,
        "m^3/rad": 1.0,
        "N m s/rad": 1.0,
        "kg m^2": 1.0,
        "ms": 1e-3,
    }
    if isinstance(entry, dict):
        u = entry.get("unit")
        return float(entry["value"]) * (factor[u] if u else 1.0)
    return float(entry)


def _doc(path: Path) -> dict:
    return tomllib.loads(path.read_text(encoding="utf-8"))


def _expected_layout(doc: dict) -> tuple[list[tuple[str, str]], int]:
    """Components ``[(name, type)]`` and the number of states, from the file's tables and the
    component model's documented state counts (pump 6 (x1 x2 x4-x7), cut-off 3 (x, v, p),
    relief 1 with its lag, hose N pressures (+ N flows with inertance), LS line N, cylinder 3,
    motor 2, pressure 0)."""
    comps = [("pump", "pump")]
    n = 6
    if "pressure_cutoff" in doc:
        comps.append(("pressure_cutoff", "pressure_cutoff"))
        n += 3
    if "relief" in doc:
        comps.append(("relief", "relief"))
        n += 1 if doc["relief"].get("lag", False) else 0
    if "hose" in doc:
        comps.append(("hose", "hose"))
        seg = doc["hose"].get("segments", 1)
        n += seg * (2 if doc["hose"].get("inertance", False) else 1)
    for sec in doc.get("section", []):
        comps.append((sec["name"], "section"))
        n += {"cylinder": 3, "motor": 2, "pressure": 0}[
            next(k for k in ("cylinder", "motor", "pressure") if k in sec)
        ]
    if doc.get("section"):
        comps.append(("shuttle", "shuttle"))
    if "ls_line" in doc:
        comps.append(("ls_line", "ls_line"))
        n += doc["ls_line"].get("segments", 1)
    return comps, n


def _state(op) -> dict[str, float]:
    return dict(zip(op.params.system.state_names, map(float, op.state)))


def _compensated_flow(area: float, cd: float = 0.62, dp_c: float = 6e5) -> float:
    """(V12): C_d A sqrt(2 Δp_c / ρ) [m^3/s]."""
    return cd * area * math.sqrt(2.0 * dp_c / RHO)


def _cycle_inputs(p, path: Path = CYCLE):
    """The cycle's schedules as lspump Signals, read here from the TOML independently of
    lspump's cycle reader (test_cycle_file_reads_with_lspumps_reader compares the two)."""
    doc = _doc(path)
    units = p.system.input_units
    sig = {}
    for name, body in doc["inputs"].items():
        pts = np.array(body["points"], dtype=float)
        factor = {"mm^2": 1e-6, "N": 1.0}[body["unit"]]
        assert units[name] in ("m^2", "N"), units[name]
        sig[name] = lspump.Signal(pts[:, 0], pts[:, 1] * factor, name)
    ends = [float(ph["end"].split()[0]) for ph in doc["phase"]]
    return doc, sig, ends


# ---------------------------------------------------------------------- loading
@pytest.mark.parametrize("path", [THESIS, EXCAVATOR], ids=["thesis", "excavator"])
def test_example_files_load_with_every_value_typical_and_cited(path):
    with warnings.catch_warnings():
        warnings.simplefilter("error", ParameterRangeWarning)  # engineering choices: typical
        pset = lspump.load_system(path)
        p = lspump.load(str(path))
    assert p == pset.params
    assert p.load_model == "system"
    doc = _doc(path)
    # every value the file gives is the circuit's value, with the file's citation
    values = p.circuit.values()
    checked = 0
    for table in ("pressure_cutoff", "relief", "hose", "ls_line"):
        for key, entry in doc.get(table, {}).items():
            if isinstance(entry, dict):
                assert values[f"{table}.{key}"] == pytest.approx(_si(entry), rel=1e-12), key
                assert pset.sources[f"{table}.{key}"] == entry["source"]
                checked += 1
    for sec in doc.get("section", []):
        body = dict(sec)
        load = next(k for k in ("cylinder", "motor", "pressure") if k in body)
        body.update(body.pop(load))
        for key, entry in body.items():
            if isinstance(entry, dict):
                name = f"{sec['name']}.{key}"
                assert values[name] == pytest.approx(_si(entry), rel=1e-12), name
                assert pset.sources[name] == entry["source"]
                checked += 1
    assert checked >= 10


@pytest.mark.parametrize("path", [THESIS, EXCAVATOR], ids=["thesis", "excavator"])
def test_system_show_lists_the_files_components_and_states(cli, path):
    r = cli("system", "show", path, "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    comps, n_states = _expected_layout(_doc(path))
    assert [(c["name"], c["type"]) for c in d["components"]] == comps
    assert len(d["states"]) == n_states
    names = [s["name"] for s in d["states"]]
    assert names[:6] == ["x1", "x2", "x4", "x5", "x6", "x7"]  # the pump, thesis names
    assert "x3" not in names and "x8" not in names  # no thesis motor in these circuits
    for s in d["states"][6:]:  # COMPONENT.STATE, owned by that component
        assert s["name"].split(".")[0] == s["component"]
    keys = {q["key"]: q for q in d["parameters"]}
    assert keys["ls_line.nozzle_diameter"]["value"] == pytest.approx(0.8e-3)
    assert keys["ls_line.nozzle_diameter"]["unit"] == "m"


def test_excavator_has_20_to_30_states_and_its_inputs():
    p = lspump.load(str(EXCAVATOR))
    assert 20 <= p.system.n_x <= 30
    assert set(p.system.used_inputs) == {
        "omega_p",
        "boom.area",
        "boom.force",
        "arm.area",
        "arm.force",
        "swing.area",
    }


# ---------------------------------------------------------------------- thesis example
def test_thesis_example_operating_point_closed_forms():
    doc = _doc(THESIS)
    p = lspump.load(str(THESIS))
    op = lspump.trim(p)
    assert op.stable
    s = _state(op)
    ls, cyl = doc["ls_line"], doc["section"][0]
    c = cyl["cylinder"]
    bore, force, visc = _si(c["bore"]), _si(c["force"]), _si(c["viscous"])
    a_cap = math.pi / 4.0 * bore**2
    # (Y5) at steady state: the cap pressure carries the force and the viscous friction
    assert s["cyl.p"] == pytest.approx((force + visc * s["cyl.v"]) / a_cap, rel=1e-9)
    # (C6) the divider (turbulent, one C_d, P_tank = 0): p_LS = p_L d_n^4 / (d_n^4 + d_b^4)
    dn, db = _si(ls["nozzle_diameter"]), _si(ls["bleed_diameter"])
    p_ls = s["cyl.p"] * dn**4 / (dn**4 + db**4)
    assert s["ls_line.p"] == pytest.approx(p_ls, rel=1e-4)
    # the nozzle's flow is the bleed's: C_d A_b sqrt(2 p_LS / rho)
    q_bleed = 0.62 * math.pi / 4.0 * db**2 * math.sqrt(2.0 * s["ls_line.p"] / RHO)
    # mass balance of the cap side: metering flow (no compensator: the pump's margin across
    # the metering orifice less the check's 0.5 bar) = A_cap v + the LS line's draw
    area = _si(cyl["area"])
    q_meter = 0.62 * area * math.sqrt(2.0 * (s["x1"] - s["cyl.p"] - 5e4) / RHO)
    assert a_cap * s["cyl.v"] + q_bleed == pytest.approx(q_meter, rel=2e-3)
    # the pump holds the thesis circuit's margin over the sensed pressure (the same pump):
    # x1 = p_load + margin - (p_load - p_LS), the bleed's drop taken off
    thesis = lspump.trim(lspump.load("thesis"))
    margin = thesis.margin_pressure  # x1 - x3 of the thesis's App. C point
    assert s["x1"] - s["ls_line.p"] == pytest.approx(margin, rel=5e-3)
    drop = s["cyl.p"] - s["ls_line.p"]
    # the bleed's drop: p_L d_b^4 / (d_n^4 + d_b^4) = p_L / 17 (0.6 MPa at 10.2 MPa)
    assert drop == pytest.approx(s["cyl.p"] * db**4 / (dn**4 + db**4), rel=2e-3)
    assert s["x1"] == pytest.approx(s["cyl.p"] + margin - drop, rel=5e-4)


def test_thesis_example_simulation_settles_on_the_new_operating_point():
    """A step of the load force from 80 to 60 kN from the trim: the simulation ends where the
    trim at 60 kN is (a simulation against an independent steady-state solve)."""
    p = lspump.load(str(THESIS))
    op = lspump.trim(p)
    force = lspump.Signal(np.array([0.0, 0.2, 0.25, 3.0]), np.array([8e4, 8e4, 6e4, 6e4]))
    inp = lspump.Inputs.from_params(p, **{"cyl.force": force})
    res = lspump.simulate(p, t_end=2.5, x0=op.state, inputs=inp, dt_save=1e-3)
    op60 = lspump.trim(lspump.load(str(THESIS), {"cyl.force": 6e4}))
    names = p.system.state_names
    end = (
        dict(res.final_state)
        if isinstance(res.final_state, dict)
        else dict(zip(names, res.final_state))
    )
    ref = _state(op60)
    for n in ("x1", "x2", "cyl.p", "cyl.v", "ls_line.p"):
        assert end[n] == pytest.approx(ref[n], rel=2e-3), n
    # the stroke moved with the flow: position = 0.1 m + integral of v, inside the stroke
    assert 0.1 < end["cyl.x"] < 1.0
    a_cap = math.pi / 4.0 * 0.1**2
    assert ref["cyl.p"] == pytest.approx((6e4 + 2000.0 * ref["cyl.v"]) / a_cap, rel=1e-9)


# ---------------------------------------------------------------------- excavator
def test_excavator_operating_point_closed_forms():
    doc = _doc(EXCAVATOR)
    p = lspump.load(str(EXCAVATOR))
    op = lspump.trim(p)
    s = _state(op)
    secs = {sec["name"]: sec for sec in doc["section"]}
    # the arm is not the highest load: no LS-line flow is taken from it, v = q_c / A_cap
    arm = secs["arm"]
    a_arm = math.pi / 4.0 * _si(arm["cylinder"]["bore"]) ** 2
    assert s["arm.v"] == pytest.approx(_compensated_flow(_si(arm["area"])) / a_arm, rel=1e-3)
    assert s["arm.p"] == pytest.approx(
        (_si(arm["cylinder"]["force"]) + _si(arm["cylinder"]["viscous"]) * s["arm.v"]) / a_arm,
        rel=1e-9,
    )
    # the swing motor: omega = q_c / V_m, p = b_m omega / V_m (Eq. 22 at steady state)
    sw = secs["swing"]
    vm, bm = _si(sw["motor"]["V_m"]), _si(sw["motor"]["b_m"])
    assert s["swing.omega"] == pytest.approx(_compensated_flow(_si(sw["area"])) / vm, rel=1e-3)
    assert s["swing.p"] == pytest.approx(bm * s["swing.omega"] / vm, rel=1e-9)
    # the boom is the highest load: the LS line's flow (the bleed's) comes out of its cap side
    ls = doc["ls_line"]
    dn, db = _si(ls["nozzle_diameter"]), _si(ls["bleed_diameter"])
    assert s["boom.p"] > max(s["arm.p"], s["swing.p"])
    q_bleed = 0.62 * math.pi / 4.0 * db**2 * math.sqrt(2.0 * s["ls_line.p2"] / RHO)
    boom = secs["boom"]
    a_boom = math.pi / 4.0 * _si(boom["cylinder"]["bore"]) ** 2
    assert a_boom * s["boom.v"] + q_bleed == pytest.approx(
        _compensated_flow(_si(boom["area"])), rel=1e-3
    )
    # the LS line, two segments: nozzle, laminar resistance R = 128 mu (L/2) / (pi d^4)
    # between the segments (20 kPa at this bleed flow), bleed; with r = (d_b/d_n)^4 the
    # divider (C6) becomes p2 (1 + r) = p_L - R q_bleed
    mu = RHO * 3.2e-5  # the set's nu = 3.2e-5 m^2/s
    d_l = _si(ls["inner_diameter"])
    r_seg = 128.0 * mu * (_si(ls["length"]) / 2) / (math.pi * d_l**4)
    r = (db / dn) ** 4
    assert s["ls_line.p1"] - s["ls_line.p2"] == pytest.approx(r_seg * q_bleed, rel=1e-3)
    assert s["ls_line.p2"] == pytest.approx((s["boom.p"] - r_seg * q_bleed) / (1 + r), rel=1e-4)
    # the hose: Hagen-Poiseuille drop of the total flow, nu = 3.2e-5 m^2/s (the set's)
    hose = doc["hose"]
    q_total = sum(_compensated_flow(_si(secs[n]["area"])) for n in ("boom", "arm", "swing"))
    d_h = _si(hose["inner_diameter"])
    drop = 128.0 * mu * _si(hose["length"]) * q_total / (math.pi * d_h**4)
    assert s["x1"] - s["hose.p2"] == pytest.approx(drop, rel=2e-3)
    assert s["hose.q1"] == pytest.approx(q_total, rel=1e-3)
    # the pump: the thesis circuit's margin over the sensed LS pressure
    thesis = lspump.trim(lspump.load("thesis"))
    assert s["x1"] - s["ls_line.p2"] == pytest.approx(thesis.margin_pressure, rel=1e-2)
    # far below the cut-off and the relief: both closed
    lap = p.circuit.values()["pressure_cutoff.lap"]
    assert s["pressure_cutoff.x"] < lap
    assert s["relief.q"] == pytest.approx(0.0, abs=1e-12)


def test_excavator_work_cycle_simulates_and_its_energy_balance_closes():
    """The 10 s cycle from the trim at t = 0: it finishes; the cut-off holds the pump at its
    setting while the arm stalls against 260 kN (cap pressure 25.0 MPa > what the pump may
    give); the steady lift-swing phase runs at the compensated flows; the energy account
    closes."""
    from lspump.efficiency.run import cycle_efficiency

    p = lspump.load(str(EXCAVATOR))
    res = cycle_efficiency(p, str(CYCLE))  # what `lspump efficiency --cycle` runs
    assert abs(res.balance_error) < 1e-5  # measured -2.1e-6 (integration error of the account)
    assert 0.2 < res.efficiency < 0.9
    df = res.sim.to_frame()
    t = df["t [s]"].to_numpy()
    assert t[-1] == pytest.approx(10.0)

    def at(name, t0, t1):
        m = (t >= t0) & (t <= t1)
        return df[name].to_numpy()[m]

    setting = p.circuit.values()["pressure_cutoff.setting"]
    # the cut-off (V5): the pump held at its setting (+ the droop k o / A, o the leakage
    # opening: under 0.1 bar), the takeover band below it is k x_s / A = 2.2 bar
    x1 = at("x1 [Pa]", 2.7, 3.0)
    assert np.all(x1 > setting - 2.2e5) and np.all(x1 < setting + 1e5)
    assert np.max(np.abs(at("arm.v [m/s]", 2.7, 3.0))) < 0.01  # stalled (0.078 m/s when free)
    # the DR spool sits at its switching position x_s (X->C closed, P->C just open)
    lap = p.circuit.values()["pressure_cutoff.lap"]
    assert np.all(np.abs(at("pressure_cutoff.x [m]", 2.7, 3.0) - lap) < 0.01 * lap)
    assert np.all(at("pressure_cutoff.x [m]", 0.0, 1.5) < 0.99 * lap)  # inactive before
    # lift-swing, steady part: boom and swing at their compensated flows
    a_boom = math.pi / 4.0 * 0.125**2
    q_boom = _compensated_flow(50e-6)
    assert np.mean(at("boom.v [m/s]", 5.5, 6.0)) == pytest.approx(q_boom / a_boom, rel=2e-2)
    assert np.mean(at("swing.omega [rad/s]", 5.5, 6.0)) == pytest.approx(
        _compensated_flow(25e-6) / 8e-6, rel=1e-2
    )
    # the strokes stay inside their ends over the cycle
    for cyl, stroke in (("boom", 1.2), ("arm", 1.3)):
        x = df[f"{cyl}.x [m]"].to_numpy()
        assert 0.0 < x.min() and x.max() < stroke
    assert float(np.max(df["relief.q [m^3/s]"].to_numpy())) < 1e-6  # the relief never opens


def test_cycle_file_reads_with_lspumps_reader():
    """The cycle file is for ``lspump efficiency``: lspump's reader gives the schedules this
    file's text says (read here independently), in SI."""
    from lspump.efficiency.cycle import load_cycle

    cyc = load_cycle(CYCLE)
    p = lspump.load(str(EXCAVATOR))
    _, sig, ends = _cycle_inputs(p)
    assert cyc.duration == pytest.approx(ends[-1])
    assert [ph.name for ph in cyc.phases] == ["dig", "lift-swing", "dump", "swing-back"]
    assert set(cyc.schedules) == set(sig)
    for name, s in sig.items():
        np.testing.assert_allclose(cyc.schedules[name].times, s.times, rtol=1e-12)
        np.testing.assert_allclose(cyc.schedules[name].values, s.values, rtol=1e-12)
