"""CLI contract of ``lspump campaign run/status/report``, ``lspump sensitivity`` and ``lspump
sweep`` on the campaign engine; bad specs fail at once naming line and key, with no store."""

import json
import math

import pandas as pd
import pytest

SPEC = """[campaign]
name = "cli test"
params = "thesis"
sampler = "sobol"
n = 32
seed = 1
levels = ["eig", "df"]
[vary]
K_AG = { low = 1, high = 30, scale = "log" }
area_factor_control = { low = 0.3, high = 1.0 }
"""


@pytest.fixture
def spec(tmp_path):
    f = tmp_path / "spec.toml"
    f.write_text(SPEC)
    return f


def test_run_json_contract_resume_status_and_report(cli, spec, tmp_path):
    store = tmp_path / "store"
    r = cli(
        "campaign",
        "run",
        spec,
        "--store",
        store,
        "--engine",
        "processes",
        "--workers",
        "2",
        "--json",
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert set(d) >= {"n_designs", "n_computed", "n_reused", "wall_seconds", "workers", "summary"}
    assert (d["n_designs"], d["n_computed"], d["n_reused"], d["workers"]) == (32, 32, 0, 2)
    s = d["summary"]
    lo, hi = s["ci95"]
    assert 0 <= lo <= s["fraction_unstable"] <= hi <= 1
    assert s["fraction_unstable"] == s["n_unstable"] / s["n_analysed"]
    # the dataset is one row per design with the contract's columns
    df = pd.read_parquet(store / "results")
    assert len(df) == 32 and df["design_hash"].is_unique
    for c in (
        "K_AG",
        "area_factor_control",
        "branch",
        "stable",
        "max_real",
        "df_actuator_limit_cycle",
        "df_spool_limit_cycle",
    ):
        assert c in df.columns
    assert df["df_actuator_limit_cycle"].dtype == bool and df["stable"].dtype == bool
    assert int((~df["stable"]).sum()) == s["n_unstable"]
    # a re-run reuses everything
    r = cli("campaign", "run", spec, "--store", store, "--engine", "serial", "--json")
    d2 = json.loads(r.stdout)
    assert (d2["n_computed"], d2["n_reused"]) == (0, 32)
    assert d2["summary"]["ci95"] == d["summary"]["ci95"]
    r = cli("campaign", "status", store, "--json")
    st = json.loads(r.stdout)
    assert st["complete"] and st["levels"] == {
        "eig": {"done": 32, "total": 32},
        "df": {"done": 32, "total": 32},
    }
    r = cli("campaign", "status", store)
    assert "32/32 designs" in r.stdout and "df     32/32" in r.stdout
    html = tmp_path / "rep.html"
    r = cli("campaign", "report", store, "--html", html, "--json")
    assert r.exit_code == 0, r.output
    rep = json.loads(r.stdout)
    assert rep["summary"]["fraction_unstable"] == s["fraction_unstable"]
    assert rep["maps"][0]["x"] == "K_AG" and rep["maps"][0]["boundary"]
    assert {c["predictor"] for c in rep["confusion"]} == set()  # no simulation level
    text = html.read_text()
    assert "Probability of hunting" in text and "data:image/png;base64" in text
    assert "http://" not in text and "https://" not in text  # self-contained
    r = cli("campaign", "report", store)
    assert "unstable (eigenvalues)" in r.stdout


def test_the_default_engine_is_a_local_dask_cluster(cli, spec, tmp_path):
    r = cli("campaign", "run", spec, "--store", tmp_path / "s", "--workers", "1", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["engine"] == "dask" and d["workers"] == 1 and d["n_computed"] == 32


BAD = [
    ('sampler = "sobol"', 'sampler = "sobl"', 4, "[campaign] sampler: unknown sampler 'sobl'"),
    ("K_AG =", "K_AGX =", 9, "[vary] K_AGX: unknown parameter 'K_AGX'"),
    ('scale = "log"', 'scale = "logs"', 9, "[vary] K_AG.scale: scale must be 'linear' or 'log'"),
    (
        "low = 0.3, high = 1.0",
        "low = 0.3, high = 0.3",
        10,
        "[vary] area_factor_control: empty range",
    ),
    ('levels = ["eig", "df"]', 'levels = ["eig", "dfx"]', 7, "[campaign] levels: unknown level"),
]


@pytest.mark.parametrize("old, new, line, needle", BAD, ids=[b[3][:30] for b in BAD])
def test_bad_spec_fails_at_once_naming_line_and_key(
    cli, cli_error, tmp_path, old, new, line, needle
):
    f = tmp_path / "bad.toml"
    f.write_text(SPEC.replace(old, new))
    before = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*"))
    r = cli("campaign", "run", f, "--store", tmp_path / "store")
    cli_error(r, f"bad.toml:{line}: {needle}", tmp_path, before)


def test_bad_distribution_in_a_tolerance_study(cli, cli_error, tmp_path):
    f = tmp_path / "tol.toml"
    f.write_text(
        '[campaign]\nsampler = "montecarlo"\nn = 10\n[tolerance]\n'
        'k_spool = { dist = "lognormal", rel_sd = 0.02 }\n'
    )
    r = cli("campaign", "run", f, "--store", tmp_path / "store")
    cli_error(
        r,
        "tol.toml:5: [tolerance] k_spool.dist: unknown distribution 'lognormal'",
        tmp_path,
        ["tol.toml"],
    )


def test_store_errors(cli, cli_error, spec, tmp_path):
    r = cli("campaign", "run", spec, "--store", tmp_path / "s", "--engine", "serial")
    assert r.exit_code == 0, r.output
    other = tmp_path / "other.toml"
    other.write_text(SPEC.replace("n = 32", "n = 33"))
    r = cli("campaign", "run", other, "--store", tmp_path / "s", "--engine", "serial")
    cli_error(r, "holds another campaign")
    assert "n (32 in the store, 33 here)" in r.stderr
    cli_error(cli("campaign", "status", tmp_path / "nope"), "campaign store")
    cli_error(cli("campaign", "report", tmp_path), "not a campaign store")
    cli_error(
        cli("campaign", "run", spec, "--store", tmp_path / "t", "--engine", "spark"),
        "--engine must be one of 'dask', 'processes', 'serial'",
    )
    cli_error(
        cli("campaign", "run", spec, "--store", tmp_path / "t", "--workers", "0"),
        "workers must be a whole number in [1, 1024], got 0",
    )
    cli_error(
        cli("campaign", "report", tmp_path / "s", "--html", tmp_path / "r.txt"),
        "use a .html or .htm suffix",
    )
    cli_error(
        cli("campaign", "run", tmp_path / "missing.toml", "--store", tmp_path / "u"), "not found"
    )
    assert not (tmp_path / "t").exists() and not (tmp_path / "u").exists()


def test_sensitivity_json_contract(cli, tmp_path):
    r = cli("sensitivity", "--params", "thesis-scenario2", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    rk = d["ranking"]
    assert rk[0]["key"] == "d_control"
    mags = [abs(x["d_max_real_d_log_p"]) for x in rk if x["value"] != 0]
    assert mags == sorted(mags, reverse=True)
    assert {"key", "d_max_real_d_log_p", "d_frequency_hz_d_log_p"} <= set(rk[0])
    assert d["critical_mode"]["frequency_hz"] == pytest.approx(
        d["critical_mode"]["im"] / (2 * math.pi)
    )
    png = tmp_path / "rank.png"
    r = cli("sensitivity", "--set", "K_AG=14", "--check", "--top", "5", "--plot", png)
    assert r.exit_code == 0, r.output
    assert "fd_d_max_real_d_log_p" in r.stdout and png.exists()


def test_sensitivity_errors(cli, cli_error):
    cli_error(cli("sensitivity", "--set", "bogus=1"), "unknown parameter 'bogus'")
    cli_error(cli("sensitivity", "--top", "0"), "--top must be a whole number >= 1, got 0")
    cli_error(cli("sensitivity", "--plot", "x.txt"), "use a .png or .svg or .pdf suffix")


def test_sweep_on_the_engine_gives_the_serial_rows(cli):
    args = (
        "sweep",
        "--params",
        "thesis-scenario2",
        "--vary",
        "K_AG=1:20:5",
        "--vary",
        "margin=20bar:22bar:3",
        "--json",
    )
    serial = json.loads(cli(*args).stdout)
    r = cli(*args, "--workers", "2")
    assert r.exit_code == 0, r.output
    engine = json.loads(r.stdout)
    # the provenance records each run's own date and options (--workers): the rest is equal
    assert engine.pop("provenance")["options"]["workers"] == 2
    assert serial.pop("provenance")["options"]["workers"] is None
    assert engine == serial
    assert len(serial["rows"]) == 15
    row = serial["rows"][0]
    assert row["K_AG"] == 1 and row["spool_lc_hz"] == pytest.approx(43.85, rel=3e-3)
