"""The other analyses on a system built from components (issue 17): the thesis's motor circuit
assembled with a non-thesis motor (same physics as Eq. 10 and Eq. 22, the states ``load.p``,
``load.omega`` in place of x3, x8, listed last) gives the thesis's numbers wherever the analysis
is defined for both, and the analyses that are defined only for the thesis's circuits refuse it
with one line.

Independent references: the thesis circuit itself (``p``) for every number; the relation
between the two energy accounts (the load volume's compression is inside the thesis's account
and outside the system's, where the motor is a load); fmpy's own integrator for the FMU."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import lspump
from lspump.efficiency import accounting
from lspump.errors import LspumpError
from lspump.model import equations as model
from lspump.model.system import Circuit, ComponentSpec

#: the system's names of the thesis's states
MAP = {"load.p": "x3", "load.omega": "x8"}
TIGHT = lspump.Solver(rtol=1e-10, atol=1e-10)


def _system(p, load: str = "motor"):
    """``p`` with the thesis's circuit rebuilt from components, its load a non-thesis
    ``motor`` (the test system) or a non-thesis ``pressure`` source ``src``."""
    pump = ComponentSpec("pump", "pump", (), (("C", "C"), ("LS", "L"), ("P", "P"), ("X", "C")), ())
    fcv = ComponentSpec("fcv", "fcv", (), (("a", "P"), ("b", "L")), ())
    if load == "motor":
        values = (("V_L", p.V_L), ("V_m", p.V_m), ("b_m", p.b_m), ("J_m", p.J_m))
        ld = ComponentSpec("motor", "load", (), (("a", "L"),), values)
    else:
        ld = ComponentSpec("pressure", "src", (), (("a", "L"),), (("pressure", 8e6),))
    return dataclasses.replace(p, circuit=Circuit((pump, fcv, ld)))


def _perm(q_names, p_names):
    """Columns of the thesis's state vector in the system's state order."""
    return [p_names.index(MAP.get(n, n)) for n in q_names]


@pytest.fixture(scope="module")
def pq():
    p = lspump.load("thesis")
    return p, _system(p)


# ---------------------------------------------------------------------- energy account
@pytest.fixture(scope="module")
def accounts(pq):
    from lspump.efficiency.accounting import account

    p, q = pq
    return account(lspump.simulate(p, t_end=0.3)), account(lspump.simulate(q, t_end=0.3))


def test_energy_account_of_the_system_is_the_thesis_account(accounts):
    """Same shaft input, same pump losses term by term; the FCV component's loss is the
    thesis's FCV metering; the output (hydraulic power into the load component, p q at its
    port) is the thesis's p~3 q_motor plus the load volume's change of compression energy,
    which the thesis counts inside (oil_load) and the system inside the load; the motor's
    viscous loss is the thesis's load viscous work."""
    a0, a = accounts
    T0, T = a0.totals, a.totals
    rel = 1e-5  # the two trajectories agree to ~1e-7 of each state's scale
    assert T["energy_in"] == pytest.approx(T0["energy_in"], rel=rel)
    assert T["output"] == pytest.approx(T0["output"] + T0["stored_change"]["oil_load"], rel=rel)
    assert T["losses"]["fcv"] == pytest.approx(T0["losses"]["fcv_metering"], rel=rel)
    for k, v in T0["losses"].items():
        if k != "fcv_metering":
            assert T["losses"][k] == pytest.approx(v, rel=rel, abs=1e-6 * T0["energy_in"])
    for k in ("piston_ports", "spool_pilot", "flow_force"):
        assert T["model"][k] == pytest.approx(T0["model"][k], rel=1e-3, abs=1e-6 * T["energy_in"])
    comp = a.to_dict(series=False)["components"]
    load0 = a0.to_dict(series=False)["load"]
    assert comp["load"]["loss_j"] == pytest.approx(load0["viscous_work_j"], rel=rel)
    assert comp["fcv"]["port_in_j"] == pytest.approx(comp["fcv"]["loss_j"], rel=1e-12)
    # the interface: the pump's delivery is the components' port power (tank at 0 Pa)
    assert abs(T["model"]["network"]) < 1e-9 * T["energy_in"]


def test_energy_balance_closes_on_the_system(accounts):
    """Closure of the balance (end-state stored energy against the integrated powers) as
    tight as the thesis's own account, and the pump's power identity to round-off."""
    a0, a = accounts
    print(f"balance error: thesis {a0.balance_error:.3e}, system {a.balance_error:.3e}")
    assert abs(a.balance_error) < 1e-4 and abs(a0.balance_error) < 1e-4
    assert abs(a.balance_error) < 3 * abs(a0.balance_error) + 1e-9
    chk = a.powers["check"]
    assert chk["identity"] < 1e-12, chk
    assert chk["spool_forces"] < 1e-12 and chk["actuator_forces"] < 1e-12
    assert a.summary().count("component fcv") == 2  # its loss and its unbalanced term


# ---------------------------------------------------------------------- FMU
fmpy = pytest.importorskip("fmpy")


def test_fmu_of_the_system_matches_lspump(pq, tmp_path):
    """The FMU's states, nominal values, inputs and parameters are the system's; fmpy's
    simulation over 1 s from rest matches lspump's to 1e-4 of each state's range."""
    from fmpy import read_model_description, simulate_fmu
    from fmpy.validation import validate_fmu

    from lspump.export import fmu as F

    if F.compiler() is None:
        pytest.skip("no C compiler")
    _, q = pq
    res = F.build_fmu(q, tmp_path / "q.fmu")
    assert validate_fmu(str(res.path)) == []
    md = read_model_description(str(res.path))
    names = list(q.system.state_names)
    assert md.numberOfContinuousStates == len(names)
    var = {v.name: v for v in md.modelVariables}
    assert [v.name for v in md.modelVariables if v.causality == "input"] == ["A_o", "omega_p"]
    for i, n in enumerate(names):
        assert var[n].causality == "output"
        assert float(var[n].nominal) == q.system.scale[i]
    assert var["load.J_m"].causality == "parameter" and var["load.J_m"].unit == "kg.m2"
    assert math.isclose(float(var["load.J_m"].start), q.circuit.values()["load.J_m"])
    r = simulate_fmu(
        str(res.path), stop_time=1.0, output=names, relative_tolerance=1e-8, output_interval=1e-4
    )
    sim = lspump.simulate(q, t_end=1.0, solver=TIGHT)
    for i, n in enumerate(names):
        a = np.interp(sim.t, r["time"], r[n])
        assert np.max(np.abs(a - sim.x[:, i])) < 1e-4 * np.ptp(sim.x[:, i]), n


def test_fmu_component_input_is_the_test_bed_load_pressure(tmp_path):
    """A non-thesis pressure source ``src`` (input ``src.p``) in place of the test bed's
    measured load pressure: the FMU takes ``src.p`` as an input and, driven at 8 MPa,
    reproduces lspump's thesis test-bed circuit (table2) driven by p_load = 8 MPa."""
    from fmpy import simulate_fmu

    from lspump.export import fmu as F
    from lspump.model.inputs import Inputs

    if F.compiler() is None:
        pytest.skip("no C compiler")
    t2 = lspump.load("table2")
    r = _system(t2, "pressure")
    assert r.system.used_inputs == ("A_o", "omega_p", "src.p")
    res = F.build_fmu(r, tmp_path / "r.fmu")
    assert [v.name for v in res.by_causality("input")] == ["A_o", "omega_p", "src.p"]
    names = list(r.system.state_names)
    out = simulate_fmu(
        str(res.path),
        stop_time=0.5,
        output=names,
        relative_tolerance=1e-8,
        output_interval=1e-4,
        start_values={"src.p": 6e6},
    )
    ref = lspump.simulate(t2, t_end=0.5, inputs=Inputs.from_params(t2, p_load=6e6), solver=TIGHT)
    assert list(ref.state_names) == names
    for i, n in enumerate(names):
        a = np.interp(ref.t, out["time"], out[n])
        assert np.max(np.abs(a - ref.x[:, i])) < 1e-4 * np.ptp(ref.x[:, i]), n


# ---------------------------------------------------------------------- campaign
def test_campaign_on_the_system_is_the_thesis_campaign():
    """Scenario 2 over K_AG across its Hopf point (K_AG = 11.777 N s/m): eigenvalues,
    operating point, DF verdicts and simulated hunting of the system's rows equal the
    thesis's; the operating-point columns are named by the system's states."""
    from lspump.campaign.evaluate import evaluate_chunk
    from lspump.campaign.spec import parse_spec

    txt = (
        '[campaign]\nparams = "thesis-scenario2"\nsampler = "grid"\n'
        'levels = ["eig", "df", "sim"]\n[sim]\nt_end = 1.0\n[vary]\n'
        "K_AG = { values = [5.0, 20.0] }\n"
    )
    sp = parse_spec(txt)
    sq = dataclasses.replace(sp, base=_system(sp.base))
    a, b = evaluate_chunk(sp, 0).to_pandas(), evaluate_chunk(sq, 0).to_pandas()
    assert [c for c in b.columns if c.startswith("op_")] == [
        f"op_{n}" for n in sq.base.system.state_names
    ]
    assert list(a["stable"]) == list(b["stable"]) == [False, True]
    assert np.allclose(b["max_real"], a["max_real"], rtol=1e-9, atol=1e-9)
    assert np.allclose(b["critical_hz"], a["critical_hz"], rtol=1e-9)
    for n in sq.base.system.state_names:
        assert np.allclose(b[f"op_{n}"], a[f"op_{MAP.get(n, n)}"], rtol=1e-9, atol=1e-15)
    for c in ("df_limit_cycle", "df_actuator_limit_cycle", "df_spool_limit_cycle", "sim_hunts"):
        assert list(a[c]) == list(b[c]), c
    assert np.allclose(b["sim_hz"], a["sim_hz"], rtol=1e-4, equal_nan=True)


# ---------------------------------------------------------------------- reductions
def test_reduced_models_of_the_system_are_the_thesis_reductions(pq):
    """Orders 6, 4, 2: the motor load's pair takes x3, x8's place; the reduced eigenvalues,
    the H-inf error and a reduced simulation equal the thesis's."""
    from lspump.reduce.nonlinear import fast_pairs, singular_perturbation

    p, q = pq
    assert fast_pairs(q)[-1] == ("load.p", "load.omega")
    for order in (6, 4, 2):
        a, b = singular_perturbation(q, order), singular_perturbation(p, order)
        assert {MAP.get(n, n) for n in a.slow} == set(b.slow), order
        ea, eb = np.sort_complex(a.eigenvalues), np.sort_complex(b.eigenvalues)
        assert np.allclose(ea, eb, rtol=1e-10), order
    a, b = singular_perturbation(q, 4), singular_perturbation(p, 4)
    assert a.hinf_error() == pytest.approx(b.hinf_error(), rel=1e-9)
    xa, xb = a._op.state.copy(), b._op.state.copy()
    xa[q.system.index("x6")] *= 0.8
    xb[p.system.index("x6")] *= 0.8
    ra, rb = a.simulate(t_end=0.1, x0=xa), b.simulate(t_end=0.1, x0=xb)
    k = _perm(list(ra.state_names), list(rb.state_names))
    for j, n in enumerate(ra.state_names):
        if n in a.slow:
            assert np.max(np.abs(ra.x[:, j] - rb.x[:, k[j]])) < 1e-9 * np.ptp(rb.x[:, k[j]]), n


def test_linear_reduction_of_the_system_is_the_thesis_one(pq):
    """Balanced truncation of G(s) (the loop broken by loop_transfer on the system):
    the Hankel singular values and the H-inf error are the thesis's."""
    from lspump.reduce.linear import reduce_linear

    p, q = pq
    a, b = reduce_linear(q, 4), reduce_linear(p, 4)
    assert np.allclose(a.hsv, b.hsv, rtol=1e-8)
    assert a.hinf_rel == pytest.approx(b.hinf_rel, rel=1e-6)


def test_routh_hurwitz_of_the_system_is_the_thesis_one(pq):
    """The closed-form order-2 coefficients in K_AG are the thesis's, at three values."""
    import sympy as sp

    from lspump.reduce.routh import routh_hurwitz

    p, q = pq
    ra, rb = routh_hurwitz(q, ["K_AG"], order=2), routh_hurwitz(p, ["K_AG"], order=2)
    assert ra.slow == rb.slow == ("x1", "x6")
    K = sp.Symbol("K_AG", real=True)
    for v in (1.0, 10.0, 30.0):
        ca = [float(sp.N(c.subs(K, v))) for c in ra.coefficients_in_parameters()]
        cb = [float(sp.N(c.subs(K, v))) for c in rb.coefficients_in_parameters()]
        assert np.allclose(ca, cb, rtol=1e-9), (v, ca, cb)


# ---------------------------------------------------------------------- figures
def test_simulation_figures_of_the_system(pq):
    """Figs. 16-20 of the pump's states, and the motor's states in their own figure."""
    from lspump.plotting.simulation import plot_simulation

    _, q = pq
    sim = lspump.simulate(q, t_end=0.05)
    figs = plot_simulation(sim)
    assert {"fig16_pressures", "fig18_pdfcv", "fig19_actuator", "states_load"} <= set(figs)
    ax = figs["states_load"].axes
    assert len(ax) == 2 and "load.omega" in ax[1].get_ylabel()
    assert np.allclose(ax[1].lines[0].get_ydata(), sim.signal("load.omega"))


# ---------------------------------------------------------------------- refusals
def test_refusals_name_the_analysis_and_what_works(pq):
    from lspump.app.design import check_design_set
    from lspump.efficiency.cycle import parse_cycle
    from lspump.reduce.routh import routh_hurwitz
    from lspump.testbed.simulation import settings

    _, q = pq
    with pytest.raises(
        LspumpError, match=r"design page runs on the thesis's motor circuit.*--system"
    ):
        check_design_set(q, "my-system")
    with pytest.raises(LspumpError, match=r"test-bed runs .* system built from components"):
        settings(q, None)
    # J_m is the thesis motor's field; the system's motor has its own load.J_m
    with pytest.raises(LspumpError, match=r"routh: J_m does not enter this system's equations"):
        routh_hurwitz(q, ["J_m"], order=2)
    # a system without the thesis FCV: a flow schedule has no FCV to act on
    r = dataclasses.replace(
        q,
        circuit=Circuit(
            (
                ComponentSpec(
                    "pump", "pump", (), (("C", "C"), ("LS", "L"), ("P", "P"), ("X", "C")), ()
                ),
                ComponentSpec("pressure", "src", (), (("a", "L"),), (("pressure", 8e6),)),
            )
        ),
    )
    cyc = parse_cycle(
        '[cycle]\nname = "c"\nsource = "test"\nduration = 1.0\n[inputs.flow]\nvalue = "20 L/min"\n'
    )
    with pytest.raises(LspumpError, match=r"\[inputs.flow\]: the system has no thesis FCV"):
        cyc.inputs(r)


# ---------------------------------------------------------------------- work cycles
def test_work_cycle_drives_a_component_input():
    """A work cycle schedules a component's input (``[inputs.src.p]``, the pressure source's
    ``src.p``): on the test-bed circuit rebuilt from components it gives the energy account of
    the thesis's test bed driven by the same schedule as ``p_load`` (same input, same output,
    the pressure source being the load in both)."""
    from lspump.efficiency.cycle import parse_cycle
    from lspump.efficiency.run import cycle_efficiency

    t2 = lspump.load("table2")
    r = _system(t2, "pressure")
    txt = (
        '[cycle]\nname = "c"\nsource = "test"\nduration = 0.15\n[inputs.{k}]\n'
        'points = [[0, "60 bar"], [0.05, "60 bar"], [0.1, "90 bar"]]\n'
    )
    c_thesis, c_system = parse_cycle(txt.format(k="p_load")), parse_cycle(txt.format(k="src.p"))
    assert list(c_system.schedules) == ["src.p"] and c_system.input_units == {"src.p": "Pa"}
    a = cycle_efficiency(t2, c_thesis, refine=False)
    b = cycle_efficiency(r, c_system, refine=False)
    assert b.energy_in == pytest.approx(a.energy_in, rel=1e-9)
    assert b.energy_out == pytest.approx(a.energy_out, rel=1e-9)
    assert abs(b.balance_error) < 1e-4
    with pytest.raises(LspumpError, match=r"\[inputs.src.q\]: the system has no input 'src.q'"):
        parse_cycle(txt.format(k="src.q")).inputs(r)
    with pytest.raises(LspumpError, match=r"given in m\^3/s, but src.p is in Pa"):
        parse_cycle(txt.format(k="src.p").replace("bar", "L/min")).inputs(r)


def test_spool_displacement_flow_is_booked_where_it_goes():
    """With an LS line the spool sweeps A_A x5 out of the discharge and into the line: the pump's
    delivery then equals the other components' port power (network term 0 to round-off) and
    the pressure force's work is the two flows' power (spool_pilot 0, no droop), at states
    with the spool moving both ways."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "examples" / "systems"
    p = lspump.load(root / "thesis_ls_line_cylinder.toml")
    assert dict(p.circuit.component("pump").options)["spool_displacement"] is True
    op = lspump.trim(p)
    X = np.tile(op.state, (3, 1))
    X[:, p.system.index("x5")] = [0.01, -0.02, 0.005]
    U = np.tile(model.default_inputs(p), (3, 1))
    r = accounting._system_power_series(p, X, U)
    scale = p.A_A * 0.02 * op.state[p.system.index("x1")]  # the swept flow's power [W]
    assert np.all(np.abs(r["model"]["network"]) <= 1e-9 * scale)
    assert np.all(r["model"]["spool_pilot"] == 0.0)
