"""``--system FILE.toml`` on every command that takes ``--params``, ``--set COMPONENT.KEY``,
``lspump system show`` (its JSON computed independently from the file's text) and campaign
specs with ``system = "FILE"``.

Real runs: ``trim`` and ``simulate`` on a system file with only [system] equal the runs on
its pump set (the same model); on an LS line without a bleed the operating point is the
thesis's (no steady flow through the nozzle); on a cylinder section the cylinder's cap
pressure at steady state is F/A_cap (the cylinder at constant velocity carries its load)."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

import lspump
from lspump.model.components import LsLine

# every command that takes --params (issue 17, item 4), and phase-plane
COMMANDS = [
    "simulate",
    "trim",
    "linearize",
    "df",
    "orbit",
    "continuation",
    "sweep",
    "sensitivity",
    "reduce",
    "routh",
    "rlocus",
    "phase-plane",
    "efficiency",
    "export-fmu",
    "app",
    "validate",
    "calibrate",
]


@pytest.mark.parametrize("command", COMMANDS)
def test_every_params_command_takes_system(cli, command):
    r = cli(command, "--help")
    assert r.exit_code == 0, r.output
    assert "--system" in r.output and "--params" in r.output


def _only(tmp_path, pump="thesis"):
    f = tmp_path / "only.toml"
    f.write_text(f'[system]\npump = "{pump}"\nname = "only"\n')
    return f


def test_trim_on_a_plain_system_file_is_the_pump_sets_trim(cli, tmp_path):
    f = _only(tmp_path)
    a = cli("trim", "--system", f, "--json")
    b = cli("trim", "--params", "thesis", "--json")
    assert a.exit_code == 0 and b.exit_code == 0, (a.output, b.output)
    da, db = json.loads(a.stdout), json.loads(b.stdout)
    assert da["parameter_set"] == "only"
    assert set(da["state"]) == {"x1", "x2", "x3", "x4", "x5", "x6", "x7", "x8"}
    assert da["state"] == db["state"] and da["eigenvalues"] == db["eigenvalues"]


def test_simulate_on_a_plain_system_file_is_the_pump_sets_run(cli, tmp_path):
    f = _only(tmp_path)
    a = cli("simulate", "--system", f, "--t-end", "0.2", "--json")
    b = cli("simulate", "--params", "thesis", "--t-end", "0.2", "--json")
    assert a.exit_code == 0 and b.exit_code == 0, (a.output, b.output)
    fa, fb = json.loads(a.stdout)["final_state"], json.loads(b.stdout)["final_state"]
    assert fa == fb


def test_system_and_params_exclude_each_other(cli, tmp_path, cli_error):
    r = cli("trim", "--system", _only(tmp_path), "--params", "thesis")
    cli_error(r, "--system", tmp_path, ["only.toml"])
    assert "--params exclude each other" in r.stderr


def _cylinder_system(tmp_path, force=20000.0, bleed="0.3 mm"):
    f = tmp_path / "cyl.toml"
    f.write_text(
        f"""[system]
pump = "thesis"
name = "cyl"
[ls_line]
volume = "0.05 L"
nozzle_diameter = "0.8 mm"
bleed_diameter = "{bleed}"
[[section]]
name = "boom"
area = "10 mm^2"
[section.cylinder]
bore = "50 mm"
rod = "30 mm"
stroke = "1 m"
mass = "500 kg"
force = {force}
"""
    )
    return f


def test_trim_and_simulate_on_a_cylinder_system(cli, tmp_path):
    """The cap pressure carrying a constant force F at steady velocity is F / A_cap plus the
    viscous force c v / A_cap (closed form, the cylinder's force balance at dv/dt = 0)."""
    f = _cylinder_system(tmp_path)
    r = cli("trim", "--system", f, "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    p = lspump.load(f)
    assert set(d["state"]) == set(p.system.state_names)  # every state by its name
    assert {"boom.p", "boom.x", "boom.v", "ls_line.p"} <= set(d["state"])
    vals = p.circuit.values()
    a_cap = math.pi / 4 * vals["boom.bore"] ** 2
    v = d["state"]["boom.v"]
    expected = (vals["boom.force"] + vals["boom.viscous"] * v) / a_cap
    assert d["state"]["boom.p"] == pytest.approx(expected, rel=1e-6)
    r = cli("simulate", "--system", f, "--t-end", "0.2", "--json")
    assert r.exit_code == 0, r.output
    fin = json.loads(r.stdout)["final_state"]
    assert set(fin) == set(p.system.state_names)


def test_ls_line_system_trims_to_the_thesis_operating_point(cli, tmp_path):
    f = tmp_path / "line.toml"
    f.write_text(
        '[system]\npump = "thesis"\n[ls_line]\nvolume = "0.05 L"\n'
        'nozzle_diameter = "0.8 mm"\nbleed_diameter = 0\n'
    )
    r = cli("trim", "--system", f, "--json")
    assert r.exit_code == 0, r.output
    st = json.loads(r.stdout)["state"]
    ref = json.loads(cli("trim", "--params", "thesis", "--json").stdout)["state"]
    for k, v in ref.items():
        assert st[k] == pytest.approx(v, rel=1e-8, abs=1e-12), k
    assert st["ls_line.p"] == pytest.approx(st["x3"], rel=1e-9)


def test_set_component_key_changes_the_value_shown(cli, tmp_path):
    f = _cylinder_system(tmp_path)
    r = cli(
        "system",
        "show",
        f,
        "--json",
        "--set",
        "boom.mass=750kg",
        "--set",
        "ls_line.nozzle_diameter=0.6mm",
    )
    assert r.exit_code == 0, r.output
    rows = {x["key"]: x for x in json.loads(r.stdout)["parameters"]}
    assert rows["boom.mass"]["value"] == 750.0
    assert rows["ls_line.nozzle_diameter"]["value"] == pytest.approx(0.6e-3)
    assert rows["boom.mass"]["source"] == "override boom.mass=750kg"


SMALL = """[system]
pump = "thesis"
name = "small"
source = "test bench"
[ls_line]
volume = { value = 0.05, unit = "L", source = "drawing 7" }
nozzle_diameter = "0.8 mm"
bleed_diameter = 0
"""


def test_system_show_json_is_the_files_content(cli, tmp_path):
    """Every entry of the document from the file's text and the documented conventions: the
    thesis circuit's components and states (x1 .. x8, units of Eq. 1), the LS line's state,
    the inputs A_o and omega_p, the pump set's values with their sources, then the line's
    keys: the file's values converted by hand, the rest at their declared defaults."""
    f = tmp_path / "small.toml"
    f.write_text(SMALL)
    r = cli("system", "show", f, "--json")  # its speed: benchmarks/bench_system.py
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["name"] == "small"
    assert doc["components"] == [
        {"name": "pump", "type": "pump"},
        {"name": "fcv", "type": "fcv"},
        {"name": "motor", "type": "motor"},
        {"name": "ls_line", "type": "ls_line"},
    ]
    units = {
        "x1": "Pa",
        "x2": "Pa",
        "x3": "Pa",
        "x4": "m",
        "x5": "m/s",
        "x6": "m",
        "x7": "m/s",
        "x8": "rad/s",
    }
    owner = {k: ("motor" if k in ("x3", "x8") else "pump") for k in units}
    expected_states = [{"name": k, "unit": u, "component": owner[k]} for k, u in units.items()]
    assert doc["states"][:8] == expected_states
    line_states = doc["states"][8:]
    assert line_states == [{"name": "ls_line.p", "unit": "Pa", "component": "ls_line"}]
    assert doc["inputs"] == [{"name": "A_o", "unit": "m^2"}, {"name": "omega_p", "unit": "rad/s"}]
    pump = lspump.load_set("thesis")
    fields = [
        fl for fl in dataclasses.fields(pump.params) if fl.name not in ("circuit", "load_model")
    ]
    expected = [
        {
            "key": fl.name,
            "value": getattr(pump.params, fl.name),
            "unit": fl.metadata["unit"],
            "source": pump.sources.get(fl.name, "default"),
        }
        for fl in fields
    ]
    rows = doc["parameters"]
    assert rows[: len(expected)] == expected
    line = {x["key"]: x for x in rows[len(expected) :]}
    assert line["ls_line.volume"] == {
        "key": "ls_line.volume",
        "value": 0.05e-3,
        "unit": "m^3",
        "source": "drawing 7",
    }
    assert line["ls_line.nozzle_diameter"] == {
        "key": "ls_line.nozzle_diameter",
        "value": 0.8e-3,
        "unit": "m",
        "source": "test bench",
    }
    assert line["ls_line.bleed_diameter"]["value"] == 0.0
    assert all(k.startswith("ls_line.") for k in line)
    declared = {p.key: p for p in LsLine.parameters}
    for k, p in declared.items():  # the keys the file leaves out: their defaults
        if k not in ("volume", "nozzle_diameter", "bleed_diameter"):
            assert line[f"ls_line.{k}"]["value"] == p.default
            assert line[f"ls_line.{k}"]["source"].startswith("default")
    # the text form is a table of the same
    r = cli("system", "show", f)
    assert r.exit_code == 0 and "ls_line.p" in r.stdout and "drawing 7" in r.stdout


def test_campaign_spec_with_a_system(tmp_path):
    """``system = "FILE"`` relative to the spec, COMPONENT.KEY in [overrides] and [vary]; the
    base is the system's; a spec that names a plain system file hashes as its pump set (the
    same designs), and the example specs keep their hashes (computed before systems)."""
    from lspump.campaign.spec import CampaignSpec, load_spec, parse_spec

    (tmp_path / "systems").mkdir()
    _cylinder_system(tmp_path / "systems")
    spec = tmp_path / "c.toml"
    spec.write_text(
        """[campaign]
system = "systems/cyl.toml"
sampler = "grid"
[overrides]
"boom.mass" = "800 kg"
[vary]
"ls_line.nozzle_diameter" = { low = "0.5 mm", high = "1 mm", n = 3 }
K_AG = { values = [5.0, 10.0] }
"""
    )
    s = load_spec(spec)
    assert s.system == "systems/cyl.toml" and s.keys == ("ls_line.nozzle_diameter", "K_AG")
    assert s.base.circuit.values()["boom.mass"] == 800.0
    assert list(s.vary[0].axis()) == pytest.approx([0.5e-3, 0.75e-3, 1e-3])
    assert s.n_designs == 6
    back = CampaignSpec.from_dict(json.loads(json.dumps(s.to_dict())))
    assert back.spec_hash == s.spec_hash and back.system == s.system
    # a plain system file is its pump set: the same identity, the same hash
    (tmp_path / "only.toml").write_text('[system]\npump = "thesis"\n')
    body = '\nsampler = "grid"\n[vary]\nK_AG = { values = [5.0, 10.0] }\n'
    a = parse_spec('[campaign]\nsystem = "only.toml"' + body, base_dir=tmp_path)
    b = parse_spec('[campaign]\nparams = "thesis"' + body, base_dir=tmp_path)
    assert a.spec_hash == b.spec_hash
    from pathlib import Path

    ex = Path(__file__).resolve().parents[1] / "examples"
    assert load_spec(ex / "tolerance_scenario2.toml").spec_hash == (
        "5d73923434cb531a457bf9bdf0f7a8743840d331366ed9e84aaf80ee93cbecf4"
    )
    assert load_spec(ex / "sobol_screen.toml").spec_hash == (
        "fdb42c06b7f1e864186a24e6c49dcc0141d1f1a38ae933e1d196532a73a2261b"
    )


def test_campaign_tolerance_on_a_component_key(tmp_path):
    from lspump.campaign.spec import parse_spec

    _cylinder_system(tmp_path)
    s = parse_spec(
        '[campaign]\nsystem = "cyl.toml"\nsampler = "montecarlo"\nn = 8\n[tolerance]\n'
        '"ls_line.nozzle_diameter" = { dist = "uniform", half_width = "0.02 mm" }\n',
        base_dir=tmp_path,
    )
    (tol,) = s.tolerance
    assert tol.nominal == pytest.approx(0.8e-3) and tol.width == pytest.approx(2e-5)


def test_campaign_run_with_a_system_evaluates_its_designs(tmp_path):
    from lspump.campaign.engine import run_campaign
    from lspump.campaign.spec import parse_spec

    _cylinder_system(tmp_path)
    s = parse_spec(
        '[campaign]\nsystem = "cyl.toml"\nsampler = "grid"\n[vary]\n'
        '"ls_line.nozzle_diameter" = { values = ["0.6 mm", "0.9 mm"] }\n',
        base_dir=tmp_path,
    )
    res = run_campaign(s, tmp_path / "store", engine="serial")
    df = lspump.load(tmp_path / "store").to_frame()
    assert len(df) == 2 and list(df["ls_line.nozzle_diameter"]) == pytest.approx([6e-4, 9e-4])
    # each row is the design's own trim: the first design's eigenvalue status matches a
    # direct trim of the same design
    p = s.base.replace(**{"ls_line.nozzle_diameter": 6e-4})
    op = lspump.trim(p)
    assert bool(df["stable"].iloc[0]) == bool(op.stable)
    assert res is not None


def test_campaign_unquoted_component_keys_read_as_quoted(tmp_path):
    """TOML reads ``ls_line.volume = {...}`` as a nested table; the spec takes it as the
    component key, the same spec (same hash) as the quoted form."""
    from lspump.campaign.spec import parse_spec

    _cylinder_system(tmp_path)
    head = '[campaign]\nsystem = "cyl.toml"\nsampler = "grid"\n'
    a = parse_spec(
        head + '[overrides]\nboom.mass = "800 kg"\n[vary]\n'
        'ls_line.volume = { values = ["0.02 L", "0.05 L"] }\n',
        base_dir=tmp_path,
    )
    b = parse_spec(
        head + '[overrides]\n"boom.mass" = "800 kg"\n[vary]\n'
        '"ls_line.volume" = { values = ["0.02 L", "0.05 L"] }\n',
        base_dir=tmp_path,
    )
    assert a.keys == ("ls_line.volume",) and a.overrides == {"boom.mass": 800.0}
    assert a.spec_hash == b.spec_hash
