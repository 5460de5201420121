"""``lspump simulate --input NAME=SPEC``: steps, ramps, schedules, sines and data files from the
command line give the same inputs and trajectories as the Python API, and every malformed spec
is one ``error:`` line with no output file left behind."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from lspump.model import sets as P
from lspump.model.inputs import Inputs, Signal
from lspump.solve.simulation import simulate


def _run(cli, *args):
    r = cli("simulate", *args, "--quiet")
    assert r.exit_code == 0, (r.output, r.stderr)
    return r


def test_step_ramp_schedule_sine_reach_the_model(cli, tmp_path):
    r = _run(
        cli,
        "--params",
        "thesis",
        "--t-end",
        "0.4",
        "--dt",
        "0.001",
        "--input",
        "A_o=step:0.1s:3.75e-5:4.5e-5",
        "--input",
        "omega_p=ramp:100ms:0.3:1500rpm:1800rpm",
        "--out",
        "run.csv",
        "--json",
    )
    doc = json.loads(r.stdout)
    assert doc["inputs"] == {
        "A_o": "step:0.1s:3.75e-5:4.5e-5",
        "omega_p": "ramp:100ms:0.3:1500rpm:1800rpm",
    }
    df = pd.read_csv(tmp_path / "run.csv")
    t = df["t [s]"].to_numpy()
    a = df["A_o [m^2]"].to_numpy()
    w = df["omega_p [rad/s]"].to_numpy()
    assert np.all(a[t <= 0.1 + 1e-9] == 3.75e-5) and np.all(a[t >= 0.101 - 1e-9] == 4.5e-5)
    rpm = 2 * np.pi / 60
    np.testing.assert_allclose(w[t <= 0.1 + 1e-9], 1500 * rpm)
    np.testing.assert_allclose(w[t >= 0.3 - 1e-9], 1800 * rpm)
    k = np.argmin(np.abs(t - 0.2))
    assert w[k] == pytest.approx(1650 * rpm)
    # the same run through the Python API: identical trajectory
    p = P.load("thesis")
    inp = Inputs.from_params(
        p,
        A_o=Signal(np.array([0.1, 0.101]), np.array([3.75e-5, 4.5e-5])),
        omega_p=Signal(np.array([0.1, 0.3]), np.array([1500 * rpm, 1800 * rpm])),
    )
    ref = simulate(p, t_end=0.4, inputs=inp)
    np.testing.assert_allclose(df["x1 [Pa]"].to_numpy(), ref.x[:, 0], rtol=1e-9)
    # the step moved the system: the pressure responds after 0.1 s
    assert abs(df["x1 [Pa]"].iloc[-1] - df["x1 [Pa]"].iloc[100]) > 1e4


def test_schedule_and_sine(cli, tmp_path):
    _run(
        cli,
        "--params",
        "thesis",
        "--t-end",
        "0.2",
        "--out",
        "s.csv",
        "--input",
        "A_o=schedule:0=3.75e-5,0.1s=4.5e-5,150ms=4e-5",
        "--input",
        "omega_p=sine:1500rpm:10rpm:20",
    )
    df = pd.read_csv(tmp_path / "s.csv")
    t, a, w = (df[c].to_numpy() for c in ("t [s]", "A_o [m^2]", "omega_p [rad/s]"))
    np.testing.assert_allclose(a, np.interp(t, [0, 0.1, 0.15], [3.75e-5, 4.5e-5, 4e-5]))
    rpm = 2 * np.pi / 60
    np.testing.assert_allclose(w, 1500 * rpm + 10 * rpm * np.sin(2 * np.pi * 20 * t), rtol=1e-12)


def test_load_pressure_from_a_file_in_the_test_bed_mode(cli, tmp_path):
    """A CSV with units in its headers drives table2's load pressure; the trajectory equals the
    Python API's with the same sampled Signal."""
    t = np.linspace(0, 1, 101)
    pl = 40 + 20 * (t > 0.3)  # bar
    pd.DataFrame({"time [ms]": t * 1e3, "p_load [bar]": pl}).to_csv(
        tmp_path / "pl.csv", index=False
    )
    _run(
        cli,
        "--params",
        "table2",
        "--t-end",
        "1",
        "--dt",
        "0.01",
        "--input",
        "p_load=pl.csv",
        "--out",
        "tb.csv",
    )
    df = pd.read_csv(tmp_path / "tb.csv")
    np.testing.assert_allclose(df["p_load [Pa]"].to_numpy(), pl * 1e5)
    p = P.load("table2")
    ref = simulate(p, t_end=1.0, dt_save=0.01, inputs=Inputs.from_params(p, p_load=(t, pl * 1e5)))
    np.testing.assert_allclose(df["x1 [Pa]"].to_numpy(), ref.x[:, 0], rtol=1e-9)
    # a named column of a multi-column file, parquet
    pd.DataFrame({"t": t, "a": pl * 1e5, "b": pl * 0}).to_parquet(tmp_path / "m.parquet")
    _run(
        cli,
        "--params",
        "table2",
        "--t-end",
        "1",
        "--dt",
        "0.01",
        "--input",
        "p_load=m.parquet#a",
        "--out",
        "tb2.csv",
    )
    np.testing.assert_allclose(pd.read_csv(tmp_path / "tb2.csv")["x1 [Pa]"], ref.x[:, 0], rtol=1e-9)


def test_file_shorter_than_the_run_warns(cli, tmp_path):
    pd.DataFrame({"t": [0, 0.5], "A_o": [3.75e-5, 4e-5]}).to_csv(tmp_path / "a.csv", index=False)
    r = _run(cli, "--params", "thesis", "--t-end", "1", "--input", "A_o=a.csv")
    assert "warning: --input A_o=a.csv: the data end at 0.5 s" in r.stderr


BAD = [
    (["A_o"], "expected NAME=SPEC"),
    (["x9=1"], "unknown input 'x9'"),
    (["A_o="], "empty spec"),
    (["A_o=1e-5", "A_o=2e-5"], "A_o is given twice"),
    (["A_o=step:1"], "step takes 3 fields"),
    (["A_o=step:1::2e-5"], "step takes 3 fields"),
    (["A_o=step:-1:1e-5:2e-5"], "A_o=step:-1:1e-5:2e-5: step time must be a number >= 0 s, got -1"),
    (["A_o=step:1furlong:1e-5:2e-5"], "unknown unit 'furlong'"),
    (["A_o=step:1bar:1e-5:2e-5"], "is a Pa unit"),
    (["A_o=ramp:1:0.5:1e-5:2e-5"], "T1 > T0"),
    (["A_o=ramp:1:2:1e-5"], "ramp takes 4 fields"),
    (["A_o=schedule:"], "a schedule is"),
    (["A_o=schedule:1=1e-5,0.5=2e-5"], "strictly increasing"),
    (["A_o=schedule:0=1e-5,1"], "a schedule is"),
    (["A_o=sine:1e-5:1e-6:1000"], "above 1/(4 dt)"),
    (["A_o=sine:1e-5:1e-6:0"], "A_o=sine:1e-5:1e-6:0: FREQ must be a number > 0 Hz, got 0"),
    (["A_o=wave:1:2"], "unknown kind 'wave'"),
    (["A_o=3bar"], "is a Pa unit"),
    (["A_o=nan"], "cannot parse 'nan'"),
    (["A_o=-1"], "outside 0 .. 0.1 m^2"),
    (["omega_p=1e6"], "outside 0 .. 2000 rad/s"),
    (["A_o=step:0:1e-5:1"], "outside 0 .. 0.1 m^2"),
    (["p_load=50bar"], "only in the test-bed mode"),
    (["A_o=missing.csv"], "no such file missing.csv"),
]


@pytest.mark.parametrize("specs,needle", BAD, ids=[" ".join(b[0]) for b in BAD])
def test_bad_input_specs_are_one_line_errors(cli, cli_error, tmp_path, specs, needle):
    args = [a for s in specs for a in ("--input", s)]
    r = cli("simulate", "--params", "thesis", "--t-end", "0.1", "--out", "x.csv", *args)
    cli_error(r, needle, tmp_path, [])


BAD_FILES = [
    ("t,A_o\n0,1e-5\n0,2e-5\n", "must increase strictly (row 3"),
    ("t,A_o\n0,abc\n", "row 2 of f.csv is not a finite number"),
    ("t,A_o\n0,\n", "is not a finite number"),
    ("garbage\n", "needs a time column and a value column"),
    ("t [s],A_o [furlong]\n0,1\n", "unknown unit 'furlong'"),
    ("t [s],A_o [bar]\n0,1\n", "not a unit of m^2"),
    ("t [h],A_o\n0,1\n", "unknown unit 'h'"),
    ("t,omega_p\n0,100\n", "has no column 'A_o'"),
    ("t,A_o\n0,1\n", "outside 0 .. 0.1 m^2"),
    ("", "cannot read f.csv"),
]


@pytest.mark.parametrize("text,needle", BAD_FILES)
def test_bad_input_files_are_one_line_errors(cli, cli_error, tmp_path, text, needle):
    (tmp_path / "f.csv").write_text(text)
    r = cli(
        "simulate", "--params", "thesis", "--t-end", "0.1", "--out", "x.csv", "--input", "A_o=f.csv"
    )
    cli_error(r, needle, tmp_path, ["f.csv"])
