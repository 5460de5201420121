"""Operating point against App. B, eigenvalues against Eqs. 30-31 (docs/reconciliations.md R5)."""

import math

import numpy as np
import pytest
from helpers import (
    assert_documented_difference,
    assert_printed,
    central_difference_jacobian,
    half_unit,
)

from lspump.errors import NoEquilibriumError, ParameterRangeWarning
from lspump.model import sets as P
from lspump.solve import operating_point as O

# App. B table (x_{1o}..x_{8o}) as printed (strings: their last digit is the printing precision).
# x2o is not a check: y_p is derived so that x2 = 1.1879e6 (R4); x6o differs (R12).
APP_B = {
    "x1": "1.2307e7",
    "x3": "1.0086e7",
    "x4": "-5.3267e-4",
    "x8": "33.619",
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
    """x1o, x3o, x4o, x8o to App. B's printing precision (half a unit in the last digit);
    x6o differs by -0.124 % (docs/reconciliations.md R12, R4)."""
    op = O.trim(P.load(name))
    d = op.as_dict()
    assert op.branch == "upper"
    for k, printed in APP_B.items():
        assert_printed(d[k], printed, k)
    assert_documented_difference(d["x6"], "1.1866e-2", "-0.124", "R12")
    assert abs(d["x5"]) < 1e-8 and abs(d["x7"]) < 1e-8  # App. B: ~1e-9, ~1e-8 m/s


def _y_p_from_eq21(p, x1, x2, x6):
    """The static actuator force balance (Eq. 21, x7 = 0, no stop force) solved for y_p, with the
    swash torque of Eq. 19 at alpha = atan((y_max - x6) / L): written here, not lspump's."""
    alpha = math.atan((p.y_max - x6) / p.L)
    ts = p.N * p.M_p * p.r**2 * p.omega_p**2 / 2 * alpha - p.C_p * x1
    return (x2 * p.A_control - x1 * p.A_bias - ts / p.L) / p.k_1 - x6


def test_y_p_derivation_against_eq21_at_the_printed_appendix_b_point():
    """R4: y_p is derived so that the regulating equilibrium has App. B's x2o. Independent
    check: Eq. 21 solved for y_p at App. B's printed x1o, x2o, x6o gives the derived y_p within
    what the printed digits allow (their half-units propagated through Eq. 21); at lspump's own
    equilibrium it gives y_p to round-off. (x2 = 1.1879e6 itself is the derivation's input.)"""
    p = P.load("thesis")
    printed = {"x1": "1.2307e7", "x2": "1.1879e6", "x6": "1.1866e-2"}
    x = {k: float(v) for k, v in printed.items()}
    y_closed = _y_p_from_eq21(p, x["x1"], x["x2"], x["x6"])
    bound = 0.0
    for k in x:  # |d y_p / d x_k| * half a unit of x_k's last printed digit
        h = half_unit(printed[k])
        up = dict(x, **{k: x[k] + h})
        bound += abs(_y_p_from_eq21(p, up["x1"], up["x2"], up["x6"]) - y_closed)
    assert abs(p.y_p - y_closed) <= bound, (p.y_p, y_closed, bound)
    assert bound < 2e-5  # 0.06 % of y_p: App. B's digits do pin y_p down
    d = O.trim(p).as_dict()
    assert p.y_p == pytest.approx(_y_p_from_eq21(p, d["x1"], d["x2"], d["x6"]), rel=1e-10)
    assert_printed(p.y_p * 1e3, "31.2", "y_p [mm] (R1)")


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
    """With V_L = 0.0002 m^3 as printed the slow pair moves into the right half plane:
    +6.93 +- 25.57j rad/s (docs/reconciliations.md R5, to its printing precision), and the same
    pair from a central-difference Jacobian of the plain right-hand side (written in the test)."""
    p = P.load("appendix-c")
    op = O.trim(p)
    assert not op.stable
    unstable = op.eigenvalues[(op.eigenvalues.real > 0) & (op.eigenvalues.imag > 0)]
    assert unstable.size == 1
    assert_printed(unstable[0].real, "6.93", "Re (R5)")
    assert_printed(unstable[0].imag, "25.57", "Im (R5)")
    ev_fd = np.linalg.eigvals(central_difference_jacobian(p, op.state))
    # h = 1e-6 of each state's scale: truncation ~h^2, round-off ~eps/h ~1e-10
    assert np.min(np.abs(ev_fd - unstable[0])) < 1e-6 * abs(unstable[0])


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
    """One unstable pair; its frequency is 3.79 % below the thesis's 278 rad/s (Ch. 6.1's DF
    cycle; docs/reconciliations.md R12), with the printed App. B partials 1.56 % below."""
    from lspump.solve.linearization import appendix_b_jacobian

    op = O.trim(P.load("thesis-scenario2"))
    assert op.branch == "upper" and not op.stable
    w = op.eigenvalues[(op.eigenvalues.real > 0) & (op.eigenvalues.imag > 0)].imag
    assert w.size == 1
    assert_documented_difference(w[0], "278", "-3.79", "R12")
    eb = np.linalg.eigvals(appendix_b_jacobian(op.params, op))
    wb = eb[(eb.real > 0) & (eb.imag > 0)].imag
    assert wb.size == 1
    assert_documented_difference(wb[0], "278", "-1.56", "R12")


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
    assert_printed(m7 / 1e6, "2.6", "Ch. 4.1's margin [MPa], to its printing precision")
