"""The Parameters dataclass: derived quantities, overrides, validation, records."""

import math

import pytest

from lspump.errors import LspumpError
from lspump.model import sets as P


def test_x_null_matches_appendix_b():
    # App. B prints x_null = -5.6944e-4 m (docs/reconciliations.md R2): margin*A_A/k_spool - x_p
    p = P.load("appendix-c")
    assert p.x_null == pytest.approx(-5.6944e-4, abs=5e-9)


def test_derived_areas_and_torque_coefficients():
    p = P.load("thesis")
    assert p.A_A == pytest.approx(math.pi * 0.007**2 / 4)
    assert p.A_bias == pytest.approx(math.pi * 0.01398**2 / 4)  # multiplies x1 (reconciliation R1)
    assert p.A_control == pytest.approx(math.pi * 0.02965**2 / 4)
    assert p.C_i == pytest.approx(9 * 0.1605 * 0.0469**2 * 188.49**2 / 2)  # Eq. 18
    assert p.C_p == pytest.approx(9 * 4.15e-4 * 0.0469 * 0.3491 / (2 * math.pi))  # Eq. 19


def test_overrides_with_units():
    p = P.load("thesis", {"margin": "21bar", "omega_p": "1500rpm", "V_L": "2 L", "theta": "69deg"})
    assert p.margin == pytest.approx(2.1e6)
    assert p.omega_p == pytest.approx(1500 * 2 * math.pi / 60)
    assert p.V_L == pytest.approx(0.002)
    assert p.theta == pytest.approx(math.radians(69))


def test_unknown_key_suggests_closest():
    with pytest.raises(LspumpError, match=r"unknown parameter 'V_l'.*V_L"):
        P.load("thesis", {"V_l": 0.002})
    with pytest.raises(LspumpError, match="k_spool"):
        P.load("thesis").replace(k_spoool=1.0)


@pytest.mark.parametrize(
    "key",
    [
        "m_spool",
        "m_1",
        "m_2",
        "V_pd",
        "V_c",
        "V_L",
        "d",
        "d_bias",
        "A_p",
        "beta",
        "rho",
        "y_max",
        "J_m",
    ],
)
@pytest.mark.parametrize("bad", [0.0, -1.0])
def test_nonpositive_rejected(key, bad):
    with pytest.raises(LspumpError, match=f"parameter {key} .*must be > 0"):
        P.load("thesis", {key: bad})


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_nonfinite_rejected(bad):
    with pytest.raises(LspumpError, match="parameter beta"):
        P.load("thesis", {"beta": bad})


def test_unparsable_and_wrong_units():
    with pytest.raises(LspumpError, match="unknown unit 'barr'"):
        P.load("thesis", {"margin": "21barr"})
    with pytest.raises(LspumpError, match="cannot parse"):
        P.load("thesis", {"margin": "twenty bar"})
    with pytest.raises(LspumpError, match="is a Pa unit"):
        P.load("thesis", {"V_L": "2bar"})


def test_records_contract():
    recs = P.load("thesis").to_records()
    assert all(set(r) == {"key", "value", "unit", "symbol", "description"} for r in recs)
    byk = {r["key"]: r for r in recs}
    assert byk["k_spool"]["symbol"] == "k_spool" and byk["beta"]["unit"] == "Pa"


def test_negative_leakage_area_and_fcv_area_rejected():
    with pytest.raises(LspumpError, match="K_SVA .*must be >= 0"):
        P.load("thesis", {"K_SVA": -1e-6})
    with pytest.raises(LspumpError, match="A_o .*must be >= 0"):
        P.load("thesis", {"A_o": -1e-6})
