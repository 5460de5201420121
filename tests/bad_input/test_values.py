"""Physically absurd values: outside a parameter's physical range an error naming the
parameter, its unit and the range; outside its typical range a warning (kept, on stderr)."""

import re
import warnings

import pytest

from lspump.errors import LspumpError, ParameterRangeWarning
from lspump.model.sets import load

ABSURD = [
    ("beta", "1e300", "outside the physical range 1e+06 .. 1e+11 Pa"),
    ("m_spool", "1e-300", "outside the physical range 1e-05 .. 10 kg"),
    ("N", "9.5", "must be a whole number"),
    ("N", "0", "outside the physical range 1 .. 40"),
    ("omega_p", "1e9", "outside the physical range 0.1 .. 2000 rad/s"),
    ("omega_p", "-100rpm", "must be > 0 rad/s"),
    ("A_o", "-1e-6", "must be >= 0 m^2"),
    ("V_L", "0", "must be > 0 m^3"),
    ("d", "10", "outside the physical range"),
    ("k_spool", "1e12", "outside the physical range"),
    ("margin", "1e9", "outside the physical range"),
    ("K_SVA", "1", "outside the physical range"),
    ("theta", "10", "outside the physical range -3.14159 .. 3.14159 rad"),
    ("gamma", "-1", "must be >= 0 rad"),
    ("rho", "1", "outside the physical range"),
    ("C_d", "1.5", "outside the physical range > 0 and <= 1"),
    ("C_c", "0", "must be > 0"),
    ("ls_droop", "1", "outside the physical range 0 .. 0.999"),
    ("zeta_stop", "-1", "must be >= 0"),
    ("spool_travel", "0", "must be > 0 m"),
    ("y_max", "5", "outside the physical range"),
    ("alpha_max", "2", "outside the physical range"),
    ("J_m", "1e9", "outside the physical range"),
    ("P_tank", "-1e6", "outside the physical range -100000 .. 5e+06 Pa"),
    ("dp_laminar", "0", "must be > 0 Pa"),
    ("beta", "inf", "cannot parse"),
    ("L", "1km", "unknown unit 'km'"),
    ("margin", "21 m", "is a m unit, but parameter margin is in Pa"),
    ("load_model", "pump", "not valid; use 'motor' or 'testbed'"),
]


@pytest.mark.parametrize("key,value,needle", ABSURD, ids=[f"{k}={v}" for k, v, _ in ABSURD])
def test_api_rejects(key, value, needle):
    with pytest.raises(LspumpError) as e:
        load("thesis", {key: value})
    assert needle in str(e.value) and key in str(e.value), str(e.value)


@pytest.mark.parametrize("key,value,needle", ABSURD, ids=[f"{k}={v}" for k, v, _ in ABSURD])
def test_cli_rejects(cli, cli_error, tmp_path, key, value, needle):
    cli_error(cli("trim", "--set", f"{key}={value}"), needle, tmp_path, [])


ATYPICAL = [
    ("beta", "5e9", "typical range 1e+08 .. 3e+09 Pa"),
    ("omega_p", "5000rpm", "typical range 10 .. 400 rad/s"),
    ("K_AG", "2e4", "typical range 0 .. 10000 N s/m"),
    ("N", "21", "typical range 5 .. 13"),
    ("V_pd", "0.2", "typical range 1e-05 .. 0.05 m^3"),
]


@pytest.mark.parametrize("key,value,needle", ATYPICAL, ids=[k for k, _, _ in ATYPICAL])
def test_atypical_values_warn_but_load(key, value, needle):
    with pytest.warns(ParameterRangeWarning, match=re.escape(needle)):
        p = load("thesis", {key: value})
    assert getattr(p, key) > 0


@pytest.mark.parametrize("key,value,needle", ATYPICAL, ids=[k for k, _, _ in ATYPICAL])
def test_cli_warns_on_stderr_and_works(cli, key, value, needle):
    r = cli("params", "show", "thesis", "--set", f"{key}={value}", "--json")
    assert r.exit_code == 0, r.output
    warn = [ln for ln in r.stderr.splitlines() if ln.startswith("warning: ")]
    assert len(warn) == 1 and needle in warn[0] and key in warn[0]


def test_builtin_sets_are_typical():
    from lspump.model.sets import list_sets

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in list_sets():
            assert load(name).atypical() == [], name
