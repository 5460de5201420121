"""Bad values of the model-extension parameters (house style of tests/bad_input): an error
naming the parameter, its unit and the valid range; atypical values warn but load."""

import re

import pytest

from lspump.errors import LspumpError, ParameterRangeWarning
from lspump.model.sets import load

ABSURD = [
    ("leak_discharge", "-1e-12", "must be >= 0 m^3/s/Pa"),
    ("leak_discharge", "1e-3", "outside the physical range 0 .. 1e-08 m^3/s/Pa"),
    ("leak_control", "1", "outside the physical range 0 .. 1e-08 m^3/s/Pa"),
    ("leak_control", "2 L/min", "is a m^3/s unit, but parameter leak_control is in m^3/s/Pa"),
    ("damping_length_supply", "0.5", "outside the physical range -0.1 .. 0.1 m"),
    ("damping_length_tank", "-2m", "outside the physical range -0.1 .. 0.1 m"),
    ("damping_length_tank", "nan", "cannot parse"),
    ("Re_critical", "-5", "must be >= 0"),
    ("Re_critical", "1e9", "outside the physical range 0 .. 100000"),
    ("nu", "0", "must be > 0 m^2/s"),
    ("nu", "5 bar", "is a Pa unit, but parameter nu is in m^2/s"),
    ("spool_overlap", "-1um", "must be >= 0 m"),
    ("spool_overlap", "0.05", "outside the physical range 0 .. 0.01 m"),
    ("spool_overlap", "2mm", "must be smaller than spool_travel = 0.001 m"),
]


@pytest.mark.parametrize("key,value,needle", ABSURD, ids=[f"{k}={v}" for k, v, _ in ABSURD])
def test_api_rejects(key, value, needle):
    with pytest.raises(LspumpError) as e:
        load("thesis", {key: value})
    assert needle in str(e.value) and key in str(e.value), str(e.value)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize(
    "key,value,needle", ABSURD[::3], ids=[f"{k}={v}" for k, v, _ in ABSURD[::3]]
)
def test_cli_rejects(cli, cli_error, tmp_path, key, value, needle):
    cli_error(cli("trim", "--set", f"{key}={value}"), needle, tmp_path, [])


ATYPICAL = [
    ("leak_discharge", "1e-10", "typical range 0 .. 1e-11 m^3/s/Pa"),
    ("damping_length_supply", "5cm", "typical range -0.03 .. 0.03 m"),
    ("Re_critical", "5000", "typical range 0 .. 3000"),
    ("nu", "1e-3", "typical range 5e-06 .. 0.0005 m^2/s"),
    ("spool_overlap", "0.8mm", "typical range 0 .. 0.0005 m"),
]


@pytest.mark.parametrize("key,value,needle", ATYPICAL, ids=[k for k, _, _ in ATYPICAL])
def test_atypical_values_warn_but_load(key, value, needle):
    with pytest.warns(ParameterRangeWarning, match=re.escape(needle)):
        p = load("thesis", {key: value})
    assert getattr(p, key) != 0


def test_units_convert():
    p = load(
        "thesis",
        {
            "leak_discharge": "0.006 L/min/bar",
            "nu": "46 cSt",
            "spool_overlap": "20 um",
            "damping_length_tank": "7 mm",
        },
    )
    assert p.leak_discharge == pytest.approx(1e-12)
    assert (p.nu, p.spool_overlap, p.damping_length_tank) == pytest.approx((46e-6, 2e-5, 7e-3))
