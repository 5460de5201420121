"""Bad test-bed data files: every problem names the file and the column (API and CLI)."""

import numpy as np
import pytest

from lspump.errors import LspumpError
from lspump.testbed.data import load_test_data

HEAD = "time [s],load_pressure [bar],discharge_pressure [MPa],flow [L/min]\n"


def rows(n=50, dt=1e-3, pl=20.0, pd=5.0, q=20.0):
    return "".join(f"{i * dt:.6g},{pl + i / 10},{pd + i / 100},{q}\n" for i in range(n))


GOOD = HEAD + rows()

CASES = {
    "MPa-labelled-Pa": (
        HEAD.replace("[MPa]", "[Pa]") + rows(),
        "peak at 5.49 Pa",
        "is it bar or MPa",
    ),
    "bar-labelled-Pa": (HEAD.replace("[bar]", "[Pa]") + rows(), "peak at 24.9 Pa", "load_pressure"),
    "Pa-labelled-MPa": (
        HEAD.replace("[MPa]", "[MPa]") + rows(pd=5e6),
        "above what a test bed records",
        "discharge_pressure",
    ),
    "ms-labelled-s": (HEAD + rows(dt=1.0), "samples are 1 s apart", "is it ms?"),
    "s-labelled-ms": (
        HEAD.replace("[s]", "[ms]") + rows(dt=1e-3),
        "samples are 1e-06 s apart",
        "time",
    ),
    "Lpm-labelled-m3s": (
        HEAD.replace("[L/min]", "[m^3/s]") + rows(),
        "values peak at 20 m^3/s",
        "L/min",
    ),
    "no-unit-pressure": (
        HEAD.replace("discharge_pressure [MPa]", "discharge_pressure") + rows(),
        "no unit in the header",
        "discharge_pressure [Pa]",
    ),
    "no-unit-time": (
        HEAD.replace("time [s]", "time") + rows(),
        "no unit in the header",
        "'time [s]'",
    ),
    "no-unit-flow": (
        HEAD.replace("flow [L/min]", "flow") + rows(),
        "no unit in the header",
        "flow [m^3/s]",
    ),
    "duplicated-column": (
        HEAD.rstrip()
        + ",load_pressure [MPa]\n"
        + "".join(f"{i / 1000},20,5,20,2\n" for i in range(5)),
        "column 'load_pressure' appears twice",
        "keep one",
    ),
    "duplicated-identical-name": (
        "time [s],time [s],load_pressure [bar],discharge_pressure [MPa]\n0,0,20,5\n0.001,0.001,20,5\n",
        "column 'time' appears twice",
        "time",
    ),
    "semicolon-separated": (
        HEAD.replace(",", ";") + rows().replace(",", ";"),
        "separated by ';'",
        "comma-separated",
    ),
    "tab-separated": (
        HEAD.replace(",", "\t") + rows().replace(",", "\t"),
        "separated by tab",
        "comma",
    ),
    "header-only": (HEAD, "needs at least 2 rows of data, has 0", "run.csv"),
    "one-row": (HEAD + rows(1), "needs at least 2 rows of data, has 1", "run.csv"),
    "empty-file": ("", "cannot read", "run.csv"),
    "non-numeric": (
        HEAD + rows(5) + "0.005,abc,5,20\n",
        "non-numeric value 'abc' at data row 6",
        "load_pressure",
    ),
    "nan-value": (
        HEAD + rows(5).replace(",20.2,", ",,"),
        "missing/NaN value(s), first at data row 3",
        "load_pressure",
    ),
    "decreasing-time": (
        HEAD + rows(5).replace("0.003,", "0.0005,"),
        "decreasing time",
        "not strictly increasing",
    ),
    "duplicated-time": (HEAD + rows(5).replace("0.002,", "0.001,"), "duplicated time", "row"),
    "below-minus-one-bar": (
        HEAD + rows(5).replace(",20.3,", ",-3,"),
        "below -1 bar",
        "load_pressure",
    ),
    "unknown-unit": (
        HEAD.replace("[bar]", "[furlong]") + rows(),
        "unknown unit 'furlong'",
        "load_pressure",
    ),
    "wrong-dimension": (
        HEAD.replace("[bar]", "[L/min]") + rows(),
        "is a m^3/s unit",
        "load_pressure",
    ),
    "missing-column": (
        HEAD.replace("discharge_pressure [MPa]", "pd [MPa]") + rows(),
        "missing column 'discharge_pressure'",
        "columns are",
    ),
    "misnamed-column": (
        HEAD.replace("load_pressure", "load_presure") + rows(),
        "did you mean 'load_presure [bar]'",
        "missing column 'load_pressure'",
    ),
    "unknown-column": (
        HEAD.replace("flow", "flwo") + rows(),
        "unknown column 'flwo [L/min]'; did you mean 'flow'",
        "run.csv",
    ),
}


def _write(tmp_path, text):
    p = tmp_path / "run.csv"
    p.write_text(text)
    return p


@pytest.mark.parametrize("case", sorted(CASES))
def test_api(tmp_path, case):
    text, n1, n2 = CASES[case]
    with pytest.raises(LspumpError) as e:
        load_test_data(_write(tmp_path, text))
    msg = str(e.value)
    assert n1 in msg and n2 in msg and "run.csv" in msg, msg


@pytest.mark.parametrize("case", sorted(CASES))
def test_cli_validate(tmp_path, cli, cli_error, case):
    text, n1, _ = CASES[case]
    f = _write(tmp_path, text)
    cli_error(cli("validate", f, "--json"), n1, tmp_path, ["run.csv"])


SIDECAR = {
    "speed-pressure-unit": ('speed = "500 bar"\n', "speed: unit 'bar' is a Pa unit"),
    "speed-absurd": (
        'speed = "1e9 rpm"\n',
        "speed: '1e9 rpm' is 1e+09 rpm, above the physical limit 19098.6 rpm",
    ),
    "speed-negative": ("speed = -500\n", "speed: must be a positive number"),
    "speed-bool": ("speed = true\n", "speed: True is not a number"),
    "area-absurd": ('fcv_area = "2 m^2"\n', "above the physical limit 0.1 m^2"),
    "area-length-unit": ('fcv_area = "5 mm"\n', "fcv_area: unit 'mm' is a m unit"),
    "bad-toml": ("speed = = 500\n", "sidecar file"),
    "not-utf8": (b'speed = "500\xff"\n', "not UTF-8"),
}


@pytest.mark.parametrize("case", sorted(SIDECAR))
def test_bad_sidecar(tmp_path, case):
    text, needle = SIDECAR[case]
    p = _write(tmp_path, GOOD)
    side = tmp_path / "run.toml"
    side.write_bytes(text) if isinstance(text, bytes) else side.write_text(text)
    with pytest.raises(LspumpError) as e:
        load_test_data(p)
    assert needle in str(e.value), str(e.value)


@pytest.mark.parametrize(
    "opt,value,needle",
    [
        ("--speed", "1e9rpm", "above the physical limit"),
        ("--speed", "-5", "must be a positive number"),
        ("--speed", "fast", "cannot parse 'fast'"),
        ("--fcv-area", "-1e-6", "must be a positive number"),
        ("--fcv-area", "3 m^2", "above the physical limit 0.1 m^2"),
    ],
)
def test_cli_settings(tmp_path, cli, cli_error, opt, value, needle):
    f = _write(tmp_path, GOOD)
    cli_error(cli("validate", f, opt, value), needle, tmp_path, ["run.csv"])


def test_suffix_missing_folder_and_corrupt_parquet(tmp_path):
    with pytest.raises(LspumpError, match="unsupported suffix '.xlsx'"):
        load_test_data(tmp_path / "run.xlsx")
    with pytest.raises(LspumpError, match="not found"):
        load_test_data(tmp_path / "none.csv")
    (tmp_path / "d.csv").mkdir()
    with pytest.raises(LspumpError, match="is not a file"):
        load_test_data(tmp_path / "d.csv")
    (tmp_path / "bad.parquet").write_bytes(b"PAR1 not really")
    with pytest.raises(LspumpError, match="not a readable Parquet file"):
        load_test_data(tmp_path / "bad.parquet")
    (tmp_path / "latin.csv").write_bytes(HEAD.encode() + b"0,2\xe9,5,20\n")
    with pytest.raises(LspumpError, match="not UTF-8"):
        load_test_data(tmp_path / "latin.csv")


def test_duplicated_parquet_columns(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    t = pa.table(
        [np.arange(5) / 1e3, np.full(5, 2e6), np.full(5, 5e6), np.full(5, 3e6)],
        names=["time [s]", "load_pressure [Pa]", "discharge_pressure [Pa]", "load_pressure [Pa]"],
    )
    pq.write_table(t, tmp_path / "dup.parquet")
    with pytest.raises(LspumpError, match="column 'load_pressure' appears twice"):
        load_test_data(tmp_path / "dup.parquet")


def test_good_file_still_loads(tmp_path):
    d = load_test_data(_write(tmp_path, GOOD), speed="500 rpm")
    assert d.n == 50 and d.load_pressure[0] == pytest.approx(2e6)
