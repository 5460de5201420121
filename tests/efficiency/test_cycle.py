"""Work-cycle TOML files: the two shipped examples, unit conversion, and one clear error per
mistake naming the file, the line, the table, the key and the valid range."""

import math
from pathlib import Path

import numpy as np
import pytest

import lspump
from lspump.efficiency.cycle import fcv_area_for_flow, load_cycle, parse_cycle
from lspump.errors import LspumpError, LspumpTypeError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "cycles"
EXCAVATOR = EXAMPLES / "excavator_dig_lift_swing_dump.toml"
DUTY = EXAMPLES / "duty_step_ramp.toml"

GOOD = """\
[cycle]
name = "t"
source = "test"
params = "thesis"
dt = "1 ms"

[[phase]]
name = "a"
end = "1 s"

[[phase]]
name = "b"
end = "2500 ms"

[inputs.A_o]
unit = "mm^2"
points = [[0, 37.5], [1, 37.5], ["1.5 s", "0.2 cm^2"], [2.5, 20]]

[inputs.omega_p]
value = "1500 rpm"
"""


def test_examples_load_with_sources_and_phases():
    exc = load_cycle(EXCAVATOR)
    assert exc.params == "table2" and exc.duration == 16.0 and exc.dt == 1e-4
    assert [p.name for p in exc.phases] == ["dig", "lift-swing", "dump", "swing-back", "stand-by"]
    assert set(exc.schedules) == {"p_load", "flow", "omega_p"}
    assert "judgement" in exc.source and all(exc.input_sources.values())
    assert exc.schedules["p_load"].values.max() == pytest.approx(21e6)
    assert exc.schedules["flow"].values.max() == pytest.approx(150 / 60000)
    assert exc.schedules["omega_p"].values[0] == pytest.approx(1800 * 2 * math.pi / 60)
    duty = load_cycle(DUTY)
    assert duty.params == "thesis" and duty.duration == 16.0
    assert set(duty.schedules) == {"A_o", "omega_p"}
    assert duty.schedules["A_o"](0.0) == pytest.approx(3.75e-5)  # App. C's FCV area
    assert duty.schedules["A_o"](3.0) == pytest.approx(2.0e-5)
    assert duty.schedules["omega_p"](11.0) == pytest.approx(1500 * 2 * math.pi / 60)
    # every phase of both is contiguous from 0 to the end
    for c in (exc, duty):
        ends = [p.t1 for p in c.phases]
        assert [p.t0 for p in c.phases] == [0.0] + ends[:-1] and ends[-1] == c.duration


def test_units_and_mixed_texts():
    c = parse_cycle(GOOD, source="good.toml")
    s = c.schedules["A_o"]
    assert np.allclose(s.times, [0, 1, 1.5, 2.5])
    assert np.allclose(s.values, [37.5e-6, 37.5e-6, 20e-6, 20e-6])
    assert c.duration == 2.5 and c.dt == 1e-3 and c.start == "trim"
    assert [(p.name, p.t0, p.t1) for p in c.phases] == [("a", 0, 1), ("b", 1, 2.5)]
    u = c.inputs(lspump.load("thesis"))
    assert u.omega_p(0.3) == pytest.approx(1500 * 2 * math.pi / 60)
    assert u.p_load(1.0) == 0.0  # unset: the set's constant


def test_flow_demand_becomes_the_fcv_area_at_the_margin():
    """A flow schedule gives the FCV area that passes it at the set's margin through the
    model's own orifice: the model's FCV flow at margin = the demand, to rounding."""
    from lspump.model.equations import flow_breakdown

    p = lspump.load("table2")
    q = 60 / 60000
    a = float(fcv_area_for_flow(p, q))
    assert a == pytest.approx(q / (p.C_d * math.sqrt(2 * p.margin / p.rho)), rel=1e-4)
    x = np.zeros(p.n_states)
    x[0] = 10e6 + p.margin
    d = flow_breakdown(p, x, [a, p.omega_p, 10e6])
    assert d["q_fcv"] == pytest.approx(q, rel=1e-12)
    text = GOOD.replace('[inputs.A_o]\nunit = "mm^2"', '[inputs.flow]\nunit = "L/min"')
    c = parse_cycle(
        text.replace('"0.2 cm^2"', '"20 L/min"').replace('params = "thesis"', 'params = "table2"')
    )
    assert c.inputs(p).A_o(2.0) == pytest.approx(float(fcv_area_for_flow(p, 20 / 60000)))


def test_duration_defaults_to_the_last_breakpoint_without_phases():
    text = "\n".join(
        ln
        for ln in GOOD.splitlines()
        if not ln.startswith(("[[phase]]", 'name = "a"', 'name = "b"', "end ="))
    )
    c = parse_cycle(text)
    assert c.duration == 2.5 and [p.name for p in c.phases] == ["cycle"]


def _sub(old, new, text=GOOD):
    assert old in text, old
    return text.replace(old, new, 1)


# (TOML text, substrings the one-line error must contain)
BAD = {
    "not toml": ("[cycle\nname=1", ["bad.toml:1", "not valid TOML"]),
    "no cycle table": ("[inputs.A_o]\nvalue = 1e-5\n", ["no [cycle] table"]),
    "unknown table": (
        GOOD + "\n[overrides]\nK_AG = 3\n",
        ["bad.toml:22", "unknown table or key [overrides]"],
    ),
    "unknown cycle key": (
        _sub('dt = "1 ms"', 'dtt = "1 ms"'),
        ["bad.toml:5", "[cycle] dtt", "did you mean 'dt'"],
    ),
    "no name": (_sub('name = "t"\n', ""), ["[cycle]", "name"]),
    "no source": (
        _sub('source = "test"\n', ""),
        ["bad.toml:1", "[cycle]: source: missing", "say where the cycle's numbers"],
    ),
    "bad start": (
        _sub('dt = "1 ms"', 'start = "warm"'),
        ["bad.toml:5", "[cycle] start", "'trim'", "'rest'"],
    ),
    "dt out of range": (
        _sub('dt = "1 ms"', 'dt = "1 s"'),
        ["bad.toml:5", "[cycle] dt", "outside 1e-06 .. 0.01 s"],
    ),
    "dt wrong unit": (_sub('dt = "1 ms"', 'dt = "1 bar"'), ["[cycle] dt", "Pa unit"]),
    "dt not dividing": (_sub('dt = "1 ms"', 'dt = "0.7 ms"'), ["bad.toml:5", "not a whole number"]),
    "duration mismatch": (
        _sub('dt = "1 ms"', 'dt = "1 ms"\nduration = "3 s"'),
        ["bad.toml:6", "[cycle] duration", "last phase ends at 2.5 s"],
    ),
    "phase without end": (
        _sub('end = "1 s"\n', ""),
        ["bad.toml:7", "[[phase]] #1", "the time the phase ends"],
    ),
    "phase going back": (
        _sub('end = "2500 ms"', 'end = "0.5 s"'),
        ["bad.toml:13", "[[phase]] #2 end", "must end after the previous one"],
    ),
    "phase name twice": (
        _sub('name = "b"', 'name = "a"'),
        ["bad.toml:12", "[[phase]] #2 name", "used twice"],
    ),
    "phase unknown key": (
        _sub('name = "b"', 'name = "b"\nstart = 1'),
        ["bad.toml:13", "[[phase]] #2 start", "unknown key"],
    ),
    "unknown input": (
        _sub("[inputs.omega_p]", "[inputs.omega]"),
        ["bad.toml:19", "[inputs.omega]", "did you mean 'omega_p'"],
    ),
    "unknown input field": (
        _sub('unit = "mm^2"', 'units = "mm^2"'),
        ["bad.toml:16", "[inputs.A_o] units", "did you mean 'unit'"],
    ),
    "unit of another quantity": (
        _sub('unit = "mm^2"', 'unit = "bar"'),
        ["bad.toml:16", "[inputs.A_o] unit", "Pa unit", "m^2"],
    ),
    "unknown unit": (
        _sub('unit = "mm^2"', 'unit = "mm^3x"'),
        ["[inputs.A_o] unit", "unknown unit"],
    ),
    "value out of range": (
        _sub("[2.5, 20]", "[2.5, -20]"),
        ["bad.toml:17", "[inputs.A_o] points", "point 4", "-20 mm^2", "outside 0 .. 100000 mm^2"],
    ),
    "text value of another quantity": (
        _sub('"0.2 cm^2"', '"20 bar"'),
        ["[inputs.A_o] points", "Pa unit"],
    ),
    "times not increasing": (
        _sub("[1, 37.5]", "[0, 37.5]"),
        ["bad.toml:17", "point 2: time 0 s does not increase"],
    ),
    "negative time": (_sub("[0, 37.5]", "[-1, 37.5]"), ["point 1: time -1 s is outside"]),
    "points not pairs": (
        _sub("[[0, 37.5], [1, 37.5]", "[[0, 37.5, 1], [1, 37.5]"),
        ["bad.toml:17", "[time, value] pairs"],
    ),
    "points and value": (
        _sub('value = "1500 rpm"', 'value = "1500 rpm"\npoints = [[0, 1]]'),
        ["bad.toml:19", "[inputs.omega_p]", "either 'points'"],
    ),
    "speed out of range": (
        _sub('value = "1500 rpm"', 'value = "30000 rpm"'),
        ["bad.toml:20", "[inputs.omega_p] value", "30000 rpm", "outside 0 .. 19098.6 rpm"],
    ),
    "boolean value": (
        _sub('value = "1500 rpm"', "value = true"),
        ["[inputs.omega_p] value", "not a number"],
    ),
    "area and flow": (
        GOOD + '\n[inputs.flow]\nvalue = "20 L/min"\n',
        ["bad.toml:22", "[inputs.flow]", "not both"],
    ),
    "breakpoint after the end": (
        _sub("[2.5, 20]", "[3.5, 20]"),
        ["bad.toml:17", "[inputs.A_o] points", "after the end"],
    ),
    "load pressure out of range": (
        GOOD + '\n[inputs.p_load]\nvalue = "150 MPa"\n',
        ["bad.toml:23", "[inputs.p_load] value", "150 MPa", "outside -0.1 .. 100 MPa"],
    ),
    "no schedule": ("[cycle]\nname = 'x'\nsource = 's'\nduration = 1\n", ["no schedule"]),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_cycle_is_one_clear_error(case):
    text, needles = BAD[case]
    with pytest.raises(LspumpError) as e:
        parse_cycle(text, source="bad.toml")
    msg = str(e.value)
    assert "\n" not in msg
    for n in needles:
        assert n in msg, (n, msg)


def test_load_pressure_needs_the_test_bed_mode(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text(GOOD + '\n[inputs.p_load]\nvalue = "10 MPa"\n')
    c = load_cycle(f)
    with pytest.raises(
        LspumpError,
        match=r"c\.toml:22: \[inputs\.p_load\]: the load pressure "
        r"is an input only in the test-bed mode",
    ):
        c.inputs(lspump.load("thesis"))
    assert c.inputs(lspump.load("table2")).p_load(1.0) == 10e6


def test_file_errors(tmp_path):
    with pytest.raises(LspumpError, match="not found"):
        load_cycle(tmp_path / "none.toml")
    with pytest.raises(LspumpError, match="is a folder"):
        load_cycle(tmp_path)
    (tmp_path / "latin1.toml").write_bytes("[cycle]\nname = 'M\xfcller'\n".encode("latin-1"))
    with pytest.raises(LspumpError, match="not UTF-8"):
        load_cycle(tmp_path / "latin1.toml")
    with pytest.raises(LspumpTypeError):
        load_cycle(3)
