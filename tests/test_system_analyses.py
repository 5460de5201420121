"""The core analyses on a system of components (issue 17, item 1: analyses ask the system).

The independent check of most tests: the thesis's motor circuit assembled another way, with a
non-thesis motor (states ``load.p``, ``load.omega`` at the end instead of the thesis's x3, x8
in Eq. 1 order), is the same physics; every analysis must give the thesis circuit's numbers
with the states permuted. The LS line is checked against its closed form (no bleed: the line
passes no flow at rest, the equilibrium is the thesis's, docs/components.md (C6)), against a
finite-difference Jacobian, and its Hopf points against the trim's eigenvalues; a cylinder
(a drift state) against its static force and flow balance (Merritt 1967 Sec. 5.2, (Y3)-(Y5)).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import lspump
from lspump.errors import LspumpError
from lspump.model import equations as model
from lspump.model.system import Circuit, ComponentSpec

#: the thesis's state -> the same state of the circuit with a non-thesis motor named "load"
RENAME = {"x3": "load.p", "x8": "load.omega"}

PUMP = ComponentSpec("pump", "pump", (), (("C", "C"), ("LS", "L"), ("P", "P"), ("X", "C")), ())
FCV = ComponentSpec("fcv", "fcv", (), (("a", "P"), ("b", "L")), ())


def motor_system(p):
    """``p`` with the thesis's motor circuit rebuilt from a non-thesis motor component."""
    mot = ComponentSpec(
        "motor",
        "load",
        (),
        (("a", "L"),),
        (("V_L", p.V_L), ("V_m", p.V_m), ("b_m", p.b_m), ("J_m", p.J_m)),
    )
    return dataclasses.replace(p, circuit=Circuit((PUMP, FCV, mot)))


def perm(q, names):
    """Positions in ``q``'s state vector of the thesis's states ``names``."""
    return [q.system.index(RENAME.get(n, n)) for n in names]


@pytest.fixture(scope="module", params=["thesis", "thesis-scenario2", "thesis-scenario3"])
def pair(request):
    p = lspump.load(request.param)
    q = motor_system(p)
    return p, q, lspump.trim(p), lspump.trim(q)


def test_layout_differs():
    q = motor_system(lspump.load("thesis"))
    assert q.system.state_names == ("x1", "x2", "x4", "x5", "x6", "x7", "load.p", "load.omega")
    assert not q.system.is_thesis


def test_trim_and_eigenvalues(pair):
    p, q, a, b = pair
    i = perm(q, a.names)
    np.testing.assert_allclose(b.state[i], a.state, rtol=1e-9, atol=1e-12)
    assert b.branch == a.branch and b.stable == a.stable
    np.testing.assert_allclose(b.eigenvalues, a.eigenvalues, rtol=1e-9, atol=1e-9)
    # margin from the output (x1 less the pump's LS-port pressure), not from x3
    assert b.margin_pressure == pytest.approx(a.margin_pressure, rel=1e-9)
    assert b.as_dict()["load.omega"] == pytest.approx(a.as_dict()["x8"], rel=1e-9)


def test_linearization(pair):
    p, q, a, b = pair
    la, lb = lspump.linearize(p, a), lspump.linearize(q, b)
    i = perm(q, la.state_names)
    n = len(i)
    rows = i + [n, n + 1]
    assert lb.input_names == ("A_o", "omega_p")
    np.testing.assert_allclose(lb.A[np.ix_(i, i)], la.A, rtol=1e-9, atol=1e-9 * np.abs(la.A).max())
    np.testing.assert_allclose(lb.B[i], la.B, rtol=1e-9, atol=1e-9 * np.abs(la.B).max())
    # the output rows come from CasADi derivatives of the outputs, the thesis's from Eq. 7 by
    # hand: dα/dx6 and the margin row x1 - x3
    np.testing.assert_allclose(lb.C[np.ix_(rows, i)], la.C, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(lb.D[rows], la.D, atol=1e-15)


@pytest.mark.parametrize("case", ["actuator", "spool"])
def test_loop_transfer_and_df(pair, case):
    p, q, a, b = pair
    Ga, Gb = lspump.loop_transfer(a, case), lspump.loop_transfer(b, case)
    w = np.geomspace(1.0, 3e4, 9)
    ga, gb = Ga.freqresp(w), Gb.freqresp(w)
    # scenario 3's spool loop is (numerically) zero: compare at its round-off level
    np.testing.assert_allclose(gb, ga, rtol=1e-8, atol=1e-8 * np.abs(ga).max() + 1e-20)
    assert Gb.routed == Ga.routed
    try:
        sa = lspump.saturation_for(Ga)
    except LspumpError:
        with pytest.raises(LspumpError):
            lspump.saturation_for(Gb)
        return
    da, db = lspump.analyze(Ga, sa), lspump.analyze(Gb, lspump.saturation_for(Gb))
    assert len(da.intersections) == len(db.intersections)
    for x, y in zip(da.intersections, db.intersections):
        assert y.frequency_hz == pytest.approx(x.frequency_hz, rel=1e-8)
        assert y.amplitude == pytest.approx(x.amplitude, rel=1e-8)
        assert y.stable == x.stable


def test_simulation_end_state():
    p = lspump.load("thesis-scenario2")
    q = motor_system(p)
    solver = lspump.Solver(rtol=1e-9, atol=1e-9)
    ra = lspump.simulate(p, t_end=0.25, solver=solver)
    rb = lspump.simulate(q, t_end=0.25, solver=solver)
    i = perm(q, ra.state_names)
    S = model.state_scale(p)
    # two integrations of the same ODE in another state order: equal to the tolerance
    # (scaled states, 1e-9) amplified over a hunting run; far below the states' size
    np.testing.assert_allclose(rb.x[-1, i] / S, ra.x[-1] / S, rtol=1e-5, atol=1e-5)
    assert rb.input_names == ("A_o", "omega_p", "p_load")
    frame = rb.to_frame()
    assert "load.p [Pa]" in frame.columns and "load.omega [rad/s]" in frame.columns
    np.testing.assert_allclose(
        rb.signal("margin_pressure"), ra.signal("margin_pressure"), rtol=1e-4, atol=1e-3 * p.margin
    )


def test_periodic_orbit():
    p = lspump.load("thesis-scenario2")
    q = motor_system(p)
    oa, ob = lspump.find_orbit(p), lspump.find_orbit(q)
    assert ob.period == pytest.approx(oa.period, rel=1e-7)
    ma = np.sort_complex(oa.multipliers)
    mb = np.sort_complex(ob.multipliers)
    np.testing.assert_allclose(mb, ma, atol=1e-6)
    assert ob.stable == oa.stable
    for k, v in oa.contact_fraction.items():  # the same contact regions, by name
        assert ob.contact_fraction[k] == pytest.approx(v, abs=1e-6)


def test_hopf_in_K_AG():
    p = lspump.load("thesis-scenario2")
    q = motor_system(p)
    ha = lspump.continuation(p, "K_AG", 8.0, 14.0, cycles=False).hopf_points
    hb = lspump.continuation(q, "K_AG", 8.0, 14.0, cycles=False).hopf_points
    assert len(ha) == len(hb) == 1
    assert hb[0].value == pytest.approx(ha[0].value, rel=1e-8)
    assert hb[0].value == pytest.approx(11.777, abs=1e-3)  # the thesis circuit's (README)


def test_sensitivity():
    p = lspump.load("thesis")
    q = motor_system(p)
    a = lspump.eigen_sensitivity(p, keys=["K_AG", "margin", "J_m"])
    b = lspump.eigen_sensitivity(q, keys=["K_AG", "margin", "load.J_m"])
    # J_m of the thesis's motor is load.J_m of the component motor; the unused thesis J_m of
    # the system moves nothing
    np.testing.assert_allclose(b.d_eig[b.critical], a.d_eig[a.critical], rtol=1e-8)
    z = lspump.eigen_sensitivity(q, keys=["J_m"])
    assert np.all(z.d_eig == 0)
    row = {r["key"]: r for r in b.ranking()}
    assert row["load.J_m"]["unit"] == "kg m^2"


def test_component_key_errors():
    q = motor_system(lspump.load("thesis"))
    with pytest.raises(LspumpError, match="no component 'nozzle'"):
        lspump.continuation(q, "nozzle.volume", 1.0, 2.0, cycles=False)
    with pytest.raises(LspumpError, match="has no parameter 'mass'"):
        lspump.eigen_sensitivity(q, keys=["load.mass"])
    with pytest.raises(LspumpError, match="3 finite numbers"):
        lspump.trim(q, u=[1e-5, 200.0])


# ---------------------------------------------------------------------- the LS line
def _ls_system(p, volume=2e-6, nozzle=1e-3, bleed=0.0):
    pytest.importorskip("lspump.model.components.lines")
    from lspump.model.components import base
    from lspump.model.components.lines import LsLine

    base.register(LsLine)  # until the lead registers it in components/__init__.py
    pump = ComponentSpec("pump", "pump", (), (("C", "C"), ("LS", "LS"), ("P", "P"), ("X", "C")), ())
    mot = ComponentSpec("motor", "motor", (("thesis", True),), (("a", "L"),), ())
    ls = ComponentSpec(
        "ls_line",
        "ls_line",
        (),
        (("a", "L"), ("b", "LS")),
        (
            ("volume", volume),
            ("nozzle_diameter", nozzle),
            ("bleed_diameter", bleed),
            ("discharge_coefficient", 0.7),
            ("length", 0.0),
            ("inner_diameter", 0.0),
        ),
    )
    return dataclasses.replace(p, circuit=Circuit((pump, FCV, mot, ls)))


def test_ls_line_trim_closed_form_and_fd_jacobian():
    p = lspump.load("thesis-scenario2")
    q = _ls_system(p)
    a, b = lspump.trim(p), lspump.trim(q)
    # no bleed: no flow through the nozzle at rest, the line's pressure is the load's (C6)
    # and every other state is the thesis circuit's
    d = b.as_dict()
    assert d["ls_line.p"] == pytest.approx(d["x3"], rel=1e-9)
    np.testing.assert_allclose([d[n] for n in a.names], a.state, rtol=1e-9, atol=1e-12)
    # eigenvalues of the exact (AD) Jacobian against central differences of the right-hand side
    S = model.state_scale(q)
    J = np.empty((S.size, S.size))
    for j in range(S.size):
        h = 1e-5 * S[j]
        e = np.zeros(S.size)
        e[j] = h
        J[:, j] = (model.rhs(q, b.state + e) - model.rhs(q, b.state - e)) / (2 * h)
    Js = J * S[None, :] / S[:, None]
    ev = np.linalg.eigvals(Js)
    for lam in b.eigenvalues:
        assert np.min(np.abs(ev - lam)) < 1e-5 * abs(lam) + 1e-6


def test_ls_line_continuation_in_nozzle_diameter():
    p = lspump.load("thesis-scenario2").replace(K_AG=13.0)
    q = _ls_system(p, volume=2e-5)
    res = lspump.continuation(q, "ls_line.nozzle_diameter", 0.25e-3, 1e-3, cycles=False)
    hopf = res.hopf_points
    assert len(hopf) >= 1
    for h in hopf:
        # independently: the trim at the Hopf value has a pair on the imaginary axis
        op = lspump.trim(q.replace(**{"ls_line.nozzle_diameter": h.value}))
        k = int(np.argmax(op.eigenvalues.real))
        lam = op.eigenvalues[k]
        assert abs(lam.real) < 1e-5 * abs(lam.imag)
        assert h.frequency_hz == pytest.approx(abs(lam.imag) / (2 * math.pi), rel=1e-5)


# ---------------------------------------------------------------------- a drift state
def _cylinder_system(p, x0=0.2):
    pytest.importorskip("lspump.model.components.cylinder")
    from lspump.model.components import base
    from lspump.model.components.cylinder import Cylinder

    base.register(Cylinder)
    cyl = ComponentSpec(
        "cylinder",
        "boom",
        (),
        (("a", "L"),),
        (
            ("bore", 0.08),
            ("rod", 0.045),
            ("stroke", 1.0),
            ("mass", 200.0),
            ("dead_volume", 1e-4),
            ("viscous", 2000.0),
            ("coulomb", 0.0),
            ("coulomb_velocity", 1e-3),
            ("force", 4e4),
            ("stop_stiffness", 1e8),
            ("stop_damping_ratio", 1.0),
            ("initial_position", x0),
        ),
    )
    return dataclasses.replace(p, circuit=Circuit((PUMP, FCV, cyl)))


def test_cylinder_drift_state_held_in_trim():
    p = lspump.load("thesis")
    q = _cylinder_system(p)
    op = lspump.trim(q)
    assert op.fixed == ("boom.x",)
    d = op.as_dict()
    assert d["boom.x"] == 0.2  # held at its given value
    a_cap = math.pi / 4 * 0.08**2
    a_rod = math.pi / 4 * (0.08**2 - 0.045**2)
    out = model.equations(
        list(op.state), list(op.inputs), list(model.constants(q)), model.FLOAT, q.model_key
    )[1]
    # (Y3) at rest: the FCV's flow fills the cap side as the piston moves
    assert d["boom.v"] * a_cap == pytest.approx(out["fcv_flow"], rel=1e-9)
    # (Y5) at rest: pressure force = load + rod-side tank force + viscous friction
    assert d["boom.p"] * a_cap == pytest.approx(
        4e4 + p.P_tank * a_rod + 2000.0 * d["boom.v"], rel=1e-9
    )
    assert len(op.eigenvalues) == q.n_states - 1
    lin = lspump.linearize(q, op)
    assert "boom.x" not in lin.state_names and lin.A.shape == (q.n_states - 1,) * 2
    assert lin.input_names == ("A_o", "omega_p", "boom.force")
    # the broken loop closed again (u = y) has the Jacobian's eigenvalues (module loop.py)
    G = lspump.loop_transfer(op, "actuator")
    assert G.A.shape == (q.n_states - 1,) * 2
    cl = G.closed_loop_poles(1.0)
    for lam in op.eigenvalues:
        assert np.min(np.abs(cl - lam)) < 1e-6 * max(abs(lam), 1.0)
    with pytest.raises(LspumpError, match="drift states"):
        lspump.compare_linear_nonlinear(op)
    # from the trim, only the position moves (at v); the native driver takes the 4th input
    r = lspump.simulate(q, t_end=0.05, x0=op.state, solver=lspump.Solver(rtol=1e-9, atol=1e-9))
    assert r.x.shape[1] == q.n_states and r.u.shape[1] == 4
    ix = q.system.index("boom.x")
    assert r.x[-1, ix] - 0.2 == pytest.approx(0.05 * d["boom.v"], rel=1e-4)
    others = [i for i in range(q.n_states) if i != ix]
    S = model.state_scale(q)
    np.testing.assert_allclose(r.x[-1, others] / S[others], op.state[others] / S[others], atol=1e-4)


def test_settle_then_newton_from_rest():
    # the trim's fallback: a simulation from rest (Ch. 4.1's start) settles near the stable
    # equilibrium and Newton finishes there: the same root as the closed-form start's
    from lspump.solve.operating_point import _settle_then_newton

    q = motor_system(lspump.load("thesis"))
    u = model.default_inputs(q)
    x, res, _, how = _settle_then_newton(q, model.initial_state(q), u, None)
    assert res < 1e-8 and "Newton converged" in how
    S = model.state_scale(q)
    np.testing.assert_allclose(x / S, lspump.trim(q).state / S, rtol=1e-9, atol=1e-9)


def test_sweep_over_a_component_key():
    from lspump.stability.sweeps import parse_range

    p = lspump.load("thesis-scenario2").replace(K_AG=13.0)
    q = _ls_system(p, volume=2e-5)
    key, values = parse_range("ls_line.nozzle_diameter=0.3mm:0.9mm:3", q)
    assert key == "ls_line.nozzle_diameter"
    np.testing.assert_allclose(values, [3e-4, 6e-4, 9e-4])
    res = lspump.sweep(q, {key: values}, cases=("actuator",))
    assert res.units[key] == "m"
    for row, v in zip(res.rows, values):
        op = lspump.trim(q.replace(**{key: float(v)}))  # each design trimmed on its own
        assert row["max_real_eig"] == pytest.approx(float(op.eigenvalues.real.max()), rel=1e-9)
    with pytest.raises(LspumpError, match="no components"):
        parse_range("ls_line.volume=1:2:2", p)
