"""``lspump efficiency``: the JSON contract, the files it writes (all or none), one-line
errors with exit status 2."""

import json
from pathlib import Path

import pandas as pd
import pytest
from regression_values import assert_regression

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "cycles"
EXCAVATOR = EXAMPLES / "excavator_dig_lift_swing_dump.toml"
DUTY = EXAMPLES / "duty_step_ramp.toml"
KEYS = {
    "energy_in_j",
    "energy_out_j",
    "efficiency",
    "losses_j",
    "balance_error",
    "volumetric_efficiency",
    "input_j",
    "model_terms_j",
    "stored_change_j",
    "balance_residual_j",
    "duration_s",
    "peak_input_power_w",
    "peak_output_power_w",
    "mean_input_power_w",
    "peak_shaft_torque_nm",
    "volumes_m3",
    "phases",
    "quadrature",
    "consistency",
    "cycle",
    "parameter_set",
    "balance_worst_step",
}
LOSSES = {
    "fcv_metering",
    "pdfcv_supply_edge",
    "pdfcv_tank_edge",
    "ksva_leakage",
    "pump_leakage_discharge",
    "pump_leakage_control",
    "spool_viscous",
    "actuator_viscous",
    "spool_stops",
    "actuator_stops",
}


def test_json_contract_and_files(cli, tmp_path):
    out, summ, plots = tmp_path / "p.parquet", tmp_path / "s.json", tmp_path / "figs"
    r = cli(
        "efficiency",
        "--cycle",
        EXCAVATOR,
        "--json",
        "--out",
        out,
        "--summary",
        summ,
        "--plot",
        plots,
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert KEYS <= set(d)
    assert set(d["losses_j"]) == LOSSES and all(
        isinstance(v, float) for v in d["losses_j"].values()
    )
    assert d["parameter_set"] == "table2" and d["duration_s"] == 16.0
    assert_regression(d["energy_in_j"], "cycle_excavator_energy_in_j")
    assert d["efficiency"] == pytest.approx(d["energy_out_j"] / d["energy_in_j"])
    assert abs(d["balance_error"]) < 1e-6
    assert [ph["name"] for ph in d["phases"]] == [
        "dig",
        "lift-swing",
        "dump",
        "swing-back",
        "stand-by",
    ]
    assert json.loads(summ.read_text()) == d
    prov = d["provenance"]
    assert prov["command"] == "lspump efficiency" and prov["parameter_set"]["name"] == "table2"
    assert prov["data"][0]["kind"] == "work cycle" and prov["synthetic_data"] is False
    df = pd.read_parquet(out)
    assert df.columns[0] == "t [s]" and len(df) == 160001 and "loss_fcv_metering [W]" in df
    assert sorted(p.name for p in plots.iterdir()) == [
        "efficiency_energy.png",
        "efficiency_losses.png",
        "efficiency_power.png",
    ]


def test_text_output_and_params_override(cli, tmp_path):
    r = cli(
        "efficiency",
        "--cycle",
        DUTY,
        "--params",
        "thesis",
        "--set",
        "K_AG=2",
        "--quiet",
        "--plot",
        tmp_path / "f",
        "--plot-format",
        "svg",
    )
    assert r.exit_code == 0, r.output
    assert "efficiency" in r.stdout and "balance error" in r.stdout
    assert "FCV metering at the margin" in r.stdout
    assert sorted(p.name for p in (tmp_path / "f").iterdir()) == [
        "efficiency_energy.svg",
        "efficiency_losses.svg",
        "efficiency_power.svg",
    ]


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--cycle", "missing.toml"], "not found"),
        (
            ["--cycle", EXCAVATOR, "--params", "thesis"],
            "[inputs.p_load]: the load pressure is an input only in the test-bed mode",
        ),
        (["--cycle", EXCAVATOR, "--params", "nosuchset"], "unknown parameter set"),
        (["--cycle", EXCAVATOR, "--out", "x.txt"], "--out"),
        (["--cycle", EXCAVATOR, "--summary", "x.csv"], "--summary"),
        (["--cycle", EXCAVATOR, "--rtol", "5"], "--rtol"),
        (["--cycle", EXCAVATOR, "--plot", "f", "--plot-format", "gif"], "--plot-format"),
        (["--cycle", EXCAVATOR, "--set", "beta=-1"], "beta"),
        ([], "--cycle"),
    ],
)
def test_errors_are_one_line_exit_2(cli, cli_error, tmp_path, args, needle):
    r = cli("efficiency", *args)
    cli_error(r, needle)


def test_no_half_written_outputs(cli, cli_error, tmp_path):
    """A cycle that fails after the output options were accepted leaves nothing behind."""
    bad = tmp_path / "bad.toml"
    bad.write_text(EXCAVATOR.read_text().replace('params = "table2"', 'params = "thesis"'))
    before = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*"))
    r = cli(
        "efficiency",
        "--cycle",
        bad,
        "--plot",
        tmp_path / "figs",
        "--out",
        tmp_path / "o.csv",
        "--summary",
        tmp_path / "s.json",
    )
    cli_error(r, "bad.toml:", folder=tmp_path, before=before)


def test_cycle_without_params_needs_the_option(cli, cli_error, tmp_path):
    f = tmp_path / "c.toml"
    f.write_text(
        "[cycle]\nname = 'c'\nsource = 's'\n[inputs.A_o]\npoints = [[0, 3e-5], [0.1, 3e-5]]\n"
    )
    cli_error(cli("efficiency", "--cycle", f), "give --params NAME")
    r = cli("efficiency", "--cycle", f, "--params", "thesis", "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["duration_s"] == pytest.approx(0.1)
