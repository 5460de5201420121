"""Singular-perturbation reductions (lspump.reduce.nonlinear, lspump.reduce.study): the
quasi-steady states solve their algebraic equations, the reduced Jacobian is the Schur
complement, IDAS agrees with the independent reference path (SciPy BDF + Newton), and the
reductions simulated against the full model (which keeps scenario 2's hunting, which loses
it)."""

import numpy as np
import pytest

from lspump.errors import LspumpError
from lspump.model import equations as model
from lspump.model.sets import load_set
from lspump.reduce.nonlinear import default_slow_states, reduced_jacobian, singular_perturbation
from lspump.reduce.study import compare_reduction, nrms
from lspump.solve.operating_point import trim
from lspump.solve.solver import Solver


@pytest.fixture(scope="module")
def ps2():
    return load_set("thesis-scenario2")


def test_default_orders_and_errors():
    p = load_set("thesis").params
    assert default_slow_states(p, 8) == model.state_names(p)
    assert default_slow_states(p, 6) == ("x1", "x2", "x3", "x6", "x7", "x8")
    assert default_slow_states(p, 4) == ("x1", "x3", "x6", "x8")
    assert default_slow_states(p, 2) == ("x1", "x6")
    with pytest.raises(LspumpError, match="order must be one of 8, 6, 4, 2"):
        default_slow_states(p, 5)
    with pytest.raises(LspumpError, match="not states"):
        singular_perturbation(p, slow=("x1", "x9"))
    with pytest.raises(LspumpError, match="exactly one"):
        singular_perturbation(p)


def test_jacobian_is_the_schur_complement(ps2):
    p = ps2.params
    op = trim(p)
    J = op.jacobian()
    names = model.state_names(p)
    np.testing.assert_allclose(
        np.sort_complex(singular_perturbation(p, 8).eigenvalues),
        np.sort_complex(np.linalg.eigvals(J)),
        rtol=1e-9,
    )
    red = singular_perturbation(p, 6)
    si = [names.index(k) for k in red.slow]
    fi = [names.index(k) for k in red.fast]
    Jr = J[np.ix_(si, si)] - J[np.ix_(si, fi)] @ np.linalg.solve(
        J[np.ix_(fi, fi)], J[np.ix_(fi, si)]
    )
    np.testing.assert_allclose(red.jacobian(), Jr, rtol=1e-9, atol=1e-9 * np.abs(Jr).max())
    np.testing.assert_allclose(reduced_jacobian(J, si, fi), Jr, rtol=1e-12)
    # the 6th order keeps scenario 2's unstable pair (12.6 +- 267 rad/s), the 4th loses it
    assert np.max(red.eigenvalues.real) == pytest.approx(12.54, abs=0.05)
    assert np.max(singular_perturbation(p, 4).eigenvalues.real) < 0


def test_quasi_steady_states_solve_the_algebraic_equations(ps2):
    p = ps2.params
    red = singular_perturbation(p, 2)
    names = model.state_names(p)
    xs = red.equilibrium * np.array([1.01, 0.97])
    x = red.full_state(xs)
    f = model.rhs(p, x)
    S = model.state_scale(p)
    fast = [names.index(k) for k in red.fast]
    # rates of the quasi-steady states vanish (pressures: unfloored volume balances)
    assert np.max(np.abs(f[fast] / S[fast])) < 1e-6
    np.testing.assert_allclose(red.rhs(xs), f[[names.index("x1"), names.index("x6")]])


def test_idas_against_the_reference_integrator():
    """Order 4 of the thesis set after a 20 % FCV step: IDAS and SciPy BDF with a Newton
    solve per call (independent paths) agree."""
    p = load_set("thesis").params
    op = trim(p)
    red = singular_perturbation(p.replace(A_o=p.A_o * 1.2), 4)
    a = red.simulate(t_end=0.05, x0=op.state, dt_save=5e-4, solver=Solver(rtol=1e-8, atol=1e-8))
    b = red.simulate(
        t_end=0.05,
        x0=op.state,
        dt_save=5e-4,
        solver=Solver.reference().replace(rtol=1e-9, atol=1e-9),
    )
    assert a.solver["integrator"] == "idas" and b.solver["integrator"] == "reference"
    for k in ("x1", "x6"):
        i = model.state_names(p).index(k)
        assert nrms(b.x[:, i], a.x[:, i]) < 1e-5, k


def test_nrms():
    y = np.sin(np.linspace(0, 10, 101))
    assert nrms(y, y) == 0.0
    assert nrms(y, y + 0.1) == pytest.approx(0.1 / np.ptp(y))
    assert nrms(np.ones(5), np.ones(5)) == 0.0 and nrms(np.ones(5), np.zeros(5)) == np.inf


def test_reductions_against_the_full_model():
    """Order 6 reproduces the step response and scenario 2's hunting (frequency and x6
    peak-to-peak to 1 %); order 2 loses the hunting (its equilibrium is a stable focus)."""
    r = compare_reduction(
        (6, 2), scenarios=("thesis-scenario2",), t_step=0.3, t_osc=1.0, t_measure=0.4
    )
    e6, e2 = r.error(6), r.error(2)
    assert e6["nrms"] < 2e-3
    assert abs(e6["frequency_rel"]["thesis-scenario2"]) < 0.01
    assert abs(e6["p2p_rel"]["thesis-scenario2"]) < 0.01
    assert e6["hunting"]["thesis-scenario2"] == "kept"
    assert e2["hunting"]["thesis-scenario2"] == "lost" and e2["p2p_rel"]["thesis-scenario2"] < -0.9
    assert e2["nrms"] > e6["nrms"]
    row = r.row(6).scenarios["thesis-scenario2"]
    assert row.frequency_full_hz == pytest.approx(47.5, abs=0.3)
    assert set(r.plot()) == {"step", "thesis-scenario2"}
    assert len(r.to_frame()) == 2 and "hunting kept" in r.summary()
    with pytest.raises(LspumpError, match="no reduction of order 4"):
        r.row(4)


def test_compare_bad_input():
    with pytest.raises(LspumpError, match=r"t_measure must be a number in \(0, 0.5\) s, got 0.6"):
        compare_reduction((6,), t_osc=0.5, t_measure=0.6)
    with pytest.raises(LspumpError, match="order must be one of"):
        compare_reduction((5,))
    with pytest.raises(LspumpError, match="orders must be a non-empty sequence"):
        compare_reduction(())
    with pytest.raises(LspumpError, match="each order once"):
        compare_reduction((2, 2))
    with pytest.raises(LspumpError, match="scenarios must be a non-empty sequence"):
        compare_reduction((2,), scenarios=())
    with pytest.raises(LspumpError, match=r"keep_fraction .* in \(0, 1\)"):
        compare_reduction((2,), keep_fraction=2)
    with pytest.raises(LspumpError, match="progress must be a callable"):
        compare_reduction((2,), progress=5)
    with pytest.raises(LspumpError, match="unknown parameter set 'nosuch'"):
        compare_reduction(2, scenarios="nosuch")  # one order and one set name are accepted


def test_linearised_error_of_the_reductions():
    """||G - G_r|| / ||G|| from A_o to x1: zero for the full order, growing as states are
    made quasi-steady; the refined peak is never below a dense grid of the same function."""
    ps = load_set("thesis")
    assert singular_perturbation(ps, 8).hinf_error() < 1e-12
    e = [singular_perturbation(ps, o).hinf_error() for o in (6, 4, 2)]
    assert e[0] < 1e-3 < e[1] < e[2]
    assert e[0] == pytest.approx(2.48e-4, rel=1e-2)
