"""CLI contract: command names, JSON keys, exit status 2 with one stderr line."""

import json

import pytest
from typer.testing import CliRunner

from lspump.cli import app

runner = CliRunner()


def run(*args):
    return runner.invoke(app, list(args))


def test_params_list_and_show_json():
    r = run("params", "list", "--json")
    assert r.exit_code == 0
    names = {d["name"] for d in json.loads(r.stdout)}
    assert "thesis" in names and "appendix-c" in names
    r = run("params", "show", "thesis", "--json")
    recs = json.loads(r.stdout)
    assert all(set(d) == {"key", "value", "unit", "symbol", "description"} for d in recs)
    byk = {d["key"]: d for d in recs}
    assert byk["V_L"]["value"] == 0.002 and byk["V_L"]["unit"] == "m^3"


def test_simulate_json_contract(tmp_path):
    out = tmp_path / "run.csv"
    r = run(
        "simulate",
        "--params",
        "thesis",
        "--t-end",
        "0.5",
        "--out",
        str(out),
        "--json",
        "--set",
        "margin=21bar",
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert set(d) >= {
        "parameter_set",
        "t_end",
        "wall_seconds",
        "final_state",
        "window",
        "signals",
        "solver",
    }
    assert set(d["final_state"]) == {f"x{i}" for i in range(1, 9)}
    assert d["window"] == [0.25, 0.5]
    assert set(d["signals"]) == {f"x{i}" for i in range(1, 9)} | {"swash_angle", "margin_pressure"}
    for m in d["signals"].values():
        assert set(m) == {"min", "max", "mean", "peak_to_peak", "dominant_frequency_hz"}
    assert out.exists()


def test_trim_json_contract():
    r = run("trim", "--params", "thesis", "--json")
    d = json.loads(r.stdout)
    assert d["branch"] == "upper" and d["stable"] is True
    assert len(d["eigenvalues"]) == 8


@pytest.mark.parametrize(
    "args,needle",
    [
        (("trim", "--params", "nope"), "unknown parameter set 'nope'"),
        (("trim", "--set", "bogus=1"), "unknown parameter 'bogus'"),
        (("trim", "--set", "m_spool=-1"), "m_spool"),
        (("trim", "--set", "margin=21barr"), "unknown unit"),
        (("simulate", "--t-end", "-1"), "--t-end"),
        (("params", "show", "thesis", "--set", "V_L"), "KEY=VALUE"),
    ],
)
def test_errors_exit_2_with_one_line(args, needle):
    r = run(*args)
    assert r.exit_code == 2
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and needle in err[0]
    assert "Traceback" not in r.output


def test_no_half_written_output(tmp_path):
    bad = tmp_path / "missing" / "run.parquet"
    r = run("simulate", "--t-end", "0.1", "--out", str(bad))
    assert r.exit_code == 2 and not bad.exists()
    r = run("simulate", "--t-end", "0.1", "--out", str(tmp_path / "run.xlsx"))
    assert r.exit_code == 2 and list(tmp_path.iterdir()) == []


def test_df_json_contract():
    r = run("df", "--params", "thesis-scenario2", "--case", "spool", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert set(d) >= {
        "case",
        "G",
        "open_loop_rhp_poles",
        "closed_loop_stable",
        "intersections",
        "filtering",
    }
    assert set(d["G"]) == {"gain", "zeros", "poles"}
    assert all(len(z) == 2 for z in d["G"]["poles"])
    assert {"omega", "frequency_hz", "amplitude", "stable"} <= set(d["intersections"][0])
    assert "holds" in d["filtering"]


def test_df_case_without_linear_range_is_an_error():
    r = run("df", "--params", "thesis-scenario3", "--case", "spool")
    assert r.exit_code == 2 and "no linear range" in r.stderr


def test_linearize_json():
    r = run("linearize", "--params", "thesis", "--json", "--compare-appendix-b")
    d = json.loads(r.stdout)
    assert len(d["A"]) == 8 and d["inputs"] == ["A_o", "omega_p"]
    assert any(row["entry"] == "df5/dx1" for row in d["appendix_b_comparison"])


def test_study_json_and_report(tmp_path):
    rep = tmp_path / "s3.html"
    r = run("study", "scenario3", "--t-end", "1", "--json", "--report", str(rep))
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["operating_point"]["branch"] == "lower"
    assert "no linear range" in d["cases"][1]["reason"]
    assert rep.exists()
    r = run("study", "scenario3", "--report", str(tmp_path / "nope" / "x.html"))
    assert r.exit_code == 2 and not (tmp_path / "nope").exists()


def test_sweep_cli(tmp_path):
    out, png = tmp_path / "s.csv", tmp_path / "map.png"
    r = run(
        "sweep",
        "--vary",
        "area_factor_control=0.4:1.0:3",
        "--vary",
        "margin=20bar:22bar:2",
        "--out",
        str(out),
        "--plot",
        str(png),
        "--json",
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["keys"] == ["area_factor_control", "margin"] and len(d["rows"]) == 6
    assert out.exists() and png.exists()
    r = run("sweep", "--vary", "bogus=1:2:3")
    assert r.exit_code == 2 and "unknown parameter 'bogus'" in r.stderr
