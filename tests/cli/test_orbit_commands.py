"""``lspump orbit``, ``lspump continuation`` and ``lspump scoreboard``: JSON contracts, files,
and one-line errors with exit status 2."""

import json

import pandas as pd
import pytest
from helpers import stability_boundary
from regression_values import assert_regression
from typer.testing import CliRunner

import lspump
from lspump.cli import app

runner = CliRunner()
STATES = {f"x{i}" for i in range(1, 9)}


def run(*args):
    return runner.invoke(app, list(args))


def test_orbit_json_contract_scenario2(tmp_path):
    out, plots = tmp_path / "orbit.parquet", tmp_path / "figs"
    r = run(
        "orbit", "--params", "thesis-scenario2", "--json", "--out", str(out), "--plot", str(plots)
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert set(d) >= {
        "converged",
        "residual",
        "period_s",
        "frequency_hz",
        "floquet_multipliers",
        "trivial_multiplier_error",
        "stable",
        "amplitude",
        "min",
        "max",
        "contact_fraction",
    }
    assert d["converged"] is True and d["residual"] <= 1e-5
    assert_regression(d["frequency_hz"], "orbit_scenario2_frequency_hz")
    assert d["period_s"] == pytest.approx(1 / d["frequency_hz"])
    assert len(d["floquet_multipliers"]) == 8
    assert all(len(m) == 2 for m in d["floquet_multipliers"])
    assert d["trivial_multiplier_error"] < 1e-5 and d["stable"] is True
    for k in ("amplitude", "min", "max"):
        assert set(d[k]) == STATES
    assert all(d["max"][n] - d["min"][n] == pytest.approx(d["amplitude"][n]) for n in STATES)
    assert set(d["contact_fraction"]) == {
        "spool_low",
        "spool_high",
        "actuator_full_stroke",
        "actuator_zero_stroke",
        "vented_branch",
    }
    assert 0.005 < d["contact_fraction"]["actuator_full_stroke"] < 0.02
    df = pd.read_parquet(out)
    assert df.columns[0] == "t [s]" and df["t [s]"].iloc[-1] == pytest.approx(d["period_s"])
    assert sorted(p.name for p in plots.iterdir()) == [
        "orbit_phase_portraits.png",
        "orbit_states.png",
    ]


def test_orbit_of_a_stable_design_exits_2_with_the_reason():
    r = run("orbit", "--params", "thesis")
    assert r.exit_code == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: no cycle")
    assert "settles" in lines[0] and "linearly stable" in lines[0]
    assert r.stdout == ""


def test_continuation_json_contract_hopf_and_cycles(tmp_path):
    """K_AG 10 -> 14 on scenario 2: one supercritical Hopf point (11.777 N s/m, 42.21 Hz),
    equilibria unstable below it and stable above, and the cycle branch born there."""
    out = tmp_path / "c.csv"
    r = run(
        "continuation",
        "--params",
        "thesis-scenario2",
        "--vary",
        "K_AG=10:14",
        "--max-cycle-points",
        "6",
        "--json",
        "--out",
        str(out),
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert set(d) >= {"equilibria", "bifurcations", "cycles"}
    # independent reference: bisection of trim's stability verdict (fresh Newton solves)
    k_hopf, hz = stability_boundary(lspump.load("thesis-scenario2"), "K_AG", 10.0, 14.0)
    assert d["equilibria"]  # never an empty loop
    for e in d["equilibria"]:
        assert set(e) >= {"value", "branch", "stable", "max_real"}
        assert e["stable"] == (e["max_real"] < 0) == (e["value"] > k_hopf)
    hopf = [b for b in d["bifurcations"] if b["type"] == "hopf"]
    assert len(hopf) == 1
    assert hopf[0]["value"] == pytest.approx(k_hopf, rel=1e-8)
    assert hopf[0]["frequency_hz"] == pytest.approx(hz, rel=1e-6)
    assert hopf[0]["criticality"] == "supercritical"
    assert {b["type"] for b in d["bifurcations"]} <= {
        "hopf",
        "fold",
        "fold_cycle",
        "period_doubling",
        "torus",
        "branch_change",
    }
    assert d["cycles"]
    for c in d["cycles"]:
        assert set(c) >= {"value", "frequency_hz", "period_s", "stable", "amplitude"}
        assert set(c["amplitude"]) == STATES
        assert c["value"] <= hopf[0]["value"] + 1e-9  # supercritical: born towards K_AG < Hopf
    assert out.exists() and out.stat().st_size > 0


def test_continuation_accepts_units_in_the_span():
    from lspump.cli.orbits import parse_span

    assert parse_span("margin=18bar:26bar") == ("margin", 1.8e6, 2.6e6)
    assert parse_span("V_L=2L:3L") == ("V_L", pytest.approx(0.002), pytest.approx(0.003))


@pytest.mark.parametrize(
    "args,needle",
    [
        (("continuation", "--vary", "K_AG"), "KEY=START:STOP"),
        (("continuation", "--vary", "K_AG=1:1"), "START equals STOP"),
        (("continuation", "--vary", "K_AG=1:2:3"), "KEY=START:STOP"),
        (("continuation", "--vary", "bogus=1:2"), "unknown parameter 'bogus'"),
        (("continuation", "--vary", "load_model=1:2"), "not a numeric parameter"),
        (("continuation", "--vary", "margin=18barr:20bar"), "unknown unit"),
        (("continuation", "--vary", "K_AG=1:2", "--segments", "1"), "--segments"),
        (("continuation", "--vary", "K_AG=1:2", "--max-cycle-points", "0"), "--max-cycle-points"),
        (("continuation", "--vary", "K_AG=1:2", "--plot", "x.txt"), "--plot"),
        (("orbit", "--segments", "0"), "--segments"),
        (("orbit", "--tol", "-1"), "--tol: tol must be a number in (0, 0.1], got -1"),
        (("orbit", "--max-iter", "0"), "--max-iter: max_iter must be a whole number in [1,"),
        (("orbit", "--min-period-ratio", "1.5"), "--min-period-ratio: "),
        (("orbit", "--settle-t-max", "0"), "--settle-t-max: t_max must be a number in (0, 3600]"),
        (("orbit", "--settle-tol", "2"), "--settle-tol: settle_tol must be a number"),
        (("continuation", "--vary", "K_AG=1:2", "--h0", "1"), "--h0: h0 must lie between"),
        (("continuation", "--vary", "K_AG=1:2", "--cycle-tol", "0"), "--cycle-tol: "),
        (("continuation", "--vary", "K_AG=1:2", "--max-points", "1"), "--max-points: "),
        (("continuation", "--vary", "K_AG=1:2", "--hopf-xtol", "-1e-9"), "--hopf-xtol: "),
        (("orbit", "--out", "orbit.txt"), "--out"),
        (("orbit", "--params", "nope"), "unknown parameter set 'nope'"),
        (("scoreboard", "--random", "-1"), "--random"),
        (("scoreboard", "--workers", "0"), "--workers"),
        (("scoreboard", "--out", "s.xlsx"), "--out"),
    ],
)
def test_bad_options_one_line_exit_2(args, needle, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = run(*args)
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], lines
    assert list(tmp_path.iterdir()) == []


def test_scoreboard_cli_json_and_table(tmp_path):
    out = tmp_path / "sb.csv"
    r = run("scoreboard", "--random", "1", "--workers", "1", "--json", "--out", str(out))
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["n_designs"] == 21
    assert set(d["confusion"]) == {"eigenvalues", "df_actuator", "df_spool"}
    for m in d["confusion"].values():
        assert sum(m.values()) == 21
    df = pd.read_csv(out)
    assert len(df) == 21 and {"design", "exact", "hunts", "spool_existence"} <= set(df.columns)


def test_continuation_overlay_adds_df_and_simulations(tmp_path):
    plot = tmp_path / "diagram.png"
    r = run(
        "continuation",
        "--params",
        "thesis-scenario2",
        "--vary",
        "K_AG=11.7:12.2",
        "--max-cycle-points",
        "3",
        "--overlay",
        "2",
        "--t-sim",
        "1",
        "--plot",
        str(plot),
        "--json",
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert [s["value"] for s in d["simulations"]] == [11.7, 12.2]
    assert all(s["state"] in ("settled", "cycle", "transient") for s in d["simulations"])
    assert isinstance(d["df_predictions"], list)
    assert plot.stat().st_size > 10_000


@pytest.mark.parametrize(
    "args,needle",
    [(("--overlay", "-1"), "--overlay"), (("--overlay", "2", "--t-sim", "0"), "--t-sim")],
)
def test_continuation_overlay_bad_options(args, needle, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = run("continuation", "--vary", "K_AG=1:2", *args)
    assert r.exit_code == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_continuation_flags_reach_the_algorithm_and_the_json():
    """--h-max caps the equilibrium steps (each step along K_AG at most h_max of the range:
    the tangent's parameter component is at most 1) and the JSON records the options."""
    counts = {}
    for h_max in ("0.1", "0.02"):
        r = run("continuation", "--vary", "K_AG=10:14", "--no-cycles", "--h-max", h_max, "--json")
        assert r.exit_code == 0, r.output
        d = json.loads(r.stdout)
        assert d["options"]["h_max"] == float(h_max) and d["options"]["segments"] == 4
        v = [e["value"] for e in d["equilibria"]]
        assert max(b - a for a, b in zip(v, v[1:])) <= float(h_max) * 4 * (1 + 1e-9)
        counts[h_max] = len(v)
        (h,) = [b for b in d["bifurcations"] if b["type"] == "hopf"]
        # the same point either way: a bisection of trim's stability verdicts
        k_hopf, _ = stability_boundary(lspump.load("thesis-scenario2"), "K_AG", 10.0, 14.0)
        assert h["value"] == pytest.approx(k_hopf, rel=1e-8)
    assert counts["0.02"] > counts["0.1"] + 20
