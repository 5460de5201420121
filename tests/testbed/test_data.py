"""Test-bed data files: units, sidecar, checks, CSV and Parquet round trip."""

from __future__ import annotations

import numpy as np
import pytest

from lspump.errors import LspumpError
from lspump.testbed import data, synthetic

SHIPPED = synthetic.synthetic_path()


def _write(tmp_path, text, name="run.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


GOOD = "time [s],load_pressure [bar],discharge_pressure [MPa],flow [L/min]\n" + "".join(
    f"{i / 1000},{20 + i},{5.0 + i / 10},{20}\n" for i in range(5)
)


def test_units_converted_and_sidecar(tmp_path):
    p = _write(tmp_path, GOOD)
    (tmp_path / "run.toml").write_text('speed = "750 rpm"\nfcv_area = "6.5 mm^2"\n')
    d = data.load_test_data(p)
    assert d.load_pressure[1] == pytest.approx(21e5)
    assert d.discharge_pressure[1] == pytest.approx(5.1e6)
    assert d.flow[0] == pytest.approx(20e-3 / 60)
    assert d.speed == pytest.approx(750 * 2 * np.pi / 60)
    assert d.fcv_area == pytest.approx(6.5e-6)
    assert data.load_test_data(p, speed="500").speed == pytest.approx(500 * 2 * np.pi / 60)


@pytest.mark.parametrize(
    "text,needle",
    [
        (GOOD.replace("load_pressure", "load_presure"), "did you mean 'load_presure [bar]'"),
        (
            GOOD.replace("discharge_pressure [MPa]", "pd [MPa]"),
            "missing column 'discharge_pressure'",
        ),
        (GOOD.replace("0.002,", "0.001,"), "duplicated time"),
        (GOOD.replace("0.003,", "0.0005,"), "not strictly increasing"),
        (GOOD.replace(",22,", ",,"), "missing/NaN"),
        (GOOD.replace(",23,", ",-3,"), "below -1 bar"),
        (GOOD.replace("[bar]", "[furlong]"), "unknown unit 'furlong'"),
        (GOOD.replace("[bar]", "[L/min]"), "is a m^3/s unit"),
    ],
)
def test_bad_inputs_name_the_problem(tmp_path, text, needle):
    p = _write(tmp_path, text)
    with pytest.raises(LspumpError) as e:
        data.load_test_data(p)
    assert needle in str(e.value) and "run.csv" in str(e.value)


def test_bad_sidecar_and_missing_file(tmp_path):
    p = _write(tmp_path, GOOD)
    (tmp_path / "run.toml").write_text('speed = "500 bar"\n')
    with pytest.raises(LspumpError, match="speed"):
        data.load_test_data(p)
    with pytest.raises(LspumpError, match="not found"):
        data.load_test_data(tmp_path / "nope.parquet")


def test_csv_and_parquet_round_trip(tmp_path):
    d = data.load_test_data(SHIPPED).slice(0, 1.0)
    for suffix in (".csv", ".parquet"):
        out = data.save_test_data(d, tmp_path / f"rt{suffix}")
        back = data.load_test_data(out)
        np.testing.assert_allclose(back.t, d.t, rtol=1e-9)
        np.testing.assert_allclose(back.discharge_pressure, d.discharge_pressure, rtol=1e-9)
        np.testing.assert_allclose(back.flow, d.flow, rtol=1e-9)
        assert back.speed == pytest.approx(d.speed) and back.fcv_area == pytest.approx(d.fcv_area)
