"""Calibration recovers the synthetic set's true values; the calibrated TOML loads."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pytest
from typer.testing import CliRunner

from lspump.cli import app
from lspump.errors import LspumpError
from lspump.model.sets import load, load_set
from lspump.solve.solver import Solver
from lspump.testbed import data, synthetic
from lspump.testbed.calibration import calibrate


@pytest.fixture(scope="module")
def fitted():
    # 6 s at the top of the profile (17-20 MPa, above the 13 MPa knee) so the droop is visible.
    d = data.load_test_data(synthetic.synthetic_path()).slice(26.0, 32.0)
    # beta and V_pd act only through beta/V_pd (Eq. 4): fix the volumes at their true values.
    # ls_droop is an ordinary Parameters key (table2 has 0; calibrate starts it at 0.01).
    start = load_set("table2", {"V_pd": 0.008, "V_c": 0.0004})
    return calibrate(start, d, ["beta", "ls_droop"], thin=4, solver=Solver(rtol=1e-5, atol=1e-5))


@pytest.mark.slow
def test_recovers_true_beta_and_ls_droop(fitted):
    # Truth: beta = 2.0 GPa, ls_droop = 0.07. With 45 kPa white noise on 1501 residuals the
    # 95 % half-widths are about 2.9 % on beta and 0.0004 on ls_droop (measured: beta
    # 1.96 GPa, CI 1.90-2.02; ls_droop 0.0697, CI 0.0693-0.0701). Tolerances: beta within 3 %
    # (about one half-width), ls_droop within 0.002 (3 %: well above its half-width, to leave
    # room for the filter error of the 30 Hz input low-pass), and the 95 % intervals must
    # contain the true values.
    b, dr = fitted.values["beta"], fitted.values["ls_droop"]
    assert b == pytest.approx(2.0e9, rel=0.03)
    assert dr == pytest.approx(0.07, abs=0.002)
    assert fitted.ci_low["beta"] < 2.0e9 < fitted.ci_high["beta"]
    assert fitted.ci_low["ls_droop"] < 0.07 < fitted.ci_high["ls_droop"]
    assert fitted.params.ls_droop == pytest.approx(dr)
    # table2 start (beta 2.8 GPa, ls_droop 0.01): ~375 kPa; after: the 45 kPa noise floor plus
    # the input-filter error (the true parameters give ~47 kPa on this window)
    assert fitted.rmse_before > 300e3 and 40e3 < fitted.rmse_after < 52e3
    assert fitted.correlation.shape == (2, 2)
    assert np.allclose(np.diag(fitted.correlation), 1.0)


def test_calibrated_toml_loads(fitted, tmp_path):
    out = fitted.write_toml(tmp_path / "cal.toml")
    ps = load_set(out)
    assert ps.params.beta == pytest.approx(fitted.values["beta"])
    # ls_droop is written in [parameters] like any other key; no droop entries in [meta]
    assert ps.params.ls_droop == pytest.approx(fitted.values["ls_droop"])
    assert "ls_droop" in tomllib.loads(out.read_text())["parameters"]
    assert ps.meta["base"] == "table2" and not any("droop" in k for k in ps.meta)
    assert ps.params.load_model == "testbed"
    js = json.loads(fitted.to_json())
    assert set(js["estimates"]["beta"]) >= {"value", "ci_low", "ci_high"}


def test_bad_fit_keys():
    d = data.load_test_data(synthetic.synthetic_path()).slice(0, 4.0)
    with pytest.raises(LspumpError, match="did you mean beta"):
        calibrate(load("table2"), d, ["betta"])
    with pytest.raises(LspumpError, match="outside its bounds"):
        calibrate(load("table2"), d, ["beta"], bounds={"beta": (1e8, 1e9)})


def test_cli_calibrate_errors_and_json(tmp_path):
    r = CliRunner().invoke(
        app, ["calibrate", str(tmp_path / "none.csv"), "--params", "table2", "--fit", "beta"]
    )
    assert r.exit_code == 2 and "error: data file" in r.output and "not found" in r.output
    d = data.load_test_data(synthetic.synthetic_path()).slice(28.0, 32.0)
    path = data.save_test_data(d, tmp_path / "s.csv")
    r = CliRunner().invoke(
        app,
        [
            "calibrate",
            str(path),
            "--params",
            "table2",
            "--fit",
            "ls_droop",
            "--max-evals",
            "4",
            "--json",
            "--out",
            str(tmp_path / "o.toml"),
        ],
    )
    assert r.exit_code == 0, r.output
    js = json.loads(r.stdout)
    assert js["rmse_after_pa"] <= js["rmse_before_pa"]
    assert load_set(tmp_path / "o.toml").params.ls_droop == pytest.approx(
        js["estimates"]["ls_droop"]["value"]
    )
    bad = CliRunner().invoke(
        app, ["calibrate", str(path), "--params", "table2", "--fit", "droop"]
    )  # the old validation-layer key is gone
    assert bad.exit_code == 2 and "unknown parameter 'droop'" in bad.output


def test_written_set_keeps_the_set_overrides(tmp_path):
    """The calibrated TOML keeps every --set override the fit was made with: loading it gives
    the same parameters the fit used."""
    d = data.load_test_data(synthetic.synthetic_path()).slice(28.0, 32.0)
    path = data.save_test_data(d, tmp_path / "s.csv")
    out = tmp_path / "o.toml"
    r = CliRunner().invoke(
        app,
        [
            "calibrate",
            str(path),
            "--params",
            "table2",
            "--fit",
            "ls_droop",
            "--set",
            "V_pd=8L",
            "--set",
            "K_AG=5",
            "--max-evals",
            "2",
            "--json",
            "--out",
            str(out),
        ],
    )
    assert r.exit_code == 0, r.output
    back = load_set(out).params
    assert back.V_pd == pytest.approx(0.008) and back.K_AG == 5.0
    assert json.loads(r.stdout)["overrides"] == {"V_pd": "8L", "K_AG": "5"}


def test_intervals_stay_inside_bounds():
    """A bound close to the estimate clips the 95 % interval (and a positive key's interval,
    computed in log space, stays positive)."""
    d = data.load_test_data(synthetic.synthetic_path()).slice(28.0, 30.0)
    start = load_set("table2", {"V_pd": 0.008, "V_c": 0.0004, "beta": 2e9, "ls_droop": 0.1})
    res = calibrate(
        start,
        d,
        ["ls_droop"],
        bounds={"ls_droop": (0.0698, 0.2)},
        thin=4,
        max_nfev=8,
        solver=Solver(rtol=1e-5, atol=1e-5),
    )
    lo, hi = 0.0698, 0.2
    assert lo <= res.ci_low["ls_droop"] <= res.values["ls_droop"] <= res.ci_high["ls_droop"] <= hi


def test_weakly_identifiable_pair_is_reported():
    from lspump.errors import LspumpWarning

    d = data.load_test_data(synthetic.synthetic_path()).slice(28.0, 30.0)
    with pytest.warns(LspumpWarning, match="beta, V_pd are poorly identifiable"):
        res = calibrate(
            load_set("table2"),
            d,
            ["beta", "V_pd"],
            thin=8,
            max_nfev=2,
            solver=Solver(rtol=1e-5, atol=1e-5),
        )
    assert res.notes and "poorly identifiable" in res.notes[0]
