"""The two shipped work cycles: the energy balance closes (residual computed from the end
states and the integrated powers), independent quadratures agree, the efficiencies follow from
their definitions with volumes integrated here; the numbers docs/future-work.md (dynamic
efficiency) quotes are regression values (tests/regression_values.py), not references."""

import math
from pathlib import Path

import numpy as np
import pytest
from regression_values import assert_regression

import lspump
from lspump.efficiency import cycle_efficiency, load_cycle
from lspump.efficiency.accounting import integrate

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "cycles"
FILES = {
    "excavator": EXAMPLES / "excavator_dig_lift_swing_dump.toml",
    "duty": EXAMPLES / "duty_step_ramp.toml",
}


@pytest.fixture(scope="module")
def runs():
    return {k: cycle_efficiency(None, f) for k, f in FILES.items()}


@pytest.mark.parametrize("key", sorted(FILES))
def test_energy_balance_closes(runs, key):
    r = runs[key]
    d = r.to_dict()
    T = r.totals
    # the residual, recomputed here from the parts
    resid = (
        d["energy_in_j"]
        - d["energy_out_j"]
        - sum(d["losses_j"].values())
        - sum(d["model_terms_j"].values())
        - sum(d["stored_change_j"].values())
    )
    assert resid == pytest.approx(d["balance_residual_j"], abs=1e-9 * d["energy_in_j"])
    assert abs(resid) / d["energy_in_j"] < 1e-3  # the requirement
    assert abs(d["balance_error"]) < 1e-5  # what it is: 3e-10 and 1.3e-6
    # stored energy from the end states, against the states themselves
    p, sim = r.params, r.sim
    x0, x1 = sim.x[0], sim.x[-1]
    oil = lambda x, i, V: V * (x[i] - p.P_tank) ** 2 / (2 * p.beta)  # noqa: E731
    assert T["stored_change"]["oil_discharge"] == pytest.approx(
        oil(x1, 0, p.V_pd) - oil(x0, 0, p.V_pd), abs=1e-9 * d["energy_in_j"]
    )
    # the model terms are small: without them the balance would be off by this much
    assert abs(sum(d["model_terms_j"].values())) / d["energy_in_j"] < 5e-4
    assert all(v >= -1e-9 * d["energy_in_j"] for v in d["losses_j"].values())
    assert d["consistency"]["identity"] < 1e-10


@pytest.mark.parametrize("key", sorted(FILES))
def test_independent_quadratures(runs, key):
    """The output energy from the states by the orifice law (Eq. 6) and Simpson's rule, the
    shaft energy from the ideal torque; both against the accounting's trapezoidal totals."""
    r = runs[key]
    p, sim = r.params, r.sim
    x1 = sim.x[:, 0]
    p_load = sim.x[:, 2] if p.load_model == "motor" else sim.u[:, 2]
    dp = x1 - p_load
    q = sim.u[:, 0] * p.C_d * math.sqrt(2 / p.rho) * dp / (dp * dp + p.dp_laminar**2) ** 0.25
    if p.load_model == "motor":
        out = (p_load - p.P_tank) * p.V_m * sim.x[:, 7]
    else:
        out = (p_load - p.P_tank) * q
    assert integrate(sim.t, out, "simpson") == pytest.approx(r.energy_out, rel=1e-6)
    x6 = sim.x[:, 4 if p.load_model == "testbed" else 5]
    shaft = p.V_d * np.arctan((p.y_max - x6) / p.L) / p.alpha_max * (x1 - p.P_tank) * sim.u[:, 1]
    assert integrate(sim.t, shaft, "simpson") == pytest.approx(
        r.totals["input"]["displacement"], rel=1e-6
    )
    fcv = integrate(sim.t, dp * q, "simpson")
    assert fcv == pytest.approx(r.totals["losses"]["fcv_metering"], rel=1e-6)
    assert r.quadrature_check()["relative_difference"] < 1e-6


@pytest.mark.parametrize("key", sorted(FILES))
def test_efficiencies_from_their_definitions_and_the_regression_values(runs, key):
    """Overall E_out / E_in; volumetric V_delivered / (V_displaced + V_control supply) with the
    delivered and displaced volumes integrated here (Simpson) from the states (Eqs. 5-7; into
    the motor V_m x8, or through the load valve by Eq. 6). Then the regression values."""
    r = runs[key]
    p, sim = r.params, r.sim
    assert r.efficiency == pytest.approx(r.energy_out / r.energy_in, rel=1e-12)
    x1 = sim.x[:, 0]
    x6 = sim.x[:, 4 if p.load_model == "testbed" else 5]
    q_disp = p.V_d * np.arctan((p.y_max - x6) / p.L) / p.alpha_max * sim.u[:, 1]
    if p.load_model == "motor":
        q_del = p.V_m * sim.x[:, 7]
    else:
        dp = x1 - sim.u[:, 2]
        q_del = (
            sim.u[:, 0] * p.C_d * math.sqrt(2 / p.rho) * dp / (dp * dp + p.dp_laminar**2) ** 0.25
        )
    v_disp, v_del = integrate(sim.t, q_disp, "simpson"), integrate(sim.t, q_del, "simpson")
    # the PDFCV supply edge's flow, from the accounting's series (no closed form in the states)
    v_supply = integrate(sim.t, r.powers["flows"]["q_meter_supply"], "simpson")
    assert 0 < v_supply < 0.1 * v_disp
    assert r.volumetric_efficiency == pytest.approx(v_del / (v_disp + v_supply), rel=1e-6)
    for name, value in (
        ("energy_in_j", r.energy_in),
        ("energy_out_j", r.energy_out),
        ("efficiency", r.efficiency),
        ("volumetric_efficiency", r.volumetric_efficiency),
    ):
        assert_regression(value, f"cycle_{key}_{name}")
    rows = r.phase_table()
    assert [row["name"] for row in rows] == [ph.name for ph in load_cycle(FILES[key]).phases]
    assert sum(row["energy_in_j"] for row in rows) == pytest.approx(r.energy_in, rel=1e-12)
    # the FCV's margin loss dominates, the control path (supply edge + K_SVA) is next
    L = r.totals["losses"]
    assert L["fcv_metering"] > L["pdfcv_supply_edge"] > L["ksva_leakage"] > 0


def test_excavator_phase_efficiency_follows_the_margin(runs):
    """With the LS margin fixed, a phase's efficiency is about p_load / (p_load + margin),
    less the control flow: highest when lifting, lowest at stand-by."""
    r = runs["excavator"]
    eff = {row["name"]: row["efficiency"] for row in r.phase_table()}
    assert eff["lift-swing"] == max(eff.values()) and eff["stand-by"] == min(eff.values())
    m = r.params.margin
    for name, p_mean in (("lift-swing", 15e6), ("dump", 6e6)):
        assert eff[name] < p_mean / (p_mean + m) + 0.01


def test_cycle_against_solver_settings():
    """The default integrator settings (rtol 1e-8) against rtol 1e-10: the efficiency is
    converged to 1e-7."""
    c = load_cycle(FILES["duty"])
    a = cycle_efficiency("thesis", c)
    b = cycle_efficiency("thesis", c, solver=lspump.Solver(rtol=1e-10, atol=1e-10))
    assert a.efficiency == pytest.approx(b.efficiency, abs=1e-7)
    assert abs(b.balance_error) < 1e-5
