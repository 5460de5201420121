"""System files (lspump.model.system_file): a TOML file with a [system] table read into a
parameter set whose circuit is the system. Every documented key is read back in SI (values
converted by hand from the file's text), the wiring follows the conventions of
docs/components.md, a file with only [system] is the pump set itself, and a system without a
bleed reproduces the thesis's operating point (no flow through the nozzle at steady state:
the line's pressure is the load pressure, the closed form the test checks).

Tests that need a component written by another module skip, naming the missing type, until
that type is registered."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

import lspump
from lspump.model.system_file import load_system


def write(path, text):
    path.write_text(text)
    return path


def test_only_system_table_is_the_pump_sets_own_circuit(tmp_path):
    f = write(
        tmp_path / "plain.toml",
        '[system]\npump = "thesis-scenario2"\ntitle = "the scenario"\nsource = "me"\n',
    )
    ps = load_system(f)
    assert ps.name == "plain"  # the file's stem
    assert ps.meta["title"] == "the scenario" and ps.meta["pump"] == "thesis-scenario2"
    assert ps.params.circuit is None
    assert ps.params == lspump.load("thesis-scenario2")
    assert lspump.load(f) == ps.params  # lspump.load recognises a system file
    assert lspump.load_system is load_system
    q = load_system(f, {"margin": "22bar"}).params
    assert q.margin == 2.2e6 and q == lspump.load("thesis-scenario2", {"margin": 2.2e6})


def test_pump_set_file_is_relative_to_the_system_file(tmp_path, monkeypatch):
    (tmp_path / "pumps").mkdir()
    (tmp_path / "sys").mkdir()
    write(
        tmp_path / "pumps" / "mine.toml",
        '[meta]\nname = "mine"\nbase = "thesis"\n[parameters]\nmargin = "25 bar"\n',
    )
    f = write(
        tmp_path / "sys" / "s.toml",
        '[system]\npump = "../pumps/mine.toml"\nname = "named"\n',
    )
    monkeypatch.chdir(tmp_path / "pumps")  # not the system file's folder
    ps = load_system(f)
    assert ps.name == "named" and ps.params.margin == 25e5
    assert ps.sources["margin"] != ""


FULL = """
[system]
pump = "thesis"
name = "full"
title = "every documented key"
source = "hand-made test file"

[pressure_cutoff]
setting = "250 bar"

[relief]
cracking_pressure = "280 bar"

[hose]
length = "2 m"
inner_diameter = "12 mm"
segments = 2

[ls_line]
volume = { value = 0.05, unit = "L", source = "drawing 12-3" }
nozzle_diameter = "0.8 mm"
bleed_diameter = "0.5 mm"
discharge_coefficient = 0.65

[[section]]
name = "boom"
area = "20 mm^2"
compensator = "pre"
load = "cylinder"
[section.cylinder]
bore = "80 mm"
rod = "45 mm"
stroke = "1.2 m"
mass = "1500 kg"

[[section]]
name = "swing"
area = 1.5e-5
compensator = "none"
[section.motor]
V_L = "0.1 L"
V_m = "20 cc/rev"
b_m = 0.02
J_m = 0.5

[[section]]
name = "aux"
area = "5 mm^2"
compensator = "post"
area_input = true
[section.pressure]
pressure = "100 bar"
"""

# the file's values in SI, converted by hand
FULL_SI = {
    "pressure_cutoff.setting": 250e5,
    "relief.cracking_pressure": 280e5,
    "hose.length": 2.0,
    "hose.inner_diameter": 12e-3,
    "ls_line.volume": 0.05e-3,
    "ls_line.nozzle_diameter": 0.8e-3,
    "ls_line.bleed_diameter": 0.5e-3,
    "ls_line.discharge_coefficient": 0.65,
    "boom.area": 20e-6,
    "boom.bore": 80e-3,
    "boom.rod": 45e-3,
    "boom.stroke": 1.2,
    "boom.mass": 1500.0,
    "swing.area": 1.5e-5,
    "swing.V_L": 0.1e-3,
    "swing.V_m": 20e-6 / (2 * math.pi),
    "swing.b_m": 0.02,
    "swing.J_m": 0.5,
    "aux.area": 5e-6,
    "aux.pressure": 100e5,
}


def test_every_documented_key_reads_back_in_si_with_the_documented_wiring(tmp_path):
    ps = load_system(write(tmp_path / "full.toml", FULL))
    p = ps.params
    vals = p.circuit.values()
    for k, v in FULL_SI.items():
        assert vals[k] == pytest.approx(v, rel=1e-12), k
    # the sources: an entry's own, else [system] source
    assert ps.sources["ls_line.volume"] == "drawing 12-3"
    assert ps.sources["boom.mass"] == "hand-made test file"
    assert ps.name == "full" and ps.meta["title"] == "every documented key"
    comps = {c.name: c for c in p.circuit.components}
    assert [c.type for c in p.circuit.components] == [
        "pump",
        "pressure_cutoff",
        "relief",
        "hose",
        "section",
        "section",
        "section",
        "shuttle",
        "ls_line",
    ]
    ports = {n: dict(c.ports) for n, c in comps.items()}
    assert ports["pump"] == {"P": "P", "C": "C", "X": "X", "LS": "LS"}
    assert ports["pressure_cutoff"] == {"P": "P", "X": "X", "C": "C", "T": "T"}
    assert ports["relief"] == {"a": "P", "b": "T"}
    assert ports["hose"] == {"a": "P", "b": "VB"}
    assert ports["ls_line"] == {"a": "LSH", "b": "LS"}
    assert ports["boom"]["in"] == "VB" and ports["swing"]["in"] == "VB"
    assert ports["aux"]["in"] == "VB"
    assert ports["shuttle"] == {"in1": "boom.LS", "in2": "swing.LS", "in3": "aux.LS", "out": "LSH"}
    opts = {n: dict(c.options) for n, c in comps.items()}
    assert opts["hose"]["segments"] == 2
    assert opts["boom"]["load"] == "cylinder" and opts["boom"]["compensator"] == "pre"
    assert opts["swing"]["load"] == "motor" and opts["swing"]["compensator"] == "none"
    assert opts["aux"]["load"] == "pressure" and opts["aux"]["compensator"] == "post"
    assert opts["aux"]["area_input"] is True
    assert opts["shuttle"]["inputs"] == 3
    # the pressure load's input and the metering area as an input (area_input = true)
    assert {"aux.p", "aux.area"} <= set(p.system.input_names)
    # no thesis FCV or motor with sections
    assert "fcv" not in comps and "motor" not in comps
    # the circuit is data: it survives JSON and compares equal, one compiled structure
    back = lspump.model.parameters.Parameters(**json.loads(json.dumps(p.to_dict())))
    assert back == p and back.model_key == p.model_key


def test_ls_line_without_sections_sits_between_the_load_and_the_pump(tmp_path):
    f = write(
        tmp_path / "line.toml",
        '[system]\npump = "thesis"\n[ls_line]\nvolume = "0.05 L"\n'
        'nozzle_diameter = "0.8 mm"\nbleed_diameter = 0\n',
    )
    p = load_system(f).params
    assert [(c.type, c.name) for c in p.circuit.components] == [
        ("pump", "pump"),
        ("fcv", "fcv"),
        ("motor", "motor"),
        ("ls_line", "ls_line"),
    ]
    ports = {c.name: dict(c.ports) for c in p.circuit.components}
    assert ports["pump"]["LS"] == "LS" and ports["ls_line"] == {"a": "L", "b": "LS"}
    assert ports["fcv"] == {"a": "P", "b": "L"} and ports["motor"] == {"a": "L"}
    assert dict(p.circuit.component("motor").options) == {"thesis": True}
    assert p.system.state_names[:8] == ("x1", "x2", "x3", "x4", "x5", "x6", "x7", "x8")
    # without a bleed no flow crosses the nozzle at steady state: the line's pressure is the
    # load pressure and the pump regulates as in the thesis (same operating point)
    op, ref = lspump.trim(p), lspump.trim(lspump.load("thesis"))
    st = op.to_dict()["state"]
    line = [n for n in p.system.state_names if n.startswith("ls_line.")]
    assert line
    for n in line:
        assert st[n] == pytest.approx(st["x3"], rel=1e-9)
    for n, v in ref.to_dict()["state"].items():
        assert st[n] == pytest.approx(v, rel=1e-8, abs=1e-12), n


def test_testbed_pump_set_keeps_its_measured_load(tmp_path):
    f = write(
        tmp_path / "bed.toml",
        '[system]\npump = "table2"\n[ls_line]\nvolume = 5e-5\nnozzle_diameter = 8e-4\n'
        "bleed_diameter = 0\n",
    )
    assert lspump.load("table2").load_model == "testbed"
    p = load_system(f).params
    load = p.circuit.component("load")
    assert load.type == "pressure" and dict(load.options) == {"thesis": True}
    assert "p_load" in p.system.used_inputs and not p.system.has("x3")


def test_component_overrides_apply_and_are_cited(tmp_path):
    f = write(
        tmp_path / "line.toml",
        '[system]\npump = "thesis"\n[ls_line]\nvolume = "0.05 L"\n'
        'nozzle_diameter = "0.8 mm"\nbleed_diameter = "0.4 mm"\n',
    )
    ps = load_system(f, {"ls_line.nozzle_diameter": "0.6mm", "margin": "20bar"})
    assert ps.params.circuit.values()["ls_line.nozzle_diameter"] == pytest.approx(0.6e-3)
    assert ps.params.margin == 2e6
    assert ps.sources["ls_line.nozzle_diameter"].startswith("override")
    # values change, the structure (the compiled model) does not
    assert ps.params.model_key == load_system(f).params.model_key
    assert dataclasses.replace(ps.params).circuit == ps.params.circuit


def test_pump_table_sets_the_pumps_options(tmp_path):
    """With an LS line the spool's displaced flow enters the line by default; [pump]
    spool_displacement = false turns it off, and the two systems differ exactly by the
    displaced flow A_A x5 into the line (the line's rate) and out of the discharge (x1's)."""
    body = '[ls_line]\nvolume = "0.05 L"\nnozzle_diameter = "0.8 mm"\nbleed_diameter = 0\n'
    on = load_system(write(tmp_path / "on.toml", '[system]\npump = "thesis"\n' + body)).params
    off = load_system(
        write(
            tmp_path / "off.toml",
            '[system]\npump = "thesis"\n[pump]\nspool_displacement = false\n' + body,
        )
    ).params
    assert dict(on.circuit.component("pump").options) == {"spool_displacement": True}
    assert dict(off.circuit.component("pump").options) == {"spool_displacement": False}
    x = lspump.trim(on).state.copy()
    names = on.system.state_names
    x[names.index("x5")] = 0.01  # spool moving at 10 mm/s
    d = lspump.model.equations.rhs(on, x) - lspump.model.equations.rhs(off, x)
    q = on.A_A * 0.01
    line = names.index("ls_line.p")
    assert d[line] == pytest.approx(on.beta / 0.05e-3 * q, rel=1e-9)
    assert d[names.index("x1")] == pytest.approx(-on.beta / on.V_pd * q, rel=1e-6)
    others = [i for i in range(len(names)) if i not in (line, names.index("x1"))]
    assert all(d[i] == 0.0 for i in others)
    with pytest.raises(lspump.LspumpError, match=r"\[pump\] spool_displacment.*did you mean"):
        load_system(
            write(
                tmp_path / "bad.toml", '[system]\npump = "thesis"\n[pump]\nspool_displacment = 1\n'
            )
        )


def test_hose_without_sections_feeds_the_thesis_fcv(tmp_path):
    """The hose sits between the pump and the FCV (the FCV takes its oil at the valve block),
    so at the operating point the pump's pressure exceeds the valve block's by the hose's
    laminar drop R q_fcv, R = 128 mu L / (pi D^4) (Hagen-Poiseuille), mu = rho nu."""
    f = write(
        tmp_path / "hose.toml",
        '[system]\npump = "thesis"\n[hose]\nlength = "3 m"\ninner_diameter = "12.7 mm"\n'
        "segments = 1\n",
    )
    p = load_system(f).params
    assert dict(p.circuit.component("fcv").ports)["a"] == "VB"
    op = lspump.trim(p)
    st = op.to_dict()["state"]
    q = lspump.model.equations.flow_breakdown(p, op.state)["q_fcv"]
    R = 128 * p.rho * p.nu * 3.0 / (math.pi * 0.0127**4)
    assert q > 1e-4  # the FCV passes the pump's flow (about 100 L/min)
    assert st["x1"] - st["hose.p1"] == pytest.approx(R * q, rel=1e-6)
