"""Bad command-line options: one stderr line, exit status 2, checked before any work, and no
output file left behind."""

import pytest

# (arguments, needle); every case runs in an empty folder and must leave it empty
CASES = [
    (("simulate", "--t-end", "1e9"), "would store 1e+12 samples (limit 2e+07)"),
    (
        ("simulate", "--t-end", "1", "--dt", "0.3"),
        "--t-end = 1 s is not a whole number of --dt = 0.3 s steps",
    ),
    (("simulate", "--dt", "0"), "--dt must be a number > 0 s, got 0"),
    (("simulate", "--t-end", "0.1", "--dt", "0.2"), "--dt = 0.2 s is longer than --t-end = 0.1 s"),
    (("simulate", "--t-end", "nan"), "--t-end must be a number > 0 s, got nan"),
    (("simulate", "--t-end", "abc"), "Invalid value for '--t-end'"),
    (
        ("simulate", "--integrator", "rk4"),
        "--integrator must be one of 'auto', 'native', 'casadi', 'reference', got 'rk4'",
    ),
    (("simulate", "--rtol", "0"), "--rtol must be a number in [1e-14, 0.1], got 0"),
    (("simulate", "--rtol", "1"), "--rtol must be a number in [1e-14, 0.1], got 1"),
    (("simulate", "--atol", "-1"), "--atol must be a number in [1e-14, 0.1], got -1"),
    (("simulate", "--max-steps", "0"), "--max-steps must be a whole number in [1, 1e+12], got 0"),
    (("simulate", "--out", "run.xlsx"), "--out run.xlsx: use a .csv or .parquet suffix"),
    (("simulate", "--out", "missing/run.csv"), "folder missing does not exist"),
    (("simulate", "--summary", "s.txt"), "--summary s.txt: use a .json suffix"),
    (("simulate", "--t-end", "0.1", "--bogus"), "No such option: --bogus"),
    (("simulate", "--set"), "Option '--set' requires an argument"),
    (("simulate", "--set", "margin"), "--set 'margin': expected KEY=VALUE"),
    (("simulate", "--set", "margin="), "--set 'margin=': empty value for margin"),
    (
        ("simulate", "--set", "margin=21bar", "--set", "margin=22bar"),
        "--set: margin is given twice",
    ),
    (("trim", "--params", "thesi"), "did you mean thesis"),
    (("trim", "--params", "none.toml"), "parameter file none.toml: not found"),
    (("frobnicate",), "No such command 'frobnicate'"),
    (("df", "--case", "valve"), "case must be one of 'actuator', 'spool', got 'valve'"),
    (("df", "--routing", "diagonal"), "routing must be 'thesis', 'column' or a list"),
    (("df", "--form", "round"), "--form must be one of 'biased', 'symmetric', got 'round'"),
    (
        ("df", "--jacobian", "printed"),
        "--jacobian must be one of 'exact', 'appendix-b', got 'printed'",
    ),
    (("df", "--params", "thesis-scenario3", "--case", "spool"), "no linear range"),
    (
        ("linearize", "--params", "table2", "--compare-appendix-b"),
        "App. B Jacobian exists for the motor-load model only",
    ),
    (("study", "scenario9"), "unknown parameter set 'scenario9'"),
    (("study", "scenario1", "--t-end", "0"), "t_end must be a number > 0 s, got 0"),
    (("study", "scenario1", "--report", "r.pdf"), "--report r.pdf: use a .html or .htm suffix"),
    (("study", "scenario1", "--jacobian", "x"), "jacobian must be one of 'exact', 'appendix-b'"),
    (("sweep",), "Missing option '--vary'"),
    (("sweep", "--vary", "K_AG=1:5:3", "--vary", "K_AG=6:9:3"), "--vary: K_AG is given twice"),
    (
        (
            "sweep",
            "--vary",
            "K_AG=1:5:3",
            "--vary",
            "margin=20bar:22bar:2",
            "--vary",
            "beta=1e9:2e9:2",
        ),
        "at most 2 keys",
    ),
    (("sweep", "--vary", "K_AG=1:5"), "expected KEY=START:STOP:N[:log]"),
    (
        ("sweep", "--vary", "K_AG=1:5:0"),
        "--vary K_AG: N must be a whole number in [1, 10000], got 0",
    ),
    (("sweep", "--vary", "K_AG=1:5:x"), "N must be an integer"),
    (("sweep", "--vary", "K_AG=3:3:4"), "START equals STOP"),
    (("sweep", "--vary", "K_AG=-1:5:3:log"), "a log range needs positive ends"),
    (("sweep", "--vary", "K_AG=1:5:3:lin"), "the 4th field may only be 'log'"),
    (("sweep", "--vary", "beta=1e9:1e300:3"), "outside the physical range"),
    (("sweep", "--vary", "bogus=1:2:3"), "unknown parameter 'bogus'"),
    (("sweep", "--vary", "load_model=1:2:2"), "sweep: load_model is not a numeric parameter"),
    (
        ("sweep", "--vary", "K_AG=1:5:3", "--out", "s.json"),
        "--out s.json: use a .csv or .parquet suffix",
    ),
    (
        ("sweep", "--vary", "K_AG=1:5:3", "--plot", "m.jpg"),
        "--plot m.jpg: use a .png or .svg or .pdf suffix",
    ),
    (
        ("sweep", "--vary", "y_p=-0.9:-0.8:2", "--plot", "m.png"),
        "no design of the sweep has an operating point",
    ),
    (("validate",), "Missing argument 'data'"),
    (("validate", "none.csv"), "data file none.csv: not found"),
    (("validate", "none.csv", "--report", "r.txt"), "--report r.txt: use a .html or .htm suffix"),
    (
        ("calibrate", "none.csv", "--fit", "beta", "--max-evals", "0"),
        "--max-evals must be a whole number >= 1, got 0",
    ),
    (("calibrate", "none.csv", "--fit", ","), "--fit needs at least one parameter key"),
    (("calibrate", "none.csv"), "Missing option '--fit'"),
    (
        ("calibrate", "none.csv", "--fit", "beta", "--out", "cal.json"),
        "--out cal.json: use a .toml suffix",
    ),
    (("params", "show"), "Missing argument 'name'"),
    (("params", "show", "nope"), "unknown parameter set 'nope'"),
    (("params", "frob"), "No such command 'frob'"),
]


@pytest.mark.parametrize("args,needle", CASES, ids=[" ".join(a) for a, _ in CASES])
def test_one_line_exit_2_nothing_written(tmp_path, cli, cli_error, args, needle):
    cli_error(cli(*args), needle, tmp_path, [])


def test_plot_folder_is_a_file(tmp_path, cli, cli_error):
    (tmp_path / "figs").write_text("x")
    cli_error(
        cli("simulate", "--t-end", "0.1", "--plot", "figs"),
        "--plot figs: exists and is not a folder",
        tmp_path,
        ["figs"],
    )


def test_version_and_help(cli):
    from lspump import __version__

    r = cli("--version")
    assert r.exit_code == 0 and r.stdout.strip() == f"lspump {__version__}"
    r = cli()
    assert r.exit_code == 0 and "simulate" in r.stdout and "Usage" in r.stdout
