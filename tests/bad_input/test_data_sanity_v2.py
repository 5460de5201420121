"""Test-bed data that can be read but look wrong (issue 16 item 5): a time origin away from
zero, pressures whose magnitudes are implausible for the declared unit, columns swapped, and a
motor-load parameter set used on a test-bed run, each a DataSanityWarning naming the file and
the reason, or an error where the data cannot be right."""

import warnings

import numpy as np
import pytest

from lspump.errors import DataSanityWarning, LspumpError
from lspump.testbed.data import check_against, load_test_data, sanity_warnings

HEAD = "time [s],load_pressure [MPa],discharge_pressure [MPa],flow [L/min]\n"


def rows(n=200, dt=1e-3, t0=0.0, pl=2.0, pd=4.9, q=20.0):
    """A run with a 2.9 MPa margin (table2's), pressures in MPa."""
    return "".join(
        f"{t0 + i * dt:.6g},{pl + 0.2 * np.sin(i / 20):.6g},{pd + 0.2 * np.sin(i / 20):.6g},{q}\n"
        for i in range(n)
    )


def _load(tmp_path, text, name="run.csv"):
    f = tmp_path / name
    f.write_text(text)
    return load_test_data(f)


def test_good_run_gives_no_warning(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = _load(tmp_path, HEAD + rows())
        assert sanity_warnings(d) == []
        from lspump.model.sets import load

        assert check_against(load("table2"), d) == []


@pytest.mark.parametrize(
    "t0,needle",
    [
        (-10.0, "the time axis starts at -10 s, not 0 (time origin)"),
        (5.0, "the time axis starts at 5 s, not 0"),
        (-0.01, "starts at -0.01 s"),
    ],
)
def test_time_origin_warned(tmp_path, t0, needle):
    with pytest.warns(DataSanityWarning, match="time origin") as w:
        _load(tmp_path, HEAD + rows(t0=t0))
    assert any(needle in str(x.message) for x in w) and "run.csv" in str(w[0].message)


def test_first_sample_one_spacing_late_is_fine(tmp_path):
    """A logger whose first sample is at t = dt is not flagged."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _load(tmp_path, HEAD + rows(t0=1e-3))


@pytest.mark.parametrize(
    "unit,margin_bar",
    [("bar", "is 2.9 bar"), ("kPa", "is 0.029 bar"), ("psi", "is 0.1999 bar")],
    ids=["MPa-as-bar", "MPa-as-kPa", "MPa-as-psi"],
)
def test_pressure_unit_implausible_for_an_ls_pump(tmp_path, unit, margin_bar):
    """MPa values labelled [bar] pass the peak check (5 bar is a pressure a test bed records)
    but give a margin of 2.9 bar: an LS pump holds 5 .. 50 bar (the issue's RMSE 2659 kPa)."""
    head = HEAD.replace("[MPa]", f"[{unit}]")
    with pytest.warns(
        DataSanityWarning, match=r"median pressure margin .* below the 5 \.\. 50 bar"
    ) as w:
        _load(tmp_path, head + rows())
    assert margin_bar in str(w[0].message) and "unit label" in str(w[0].message)


def test_margin_above_typical(tmp_path):
    with pytest.warns(DataSanityWarning, match="above the 5 .. 50 bar"):
        _load(tmp_path, HEAD + rows(pl=2.0, pd=9.0))


def test_swapped_pressure_columns_refused(tmp_path):
    with pytest.raises(
        LspumpError, match=r"discharge pressure lies below the load pressure.*swapped"
    ):
        _load(tmp_path, HEAD + rows(pl=4.9, pd=2.0))


def test_motor_load_set_on_a_test_bed_run(tmp_path):
    from lspump.model.sets import load

    d = _load(tmp_path, HEAD + rows())
    with pytest.warns(
        DataSanityWarning, match=r"motor-load parameter set \(load_model = 'motor'\)"
    ):
        check_against(load("thesis"), d)


def test_margin_far_from_the_sets(tmp_path):
    from lspump.model.sets import load

    d = _load(tmp_path, HEAD + rows(pl=2.0, pd=2.9))  # 9 bar: typical, but not table2's 29
    with pytest.warns(DataSanityWarning, match=r"0\.31 x the parameter set's margin 29 bar"):
        check_against(load("table2"), d)


def test_validate_warns_about_a_motor_set(tmp_path):
    """The warning comes from lspump.testbed.validate itself (and the CLI prints it)."""
    from lspump.model.sets import load
    from lspump.testbed import validate

    text = HEAD + rows(n=4002)
    f = tmp_path / "run.csv"
    f.write_text(text)
    (tmp_path / "run.toml").write_text('speed = "500 rpm"\nfcv_area = "6.5e-6 m^2"\n')
    d = load_test_data(f)
    with pytest.warns(DataSanityWarning, match="motor-load parameter set"):
        validate(load("thesis"), d)


def test_cli_prints_the_warnings(tmp_path, cli):
    (tmp_path / "run.csv").write_text(HEAD.replace("[MPa]", "[bar]") + rows(n=4002, t0=-10.0))
    (tmp_path / "run.toml").write_text('speed = "500 rpm"\nfcv_area = "6.5e-6 m^2"\n')
    r = cli("validate", "run.csv", "--params", "thesis", "-q")
    assert r.exit_code == 0, r.output
    w = [ln for ln in r.stderr.splitlines() if ln.startswith("warning:")]
    assert any("time origin" in ln for ln in w), w
    assert any("median pressure margin" in ln for ln in w), w
    assert any("motor-load parameter set" in ln for ln in w), w
