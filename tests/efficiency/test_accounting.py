"""Power and energy accounting: closed forms at steady state, the power identity at random
states (every term of the model accounted for), non-negative losses, the energy balance of
runs with stops, the pressure floor and the optional pump leakage."""

import math

import numpy as np
import pytest

import lspump
from lspump.efficiency.accounting import (
    LOSS_TERMS,
    account,
    breakdown_series,
    integrate,
    power_series,
)
from lspump.errors import LspumpError, LspumpTypeError
from lspump.model import equations as model

#: every optional model extension switched on (pump leakage, transient flow forces, laminar-
#: turbulent orifice transition, closed-centre overlap)
ALL_OPTIONS = {
    "leak_discharge": 2e-12,
    "leak_control": 1e-12,
    "damping_length_supply": 0.01,
    "damping_length_tank": 0.01,
    "Re_critical": 2000.0,
    "spool_overlap": 2e-5,
}


def _orifice(p, dp):
    return math.sqrt(2 / p.rho) * dp / (dp * dp + p.dp_laminar**2) ** 0.25


def _at(p, x, u):
    P = power_series(p, np.atleast_2d(x), np.atleast_2d(u))
    pick = {k: (float(v[0]) if np.ndim(v) else v) for k, v in P["input"].items()}
    return P, pick


@pytest.mark.parametrize("name", ["thesis", "table2"])
def test_steady_state_closed_forms(name):
    """At an equilibrium the stored energy is constant and input = output + losses exactly:
    the pump delivers the FCV flow q (Eq. 5 = Eq. 6), the control supply is the K_SVA leakage
    q_k (Eq. 8 with x7 = 0), so P_in = x1 (q + q_k), P_out = x3 q, losses (x1 - x3) q (FCV),
    (x1 - x2) q_k (supply edge), x2 q_k (K_SVA); for the motor x8 = x3 V_m / b_m (Eq. 22)."""
    p = lspump.load(name)
    u = np.array([p.A_o, p.omega_p, 12e6 if name == "table2" else 0.0])
    op = lspump.trim(p, u)
    x = op.state
    x1, x2 = x[0], x[1]
    x3 = x[2] if name == "thesis" else u[2]
    q = p.A_o * p.C_d * _orifice(p, x1 - x3)
    qk = p.C_d * p.K_SVA * _orifice(p, x2 - p.P_tank)
    P, inp = _at(p, x, u)
    L = {k: float(v[0]) for k, v in P["losses"].items()}
    assert inp["displacement"] == pytest.approx(x1 * q, rel=1e-9)
    assert inp["control_supply"] == pytest.approx(x1 * qk, rel=1e-9)
    assert abs(inp["swivel"]) < 1e-12
    assert float(P["output"][0]) == pytest.approx(x3 * q, rel=1e-9)
    assert L["fcv_metering"] == pytest.approx((x1 - x3) * q, rel=1e-9)
    assert L["pdfcv_supply_edge"] == pytest.approx((x1 - x2) * qk, rel=1e-9)
    assert L["ksva_leakage"] == pytest.approx(x2 * qk, rel=1e-9)
    others = [
        v for k, v in L.items() if k not in ("fcv_metering", "pdfcv_supply_edge", "ksva_leakage")
    ]
    assert max(map(abs, others)) < 1e-9
    p_in = sum(inp.values())
    assert p_in == pytest.approx(float(P["output"][0]) + sum(L.values()), rel=1e-12)
    if name == "thesis":
        assert x[7] == pytest.approx(x3 * p.V_m / p.b_m, rel=1e-9)
        assert float(P["output"][0]) == pytest.approx(x3**2 * p.V_m**2 / p.b_m, rel=1e-9)
    # a run from the equilibrium: energies are these powers times the duration
    sim = lspump.simulate(
        p,
        t_end=0.2,
        x0=x,
        inputs=lspump.Inputs.from_params(p, p_load=u[2]),
        dt_save=1e-3,
        solver=lspump.Solver(rtol=1e-10, atol=1e-10),
    )
    acc = account(sim)
    assert acc.energy_in == pytest.approx(0.2 * x1 * (q + qk), rel=1e-7)
    assert acc.efficiency == pytest.approx(x3 * q / (x1 * (q + qk)), rel=1e-7)
    assert abs(acc.balance_error) < 1e-9
    assert acc.volumetric_efficiency == pytest.approx(q / (q + qk), rel=1e-7)


def _random_states(p, n, rng):
    """States over the whole physical range, both PDFCV branches, both stops penetrated,
    pressures in the floor band below tank, inputs varied."""
    c = dict(zip(model.CONSTANT_NAMES, model.constants(p)))
    x1 = rng.uniform(-p.p_floor_band, 25e6, n)
    x2 = rng.uniform(-p.p_floor_band, 1.0, n) * np.maximum(x1, 1e5)
    x3 = rng.uniform(-p.p_floor_band, 1.0, n) * np.maximum(x1, 1e5)
    x4 = rng.uniform(c["x4_min"] - 3e-5, c["x4_max"] + 3e-5, n)
    x5 = rng.normal(0, 0.05, n)
    x6 = rng.uniform(-3e-5, p.y_max + 3e-5, n)
    x7 = rng.normal(0, 0.1, n)
    x8 = rng.uniform(0, 60, n)
    cols = [x1, x2, x3, x4, x5, x6, x7, x8] if p.load_model == "motor" else [x1, x2, x4, x5, x6, x7]
    U = np.column_stack(
        [rng.uniform(0, 6e-5, n), rng.uniform(50, 250, n), rng.uniform(-5e3, 20e6, n)]
    )
    return np.column_stack(cols), U


@pytest.mark.parametrize(
    "name,over",
    [
        ("thesis", {}),
        ("table2", {}),
        ("thesis-scenario2", {}),
        ("appendix-c", {}),
        (
            "thesis",
            {"leak_discharge": 2e-12, "leak_control": 1e-12, "ls_droop": 0.07, "P_tank": 3e5},
        ),
        ("thesis", ALL_OPTIONS),
        ("table2", ALL_OPTIONS),
    ],
)
def test_power_identity_at_random_states(name, over):
    """dE_stored/dt from the model's right-hand side equals P_in - P_out - losses - model
    terms at every state (rounding only): no flow or force of the model is left out; the
    itemised flows and forces rebuild each equation; every loss is >= 0."""
    p = lspump.load(name, over)
    X, U = _random_states(p, 4000, np.random.default_rng(11))
    P = power_series(p, X, U)
    assert P["check"]["identity"] < 1e-10  # rounding of sums of ~1e5 W terms
    for k, v in P["check"].items():
        assert v < 1e-10, (k, v)
    scale = np.max(np.abs(sum(P["input"].values())))
    for k in LOSS_TERMS:
        assert np.min(P["losses"][k]) >= -1e-12 * scale, k
    # the branches, the stops and the floor really were exercised
    assert np.any(P["losses"]["spool_stops"] > 0) and np.any(P["losses"]["actuator_stops"] > 0)
    assert np.any(P["losses"]["pdfcv_tank_edge"] > 0) and np.any(
        P["losses"]["pdfcv_supply_edge"] > 0
    )
    assert np.any(P["model"]["pressure_floor"] != 0)
    if over.get("leak_discharge"):
        p1 = X[:, 0] - p.P_tank
        assert np.allclose(P["losses"]["pump_leakage_discharge"], 2e-12 * p1**2, rtol=1e-12)
        assert np.allclose(
            P["losses"]["pump_leakage_control"], 1e-12 * (X[:, 1] - p.P_tank) ** 2, rtol=1e-12
        )


def test_vectorised_breakdown_is_flow_breakdown():
    p = lspump.load("thesis", {"leak_discharge": 1e-12})
    X, U = _random_states(p, 50, np.random.default_rng(3))
    b = breakdown_series(p, X, U)
    for i in (0, 17, 49):
        ref = model.flow_breakdown(p, X[i], U[i])
        for k, v in ref.items():
            assert b[k][i] == pytest.approx(v, rel=1e-12, abs=1e-300), k


def test_displacement_energy_is_torque_times_speed():
    """The shaft term against the ideal pump torque T = V_d (alpha/alpha_max) x1 computed here
    from the states (Eqs. 5, 7), integrated by two quadratures."""
    p = lspump.load("thesis")
    u = lspump.Inputs.from_params(
        p, A_o=[(0, 3.75e-5), (0.3, 3.75e-5), (0.31, 2e-5)], omega_p=[(0, 188.49), (0.5, 150.0)]
    )
    sim = lspump.simulate(p, t_end=1.0, x0=lspump.trim(p).state, inputs=u, dt_save=1e-4)
    acc = account(sim, refine=False)  # on the output grid, as the independent quadratures
    alpha = np.arctan((p.y_max - sim.x[:, 5]) / p.L)
    torque = p.V_d * alpha / p.alpha_max * (sim.x[:, 0] - p.P_tank)
    power = torque * sim.u[:, 1]
    e_trap, e_simp = integrate(sim.t, power), integrate(sim.t, power, "simpson")
    assert acc.totals["input"]["displacement"] == pytest.approx(e_trap, rel=1e-12)
    assert e_trap == pytest.approx(e_simp, rel=1e-6)
    q = acc.quadrature_check()
    assert q["relative_difference"] < 1e-6


@pytest.mark.parametrize("name", ["thesis", "thesis-scenario3"])
def test_balance_from_rest_with_stops_and_floor(name):
    """Start-up from rest (Ch. 4.1): the actuator starts on its full-stroke stop, pressures
    at tank, and in scenario 3 the actuator strikes its zero-stroke stop at 0.136 s (a ~70 us
    penalty contact, shorter than the 20 us output step resolves well). On the output grid
    alone that step carries the residual (first order in the step); re-integrating the
    flagged steps on a 100x finer grid closes the balance."""
    p = lspump.load(name)
    sim = lspump.simulate(p, t_end=0.5, dt_save=2e-5, solver=lspump.Solver(rtol=1e-9, atol=1e-9))
    coarse = account(sim, refine=False).to_dict()
    acc = account(sim)
    d = acc.to_dict()
    assert coarse["refined_steps"] == 0 and d["refined_steps"] > 0
    assert abs(d["balance_error"]) < 1e-6, d["balance_error"]
    assert abs(coarse["balance_error"]) < 2e-4
    assert abs(d["balance_error"]) < 0.05 * abs(coarse["balance_error"])
    assert d["stored_change_j"]["oil_discharge"] > 0  # pressurising V_pd
    assert d["losses_j"]["actuator_stops"] >= 0 and d["losses_j"]["spool_stops"] >= 0
    # the residual is all quadrature: the integral of dE/dt (from the model's right-hand side)
    # less the change of stored energy between the end states is the same number
    rate_integral = integrate(sim.t, acc.powers["stored_rate"])
    assert rate_integral - sum(coarse["stored_change_j"].values()) == pytest.approx(
        coarse["balance_residual_j"], abs=1e-9 * d["energy_in_j"]
    )
    if name == "thesis-scenario3":
        w = coarse["balance_worst_step"]
        assert w["t_s"] == pytest.approx(0.1358, abs=2e-4)
        assert abs(w["residual_j"]) > 0.5 * abs(coarse["balance_residual_j"])
        assert sim.x[np.searchsorted(sim.t, w["t_s"]), 5] > p.y_max - 1e-4
        # the impact's dissipation, converged by the refinement: against a run saved 4x finer
        fine = account(
            lspump.simulate(p, t_end=0.5, dt_save=5e-6, solver=lspump.Solver(rtol=1e-9, atol=1e-9))
        )
        assert d["losses_j"]["actuator_stops"] == pytest.approx(
            fine.totals["losses"]["actuator_stops"], rel=0.02
        )
        assert (
            abs(coarse["losses_j"]["actuator_stops"] - d["losses_j"]["actuator_stops"])
            > 0.05 * d["losses_j"]["actuator_stops"]
        )


def test_pump_leakage_lowers_both_efficiencies():
    """The optional leakage paths: their loss equals conductance x pressure² integrated, and
    the overall and volumetric efficiencies drop."""
    base = lspump.load("thesis")
    leaky = lspump.load("thesis", {"leak_discharge": 2e-12, "leak_control": 2e-12})
    res = {}
    for key, p in (("base", base), ("leaky", leaky)):
        op = lspump.trim(p)
        sim = lspump.simulate(p, t_end=0.3, x0=op.state, dt_save=1e-4)
        res[key] = account(sim)
        res[key + "_x"] = op.state
    a, b = res["base"], res["leaky"]
    x = res["leaky_x"]
    assert b.totals["losses"]["pump_leakage_discharge"] == pytest.approx(
        0.3 * 2e-12 * x[0] ** 2, rel=1e-6
    )
    assert b.totals["losses"]["pump_leakage_control"] == pytest.approx(
        0.3 * 2e-12 * x[1] ** 2, rel=1e-6
    )
    assert b.efficiency < a.efficiency and b.volumetric_efficiency < a.volumetric_efficiency
    assert abs(b.balance_error) < 1e-8


def test_phases_add_up_to_the_run():
    p = lspump.load("thesis")
    u = lspump.Inputs.from_params(p, A_o=[(0, 3.75e-5), (0.2, 3.75e-5), (0.4, 2.5e-5)])
    sim = lspump.simulate(p, t_end=0.6, x0=lspump.trim(p).state, inputs=u, dt_save=1e-4)
    acc = account(sim, phases=[("a", 0, 0.25), ("b", 0.25, 0.6)])
    rows = acc.phase_table()
    assert sum(r["energy_in_j"] for r in rows) == pytest.approx(acc.energy_in, rel=1e-12)
    assert sum(r["energy_out_j"] for r in rows) == pytest.approx(acc.energy_out, rel=1e-12)
    with pytest.raises(LspumpError, match="not inside the run"):
        account(sim, phases=[("c", 0.5, 0.9)])
    with pytest.raises(LspumpTypeError):
        account(sim, phases=["ab"])
    with pytest.raises(LspumpTypeError):
        account(p)


def test_balance_with_every_model_option_on():
    """A step of the FCV area with every optional extension on: the leakage losses and the
    transient flow-force work appear, and the balance still closes."""
    p = lspump.load("thesis", ALL_OPTIONS)
    op = lspump.trim(p)
    u = lspump.Inputs.from_params(p, A_o=[(0, p.A_o), (0.2, p.A_o), (0.21, 2e-5)])
    sim = lspump.simulate(
        p,
        t_end=1.0,
        x0=op.state,
        inputs=u,
        dt_save=5e-5,
        solver=lspump.Solver(rtol=1e-9, atol=1e-9),
    )
    acc = account(sim)
    d = acc.to_dict()
    assert abs(d["balance_error"]) < 1e-6, d["balance_error"]
    assert d["losses_j"]["pump_leakage_discharge"] > 0 and d["losses_j"]["pump_leakage_control"] > 0
    assert d["model_terms_j"]["transient_flow_force"] != 0
    assert max(d["consistency"].values()) < 1e-10
