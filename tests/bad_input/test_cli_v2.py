"""Bad command-line input to the commands added since the first bad-input suite (orbit,
continuation, scoreboard, efficiency, reduce, routh, phase-plane, rlocus, sensitivity,
export-fmu, app, campaign run/status/report, sweep on the campaign engine): each case one bad
option value, exit status 2, one stderr line ``error: ...`` matching a regex that names the
option and the problem, no traceback, nothing written. Checked before any work: no case runs
a model.

CYC and SPEC stand for the example work cycle and campaign spec (a file of the other kind where
one is expected is a case too)."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SUBST = {
    "CYC": str(ROOT / "examples" / "cycles" / "duty_step_ramp.toml"),
    "SPEC": str(ROOT / "examples" / "tolerance_scenario2.toml"),
}

# (arguments, regex the error line must match)
CASES = [
    # orbit
    (("orbit", "--segments", "0"), r"--segments: segments must be .*, got 0"),
    (("orbit", "--segments", "-1"), r"--segments: segments must be .*, got -1"),
    (("orbit", "--segments", "1000"), r"--segments: segments must be .*, got 1000"),
    (("orbit", "--rtol", "0"), r"--rtol must be .*, got 0\.0"),
    (("orbit", "--rtol", "2"), r"--rtol must be .*, got 2\.0"),
    (("orbit", "--atol", "-1"), r"--atol must be .*, got -1\.0"),
    (
        ("orbit", "--params", "nosuch"),
        r"unknown parameter set 'nosuch' \(not a built-in set nor a \.toml file\);",
    ),
    (
        ("orbit", "--set", "K_AG=-1"),
        r"parameter K_AG \(actuator viscous damping gain\) must be >= 0 N s/m, got",
    ),
    (
        ("orbit", "--plot-format", "gif", "--plot", "figs"),
        r"--plot-format 'gif': use png, svg or pdf \(several separated by commas,",
    ),
    (("orbit", "--out", "run.xlsx"), r"--out run\.xlsx: use a \.csv or \.parquet suffix"),
    (
        ("orbit", "--params", "thesis-scenario2", "--set", "K_AG=nan"),
        r"parameter K_AG: cannot parse 'nan' as a number with an optional unit",
    ),
    # continuation
    (("continuation", "--vary", "K_AG"), r"--vary 'K_AG': expected KEY=START:STOP"),
    (("continuation", "--vary", "K_AG=1:1"), r"--vary 'K_AG=1:1': START equals STOP"),
    (
        ("continuation", "--vary", "K_AG=a:2"),
        r"--vary K_AG START: cannot parse 'a' as a number with an optional unit",
    ),
    (
        ("continuation", "--vary", "bogus=1:2"),
        r"unknown parameter 'bogus'; see 'lspump params show'",
    ),
    (
        ("continuation", "--vary", "load_model=1:2"),
        r"--vary: load_model is not a numeric parameter",
    ),
    (
        ("continuation", "--vary", "K_AG=-1:2"),
        r"parameter K_AG \(actuator viscous damping gain\) must be >= 0 N s/m, got",
    ),
    (
        ("continuation", "--vary", "K_AG=1:2", "--segments", "0"),
        r"--segments: segments must be .*, got 0",
    ),
    (
        ("continuation", "--vary", "K_AG=1:2", "--max-cycle-points", "0"),
        r"--max-cycle-points: max_cycle_points must be a whole number in \[1,",
    ),
    (
        ("continuation", "--vary", "K_AG=1:2", "--max-cycle-points", "-5"),
        r"--max-cycle-points: max_cycle_points must be a whole number in \[1,",
    ),
    (("continuation", "--vary", "K_AG=1:2", "--overlay", "-1"), r"--overlay must be .*, got -1"),
    (
        ("continuation", "--vary", "K_AG=1:2", "--overlay", "1", "--t-sim", "0"),
        r"--t-sim must be .*, got 0\.0",
    ),
    (("continuation", "--vary", "K_AG=1:2", "--t-sim", "-1"), r"--t-sim must be .*, got -1\.0"),
    (("continuation", "--vary", "K_AG=1:2", "--t-sim", "nan"), r"--t-sim must be .*, got nan"),
    (("continuation", "--vary", "K_AG=1:2", "--rtol", "0"), r"--rtol must be .*, got 0\.0"),
    (
        ("continuation", "--vary", "K_AG=1:2", "--out", "x.json"),
        r"--out x\.json: use a \.csv or \.parquet suffix",
    ),
    (
        ("continuation", "--vary", "K_AG=1:2", "--plot", "x.gif"),
        r"--plot x\.gif: use a \.png or \.svg or \.pdf suffix",
    ),
    (
        ("continuation", "--vary", "K_AG=1bar:2bar"),
        r"--vary K_AG START: unit 'bar' is a Pa unit, but --vary K_AG START is in",
    ),
    (
        ("continuation", "--vary", "d=5mm:9"),
        r"parameter d \(PDFCV spool diameter\) = 9 m is outside the physical range",
    ),
    # scoreboard
    (("scoreboard", "--random", "-1"), r"--random must be .*, got -1"),
    (("scoreboard", "--random", "100001"), r"--random must be .*, got 100001"),
    (("scoreboard", "--seed", "-1"), r"--seed must be .*, got -1"),
    (("scoreboard", "--workers", "0"), r"--workers must be .*, got 0"),
    (("scoreboard", "--workers", "1000"), r"--workers must be .*, got 1000"),
    (("scoreboard", "--out", "x.json"), r"--out x\.json: use a \.csv or \.parquet suffix"),
    (("scoreboard", "--plot", "x.gif"), r"--plot x\.gif: use a \.png or \.svg or \.pdf suffix"),
    (
        ("scoreboard", "--random", "1.5"),
        r"Invalid value for '--random': Input should be a valid integer, unable",
    ),
    # efficiency
    (("efficiency", "--cycle", "none.toml"), r"work cycle none\.toml: not found"),
    (("efficiency", "--cycle", "CYC", "--rtol", "0"), r"--rtol must be .*, got 0\.0"),
    (
        ("efficiency", "--cycle", "CYC", "--integrator", "rk4"),
        r"--integrator must be one of 'auto', 'native', 'casadi', 'reference',",
    ),
    (
        ("efficiency", "--cycle", "CYC", "--plot-format", "bmp", "--plot", "f"),
        r"--plot-format 'bmp': use png, svg or pdf \(several separated by commas,",
    ),
    (
        ("efficiency", "--cycle", "CYC", "--out", "x.xlsx"),
        r"--out x\.xlsx: use a \.csv or \.parquet suffix",
    ),
    (
        ("efficiency", "--cycle", "CYC", "--summary", "s.txt"),
        r"--summary s\.txt: use a \.json suffix",
    ),
    (
        ("efficiency", "--cycle", "CYC", "--params", "nosuch"),
        r"unknown parameter set 'nosuch' \(not a built-in set nor a \.toml file\);",
    ),
    (
        ("efficiency", "--cycle", "SPEC"),
        r":10: unknown table or key \[campaign\]; tables: \[cycle\], \[\[phase\]\],",
    ),
    (
        ("efficiency", "--cycle", "CYC", "--set", "A_o=-1"),
        r"parameter A_o \(flow control valve \(FCV\) orifice area\) must be >= 0 m\^2,",
    ),
    # reduce
    (("reduce", "--order", "0"), r"--order must be .*, got 0"),
    (("reduce", "--order", "-2"), r"--order must be .*, got -2"),
    (("reduce", "--order", "9"), r"--order must be .*, got 9"),
    (("reduce", "--order", "100"), r"--order must be .*, got 100"),
    (
        ("reduce", "--order", "2", "--method", "svd"),
        r"--method must be one of 'balanced', 'modal', 'singular-perturbation',",
    ),
    (("reduce", "--order", "2", "--case", "valve"), r"--case must be .*, got 'valve'"),
    (
        ("reduce", "--order", "2", "--scenarios", "thesis"),
        r"--scenarios applies to --method singular-perturbation only \(the linear",
    ),
    (
        ("reduce", "--order", "3", "--method", "singular-perturbation"),
        r"--order: order must be one of 8, 6, 4, 2 for the motor model \(8 states;",
    ),
    (
        ("reduce", "--order", "2", "--plot", "x.gif"),
        r"--plot x\.gif: use a \.png or \.svg or \.pdf suffix",
    ),
    # routh
    (
        ("routh", "--symbols", "K_AG", "--range", "K_AG=5:1"),
        r"--range 'K_AG=5:1': START must be below STOP \(got 5 > 1\); write K_AG=1:5",
    ),
    (("routh", "--symbols", "K_AG,K_AG"), r"--symbols: each key once, got 'K_AG,K_AG'"),
    (
        ("routh", "--symbols", "bogus"),
        r"--symbols: unknown parameter 'bogus'; see 'lspump params show'",
    ),
    (
        ("routh", "--symbols", "K_AG,d,beta,V_c"),
        r"--symbols: give 1 to 3 parameter keys separated by commas, got",
    ),
    (("routh", "--symbols", "load_model"), r"--symbols: load_model is not a numeric parameter"),
    (
        ("routh", "--symbols", "K_AG", "--order", "3"),
        r"--order: order must be one of 8, 6, 4, 2 for the motor model \(8 states;",
    ),
    (("routh", "--symbols", "K_AG", "--order", "0"), r"--order: order must be .*, got 0"),
    (("routh", "--symbols", "K_AG", "--order", "12"), r"--order: order must be .*, got 12"),
    (("routh", "--symbols", "K_AG", "--grid", "1"), r"--grid must be .*, got 1"),
    (("routh", "--symbols", "K_AG", "--grid", "1000"), r"--grid must be .*, got 1000"),
    (
        ("routh", "--symbols", "K_AG", "--range", "K_AG=1:nan"),
        r"--range K_AG STOP: cannot parse 'nan' as a number with an optional unit",
    ),
    (
        ("routh", "--symbols", "K_AG", "--range", "K_AG=1:inf"),
        r"--range K_AG STOP: cannot parse 'inf' as a number with an optional unit",
    ),
    # phase-plane
    (("phase-plane", "--grid", "0"), r"--grid must be .*, got 0"),
    (("phase-plane", "--grid", "4"), r"--grid must be .*, got 4"),
    (("phase-plane", "--grid", "1000"), r"--grid must be .*, got 1000"),
    (("phase-plane", "--t-full", "0"), r"--t-full must be .*, got 0\.0"),
    (("phase-plane", "--t-full", "-1"), r"--t-full must be .*, got -1\.0"),
    (("phase-plane", "--t-full", "nan"), r"--t-full must be .*, got nan"),
    (("phase-plane", "--t-full", "inf"), r"--t-full must be .*, got inf"),
    (("phase-plane", "--t-full", "1e9"), r"--t-full must be .*, got 1000000000\.0"),
    # rlocus
    (
        ("rlocus", "--vary", "K_AG=5:1:3"),
        r"--vary 'K_AG=5:1:3': START must be below STOP \(got 5 > 1\); write",
    ),
    (
        ("rlocus", "--vary", "K_AG=1:5:3", "--vary", "K_AG=1:2:3"),
        r"--vary: each key once, got K_AG, K_AG",
    ),
    (("rlocus", "--vary", "K_AG=1:5:1"), r"--vary K_AG: N must be .*, got 1"),
    (("rlocus", "--vary", "K_AG=1:5:99999"), r"--vary K_AG: N must be .*, got 99999"),
    (
        ("rlocus", "--vary", "K_AG=nan:5:3"),
        r"--vary K_AG START: cannot parse 'nan' as a number with an optional unit",
    ),
    (
        ("rlocus", "--vary", "K_AG=1:inf:3"),
        r"--vary K_AG STOP: cannot parse 'inf' as a number with an optional unit",
    ),
    (("rlocus", "--vary", "load_model=1:2:3"), r"--vary: load_model is not a numeric parameter"),
    (("rlocus", "--vary", "K_AG=1:5:3.5"), r"--vary K_AG: N must be .*, got '3\.5'"),
    (
        ("rlocus", "--vary", "d=5mm:9mm:3", "--vary", "d=5mm:9mm:3"),
        r"--vary: each key once, got d, d",
    ),
    # sweep
    (("sweep", "--vary", "K_AG=1:5:3", "--workers", "0"), r"--workers must be .*, got 0"),
    (("sweep", "--vary", "K_AG=1:5:3", "--workers", "-1"), r"--workers must be .*, got -1"),
    (("sweep", "--vary", "K_AG=1:5:3", "--workers", "100000"), r"--workers must be .*, got 100000"),
    (
        ("sweep", "--vary", "K_AG=1:5:3", "--workers", "2", "--scheduler", "127.0.0.1:1"),
        r"--scheduler tcp://127\.0\.0\.1:1: cannot reach a Dask scheduler: cannot connect \(Connection refused\)",
    ),
    (("sweep", "--vary", "K_AG=1:5:nan"), r"--vary 'K_AG=1:5:nan': N must be .*, got 'nan'"),
    (
        ("sweep", "--vary", "K_AG=nan:5:3"),
        r"--vary K_AG: cannot parse 'nan' as a number with an optional unit",
    ),
    (
        ("sweep", "--vary", "K_AG=1:inf:3"),
        r"--vary K_AG: cannot parse 'inf' as a number with an optional unit",
    ),
    (
        ("sweep", "--vary", "K_AG=1:5:3", "--scheduler", "junk!!"),
        r"--scheduler 'junk!!': no port; expected tcp://HOST:PORT or HOST:PORT",
    ),
    (
        ("sweep", "--vary", "K_AG=1:5:3", "--scheduler", "127.0.0.1:0"),
        r"--scheduler '127\.0\.0\.1:0': the port 0 is outside 1\.\.65535; expected",
    ),
    (
        ("sweep", "--vary", "K_AG=1:5:3", "--connect-timeout", "0"),
        r"--connect-timeout must be .*, got 0\.0",
    ),
    # sensitivity
    (("sensitivity", "--top", "0"), r"--top must be .*, got 0"),
    (("sensitivity", "--top", "-3"), r"--top must be .*, got -3"),
    (
        ("sensitivity", "--params", "nosuch"),
        r"unknown parameter set 'nosuch' \(not a built-in set nor a \.toml file\);",
    ),
    (
        ("sensitivity", "--set", "beta=0"),
        r"parameter beta \(fluid bulk modulus\) must be .*, got 0\.0",
    ),
    # export-fmu
    (
        ("export-fmu", "--out", "x.fmu", "--fmi-version", "1.0"),
        r"--fmi-version must be one of '2\.0', '3\.0', got '1\.0'; did you mean",
    ),
    (
        ("export-fmu", "--out", "x.fmu", "--fmi-version", "3"),
        r"--fmi-version must be one of '2\.0', '3\.0', got '3'; did you mean '3\.0'\?",
    ),
    (("export-fmu", "--out", "x.fmu", "--start", "hot"), r"--start must be .*, got 'hot'"),
    (("export-fmu", "--out", "x.fmu", "--stop-time", "0"), r"--stop-time must be .*, got 0\.0"),
    (("export-fmu", "--out", "x.fmu", "--stop-time", "-1"), r"--stop-time must be .*, got -1\.0"),
    (("export-fmu", "--out", "x.fmu", "--stop-time", "nan"), r"--stop-time must be .*, got nan"),
    (("export-fmu", "--out", "x.fmu", "--stop-time", "inf"), r"--stop-time must be .*, got inf"),
    (("export-fmu", "--out", "x.txt"), r"--out x\.txt: use a \.fmu suffix"),
    (("export-fmu",), r"Missing option '--out'\. \(see 'lspump export-fmu --help'\)"),
    (
        ("export-fmu", "--out", "x.fmu", "--params", "nosuch"),
        r"unknown parameter set 'nosuch' \(not a built-in set nor a \.toml file\);",
    ),
    (
        ("export-fmu", "--out", "x.fmu", "--set", "beta=-1"),
        r"parameter beta \(fluid bulk modulus\) must be .*, got -1\.0",
    ),
    # app
    (("app", "--port", "0"), r"--port must be .*, got 0"),
    (("app", "--port", "-1"), r"--port must be .*, got -1"),
    (("app", "--port", "70000"), r"--port must be .*, got 70000"),
    (
        ("app", "--params", "nosuch"),
        r"unknown parameter set 'nosuch' \(not a built-in set nor a \.toml file\);",
    ),
    # campaign run
    (
        ("campaign", "run", "SPEC", "--store", "st", "--engine", "spark"),
        r"--engine must be .*, got 'spark'",
    ),
    (
        ("campaign", "run", "SPEC", "--store", "st", "--workers", "0"),
        r"--workers must be .*, got 0",
    ),
    (
        ("campaign", "run", "SPEC", "--store", "st", "--workers", "2000"),
        r"--workers must be .*, got 2000",
    ),
    (
        (
            "campaign",
            "run",
            "SPEC",
            "--store",
            "st",
            "--engine",
            "serial",
            "--workers",
            "2",
            "--scheduler",
            "127.0.0.1:8786",
        ),
        r"a scheduler address needs the dask engine",
    ),
    (
        (
            "campaign",
            "run",
            "SPEC",
            "--store",
            "st",
            "--engine",
            "processes",
            "--scheduler",
            "127.0.0.1:8786",
        ),
        r"a scheduler address needs the dask engine",
    ),
    (
        ("campaign", "run", "SPEC", "--store", "st", "--connect-timeout", "-1"),
        r"--connect-timeout must be .*, got -1\.0",
    ),
    (
        ("campaign", "run", "SPEC", "--store", "st", "--connect-timeout", "nan"),
        r"--connect-timeout must be .*, got nan",
    ),
    (("campaign", "run", "none.toml", "--store", "st"), r"campaign spec none\.toml: not found"),
    (
        ("campaign", "run", "CYC", "--store", "st"),
        r":9: unknown table or key \[cycle\]; tables: \[campaign\], \[overrides\],",
    ),
    (
        ("campaign", "run", "SPEC", "--store", "st", "--scheduler", "tcp://127.0.0.1"),
        r"--scheduler 'tcp://127\.0\.0\.1': no port; expected tcp://HOST:PORT or",
    ),
    (
        ("campaign", "run", "SPEC", "--store", "st", "--scheduler", "http://127.0.0.1:8786"),
        r"--scheduler 'http://127\.0\.0\.1:8786': the protocol 'http' is not",
    ),
    # campaign status
    (("campaign", "status", "nosuch"), r"campaign store nosuch: not found"),
    # campaign report
    (("campaign", "report", "nosuch"), r"campaign store nosuch: not found"),
    (
        ("campaign", "report", "nosuch", "--html", "r.pdf"),
        r"--html r\.pdf: use a \.html or \.htm suffix",
    ),
]


def _line(result):
    lines = [ln for ln in result.stderr.strip().splitlines() if not ln.startswith("warning:")]
    return lines[-1] if lines else ""


@pytest.mark.parametrize("args,pattern", CASES, ids=[" ".join(a) for a, _ in CASES])
def test_bad_option_exit_2_one_line_nothing_written(tmp_path, cli, cli_error, args, pattern):
    r = cli(*[SUBST.get(a, a) for a in args])
    cli_error(r, "", tmp_path, [])
    line = _line(r)
    assert re.search(pattern, line), (pattern, line)


def test_case_count():
    """At least one case per new command (the suite's coverage, counted in the report)."""
    commands = {a[0] if a[0] != "campaign" else "campaign " + a[1] for a, _ in CASES}
    assert {
        "orbit",
        "continuation",
        "scoreboard",
        "efficiency",
        "reduce",
        "routh",
        "phase-plane",
        "rlocus",
        "sweep",
        "sensitivity",
        "export-fmu",
        "app",
        "campaign run",
        "campaign status",
        "campaign report",
    } <= commands
