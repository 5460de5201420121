"""Operating point against App. B, eigenvalues against Eqs. 30-31 (docs/reconciliations.md R5)."""

import numpy as np
import pytest

from lspump.errors import NoEquilibriumError, ParameterRangeWarning
from lspump.model import sets as P
from lspump.solve import operating_point as O

# App. B table (x_{1o}..x_{8o})
APP_B = {
    "x1": 1.2307e7,
    "x2": 1.1879e6,
    "x3": 1.0086e7,
    "x4": -5.3267e-4,
    "x6": 1.1866e-2,
    "x8": 33.619,
}
# Poles implied by closing Eq. 30 or Eq. 31 in positive feedback (docs/reconciliations.md R5) [rad/s]
THESIS_POLES = [
    complex(-2.91, 20.18),
    complex(-52.76, 50.21),
    complex(-17.19, 876.4),
    complex(-46.28, 5042.8),
]


@pytest.mark.parametrize("name", ["thesis", "appendix-c"])
def test_operating_point_matches_appendix_b(name):
    op = O.trim(P.load(name))
    d = op.as_dict()
    assert op.branch == "upper"
    for k, v in APP_B.items():
        assert d[k] == pytest.approx(v, rel=2e-3), k  # issue: every state within 0.2 %
    assert abs(d["x5"]) < 1e-8 and abs(d["x7"]) < 1e-8  # App. B: ~1e-9, ~1e-8 m/s


def test_y_p_derivation_reproduces_control_pressure():
    p = P.load("thesis")
    assert O.trim(p).as_dict()["x2"] == pytest.approx(1.1879e6, rel=1e-9)
    assert 0.0 < p.y_p < 0.1  # a pre-load of a few cm on a 4.7 kN/m spring


def test_thesis_eigenvalue_frequencies_within_3_percent():
    op = O.trim(P.load("thesis"))
    ev = op.eigenvalues[op.eigenvalues.imag > 0]
    assert op.stable
    for pole in THESIS_POLES:
        k = np.argmin(np.abs(ev.imag - pole.imag))
        assert abs(ev[k].imag - pole.imag) / pole.imag < 0.03, (ev[k], pole)
        assert ev[k].real < 0


def test_slow_pairs_damping_matches_too():
    """The two slow pairs carry no hand adjustment (docs/reconciliations.md R5): damping also agrees."""
    op = O.trim(P.load("thesis"))
    ev = op.eigenvalues[op.eigenvalues.imag > 0]
    for pole in THESIS_POLES[:2]:
        k = np.argmin(np.abs(ev - pole))
        assert abs(ev[k] - pole) / abs(pole) < 0.03


def test_appendix_c_as_printed_is_unstable():
    """With V_L = 0.0002 m^3 as printed the slow pair moves into the right half plane;
    pinned here so the docs' statement stays true (see docs/parameters.md)."""
    op = O.trim(P.load("appendix-c"))
    assert not op.stable
    unstable = op.eigenvalues[op.eigenvalues.real > 0]
    assert unstable.size == 2 and 20 < abs(unstable[0].imag) < 30


def test_scenario3_equilibrium_is_in_the_vented_branch():
    """docs/reconciliations.md R9: x6 ~ 0.0159 m, x1 ~ 8.46 MPa, margin ~ 1.16 MPa, x2 at tank."""
    p = P.load("thesis-scenario3")
    op = O.trim(p)
    d = op.as_dict()
    assert op.branch == "lower"
    assert d["x6"] == pytest.approx(0.0159, rel=5e-3)
    assert d["x1"] == pytest.approx(8.46e6, rel=5e-3)
    assert op.margin_pressure == pytest.approx(1.16e6, rel=5e-3)
    assert abs(d["x2"] - p.P_tank) < 1.0
    assert any("no admissible equilibrium" in n for n in op.notes)
    with pytest.raises(NoEquilibriumError, match="below tank"):
        O.trim(p, branch="upper")


def test_scenario2_is_unstable_near_the_thesis_frequency():
    op = O.trim(P.load("thesis-scenario2"))
    assert op.branch == "upper" and not op.stable
    w = op.eigenvalues[(op.eigenvalues.real > 0) & (op.eigenvalues.imag > 0)].imag
    assert w.size == 1 and 250 < w[0] < 300  # thesis DF: ~278 rad/s (Ch. 6.1)


def test_no_equilibrium_is_reported_not_returned():
    # an FCV so wide the pump cannot hold any margin at full stroke and the spool in range
    with pytest.warns(ParameterRangeWarning, match="A_o"):  # far beyond a typical FCV
        p = P.load("thesis", {"A_o": 1e-2})
    op = O.trim(p)  # the pump rests on its full-stroke stop: that is an admissible point
    assert op.on_stop == "actuator-full-stroke"
    with pytest.warns(ParameterRangeWarning, match="P_tank"):  # 40 bar: atypical, not absurd
        p = P.load("thesis", {"P_tank": 4e6})
    with pytest.raises(NoEquilibriumError):
        O.trim(p, branch="upper")


def test_trim_json_contract():
    doc = O.trim(P.load_set("thesis")).to_dict()
    assert doc["parameter_set"] == "thesis"
    assert {"parameter_set", "branch", "state", "eigenvalues", "stable"} <= set(doc)
    assert set(doc["state"]) == {f"x{i}" for i in range(1, 9)}
    assert all(len(e) == 2 for e in doc["eigenvalues"])


def test_margin_droop_option_reproduces_ch41_numbers():
    """Ch. 4.1: margin 2.9 MPa falling to ~2.6 MPa above 13 MPa. With ls_droop = 0.043 the
    regulated margin at a 20 MPa load is the no-droop margin there less 0.043 * 7e6 (softplus
    ~ max far from the knee); at 8 MPa it is unchanged."""
    p = P.load("table2", {"ls_droop": 0.043})
    lo = O.trim(p, np.array([p.A_o, p.omega_p, 8e6]))
    hi = O.trim(p, np.array([p.A_o, p.omega_p, 20e6]))
    base_lo = O.trim(P.load("table2"), np.array([p.A_o, p.omega_p, 8e6]))
    base_hi = O.trim(P.load("table2"), np.array([p.A_o, p.omega_p, 20e6]))
    assert lo.margin_pressure == pytest.approx(base_lo.margin_pressure, rel=1e-6)
    expected = base_hi.margin_pressure - 0.043 * 7e6
    assert hi.margin_pressure == pytest.approx(expected, rel=2e-3)
    # without droop the regulated margin *rises* with load (the flow force grows with x1 - x2):
    assert base_hi.margin_pressure > base_lo.margin_pressure + 5e4  # 3.09 vs 3.01 MPa
    # so Ch. 4.1's 2.6 MPa at ~20 MPa needs ls_droop ~ 0.07, not 0.3/7 = 0.043
    p7 = P.load("table2", {"ls_droop": 0.07})
    m7 = O.trim(p7, np.array([p.A_o, p.omega_p, 20e6])).margin_pressure
    assert 2.55e6 < m7 < 2.65e6
