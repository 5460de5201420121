"""Bad inputs to the test-bed stage: calibration keys that cannot be identified, bad budgets
and bounds, wrong argument types to validation and the profiles."""

import pytest

import lspump
from lspump.errors import LspumpError, LspumpTypeError
from lspump.testbed import data, metrics, profiles, simulation, synthetic
from lspump.testbed.calibration import calibrate


@pytest.fixture(scope="module")
def run():
    return data.load_test_data(synthetic.synthetic_path()).slice(26.0, 30.0)


@pytest.fixture(scope="module")
def t2():
    return lspump.load_set("table2")


CAL = {
    "J_m-no-effect": (dict(fit=["J_m"]), "J_m does not change the discharge pressure"),
    "V_L-no-effect": (dict(fit=["beta", "V_L"]), "V_L does not change the discharge pressure"),
    "beta-with-volumes": (
        dict(fit=["beta", "V_pd", "V_c"]),
        "beta, V_pd and V_c cannot be told apart",
    ),
    "max-evals-0": (
        dict(fit=["beta"], max_nfev=0),
        "max_nfev must be a whole number >= 1, got 0",
    ),
    "thin-0": (dict(fit=["beta"], thin=0), "thin must be a whole number >= 1"),
    "diff-step": (
        dict(fit=["beta"], diff_step=2.0),
        "diff_step must be a number in [1e-06, 0.5], got 2.0",
    ),
    "fit-text": (dict(fit="beta"), "fit must be a list of parameter keys"),
    "fit-empty": (dict(fit=[]), "--fit needs at least one parameter"),
    "fit-unknown": (dict(fit=["betta"]), "did you mean beta"),
    "fit-load-model": (dict(fit=["load_model"]), "load_model cannot be fitted"),
    "bounds-reversed": (
        dict(fit=["beta"], bounds={"beta": (3e9, 1e9)}),
        "low 3e+09 must be below high 1e+09",
    ),
    "bounds-exclude-start": (dict(fit=["beta"], bounds={"beta": (1e8, 1e9)}), "outside its bounds"),
    "bounds-unphysical": (dict(fit=["beta"], bounds={"beta": (1e3, 1e10)}), "bound 1000 of beta"),
    "solver-type": (dict(fit=["beta"], solver="tight"), "solver must be a lspump Solver"),
}


@pytest.mark.parametrize("case", sorted(CAL))
def test_calibrate_rejects(run, t2, case):
    kw, needle = CAL[case]
    with pytest.raises(LspumpError) as e:
        calibrate(t2, run, **kw)
    assert needle in str(e.value), str(e.value)


def test_calibrate_data_types(t2, run):
    with pytest.raises(LspumpTypeError, match="data must be TestData"):
        calibrate(t2, "run.csv", ["beta"])
    with pytest.raises(LspumpError, match="no data runs"):
        calibrate(t2, [], ["beta"])
    with pytest.raises(LspumpTypeError, match="params must be Parameters or a ParameterSet"):
        calibrate("table2", run, ["beta"])


def test_cli_calibrate_unidentifiable(tmp_path, cli, cli_error, run):
    path = data.save_test_data(run, tmp_path / "r.csv")
    cli_error(
        cli("calibrate", path, "--fit", "J_m,beta", "--out", "cal.toml"),
        "J_m does not change the discharge pressure",
        tmp_path,
        ["r.csv", "r.toml"],
    )


OTHER = {
    "validate-params": (
        lambda r: metrics.validate("table2", r),
        LspumpTypeError,
        "validate: params must be",
    ),
    "validate-data": (
        lambda r: metrics.validate(lspump.load("table2"), "r.csv"),
        LspumpTypeError,
        "data must be TestData",
    ),
    "validate-set-points": (
        lambda r: metrics.validate(lspump.load("table2"), r, set_points=1),
        LspumpError,
        "set_points must be a whole number >= 2, got 1",
    ),
    "validate-set-points-float": (
        lambda r: metrics.validate(lspump.load("table2"), r, set_points=2.5),
        LspumpTypeError,
        "set_points must be a whole number",
    ),
    "validate-short": (
        lambda r: metrics.validate(lspump.load("table2"), r.slice(26.0, 28.0)),
        LspumpError,
        "fewer than two sets of 2001 points",
    ),
    "simulate-test-filter": (
        lambda r: simulation.simulate_test(lspump.load("table2"), r, input_filter_hz="30"),
        LspumpTypeError,
        "input_filter_hz must be a finite number [Hz], got '30'",
    ),
    "simulate-test-nyquist": (
        lambda r: simulation.simulate_test(lspump.load("table2"), r, input_filter_hz=600.0),
        LspumpError,
        "below the Nyquist frequency",
    ),
    "fft-index": (
        lambda r: metrics.validate(lspump.load("table2"), r).fft(9),
        LspumpError,
        "set_index must be a whole number in [1, 2], got 9",
    ),
    "load-path-type": (
        lambda r: data.load_test_data(5),
        LspumpTypeError,
        "path must be a file path",
    ),
    "resample-rate": (
        lambda r: data.resample(r, -1.0),
        LspumpError,
        "resample rate must be a number > 0 Hz, got -1",
    ),
    "save-suffix": (
        lambda r: data.save_test_data(r, "r.txt"),
        LspumpError,
        "use a .csv or .parquet suffix",
    ),
    "profile-duration": (
        lambda r: profiles.dynamic_load_profile(duration=-1.0),
        LspumpError,
        "duration must be a number > 0 s, got -1",
    ),
    "profile-steps": (
        lambda r: profiles.dynamic_load_profile(duration=2.0, step=2.0),
        LspumpError,
        "at least two steps",
    ),
    "test-kind": (
        lambda r: profiles.make_test_inputs(lspump.load("table2"), kind="ramp"),
        LspumpError,
        "kind must be one of 'dynamic', 'quasi-steady', got 'ramp'",
    ),
    "flow-negative": (
        lambda r: profiles.fcv_area_for_flow(lspump.load("table2"), -1.0),
        LspumpError,
        "flow must be a number > 0 m^3/s (or a text such as '20 L/min'), got -1",
    ),
    "flow-wrong-unit": (
        lambda r: profiles.fcv_area_for_flow(lspump.load("table2"), "20 bar"),
        LspumpError,
        "is a Pa unit",
    ),
    "flow-bool": (
        lambda r: profiles.fcv_area_for_flow(lspump.load("table2"), True),
        LspumpError,
        "flow must be a number",
    ),
    "synthetic-suffix": (
        lambda r: synthetic.write_synthetic("s.parquet", r),
        LspumpError,
        "use a .csv suffix",
    ),
    "synthetic-name": (
        lambda r: synthetic.synthetic_path("nope"),
        LspumpError,
        "no shipped synthetic data set 'nope'",
    ),
}


@pytest.mark.parametrize("case", sorted(OTHER))
def test_testbed_api_rejects(run, case, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    fn, kind, needle = OTHER[case]
    with pytest.raises(kind) as e:
        fn(run)
    assert needle in str(e.value), str(e.value)
    assert list(tmp_path.iterdir()) == []
