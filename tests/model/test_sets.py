"""Parameter sets: the built-in cited files, inheritance, user files, assignments."""

import math

import pytest

from lspump.errors import LspumpError
from lspump.model import sets as P


def test_all_builtin_sets_load():
    names = P.list_sets()
    assert {"appendix-c", "thesis", "thesis-scenario2", "thesis-scenario3", "table2"} <= set(names)
    for n in names:
        ps = P.load_set(n)
        assert ps.meta["source"], n


def test_thesis_differs_from_appendix_c_only_in_load_volume():
    a = P.load("appendix-c").to_dict()
    t = P.load("thesis").to_dict()
    diff = {k for k in a if a[k] != t[k]}
    assert diff == {"V_L"}
    assert a["V_L"] == 0.0002 and t["V_L"] == 0.002


def test_scenarios_scale_one_area_and_keep_the_spring():
    t = P.load("thesis")
    s2 = P.load("thesis-scenario2")
    s3 = P.load("thesis-scenario3")
    assert s2.A_control == pytest.approx(0.34 * t.A_control)
    assert s2.A_bias == t.A_bias
    assert s3.A_bias == pytest.approx(0.5 * t.A_bias)
    assert s2.y_p == t.y_p == s3.y_p


def test_table2_values():
    p = P.load("table2")
    assert p.beta == 2.8e9 and p.margin == 2.9e6
    assert p.omega_p == pytest.approx(500 * 2 * math.pi / 60)
    assert p.load_model == "testbed" and p.n_states == 6


def test_unknown_set_and_assignment_errors():
    with pytest.raises(LspumpError, match="did you mean thesis"):
        P.load_set("thesi")
    with pytest.raises(LspumpError, match="expected KEY=VALUE"):
        P.parse_assignments(["margin"])


def test_user_toml_file(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text(
        '[meta]\nname = "mine"\nbase = "thesis"\nsource = "test"\n'
        '[parameters]\nmargin = { value = 25, unit = "bar" }\n'
    )
    ps = P.load_set(f)
    assert ps.name == "mine" and ps.params.margin == pytest.approx(2.5e6)
    f.write_text('[meta]\nbase = "thesis"\n[parameters]\nmargn = 1\n')
    with pytest.raises(LspumpError, match="margin"):
        P.load_set(f)
