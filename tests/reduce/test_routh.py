"""Routh-Hurwitz in closed form (lspump.reduce.routh): the array against textbook closed forms,
the symbolic coefficients against numeric eigenvalues, the verdict against eigenvalues on a
grid (agreement everywhere off the boundary)."""

import json

import numpy as np
import pytest
import sympy as sp

from lspump.errors import LspumpError
from lspump.model.sets import load_set
from lspump.reduce.nonlinear import singular_perturbation
from lspump.reduce.routh import (
    hurwitz_stable,
    routh_array,
    routh_first_column,
    routh_hurwitz,
    symbolic_jacobian,
)


def test_third_order_closed_form():
    """s^3 + a1 s^2 + a2 s + a3: stable iff a1 > 0, a3 > 0 and a1 a2 > a3 (Ogata §5-6)."""
    a0, a1, a2, a3 = sp.symbols("a0:4", positive=True)
    col = routh_first_column([1, a1, a2, a3])
    assert col[0] == 1 and col[1] == a1 and sp.simplify(col[3] - a3) == 0
    assert sp.simplify(col[2] - (a1 * a2 - a3) / a1) == 0
    # general leading coefficient: (a1 a2 - a0 a3) / a1
    col = routh_first_column([a0, a1, a2, a3])
    assert sp.simplify(col[2] - (a1 * a2 - a0 * a3) / a1) == 0


def test_fourth_order_closed_form_and_array_shape():
    b = sp.symbols("b0:5")
    rows = routh_array(list(b))
    assert len(rows) == 5 and all(len(r) == 3 for r in rows)
    assert rows[0] == [b[0], b[2], b[4]] and rows[1] == [b[1], b[3], 0]
    # s^1 row: Δ3/Δ2 with Δ2 = b1 b2 - b0 b3, Δ3 = b3 Δ2 - b1² b4
    d2 = b[1] * b[2] - b[0] * b[3]
    assert sp.simplify(rows[3][0] - (b[3] * d2 - b[1] ** 2 * b[4]) / d2) == 0
    assert sp.simplify(rows[4][0] - b[4]) == 0


@pytest.mark.parametrize(
    "roots",
    [
        [-1, -2, -3],
        [-1 + 5j, -1 - 5j, -0.1],
        [0.5 + 3j, 0.5 - 3j, -4],
        [2, -1, -1],
        [-1e3 + 5e3j, -1e3 - 5e3j, -2.8 + 20j, -2.8 - 20j, -50],
        [-10, 1e-3 + 100j, 1e-3 - 100j, -1],
    ],
)
def test_numeric_verdict_against_roots(roots):
    b = np.real(np.poly(roots))
    assert hurwitz_stable(b) is bool(np.max(np.real(roots)) < 0)
    assert hurwitz_stable(-3.7 * b) is bool(np.max(np.real(roots)) < 0)  # sign of b0


def test_boundary_and_bad_input():
    assert hurwitz_stable(np.real(np.poly([1j, -1j, -1]))) is None  # roots on the axis
    with pytest.raises(LspumpError, match="b_0"):
        hurwitz_stable([0.0, 1.0, 2.0])
    with pytest.raises(LspumpError, match="1 to 3"):
        routh_hurwitz(load_set("thesis"), "K_AG,K_SV,k_1,d", 2)
    with pytest.raises(LspumpError, match="unknown parameter"):
        routh_hurwitz(load_set("thesis"), "bogus", 2)
    with pytest.raises(LspumpError, match="order must be one of 8, 6, 4, 2"):
        routh_hurwitz(load_set("thesis"), "K_AG", 3)


@pytest.fixture(scope="module")
def ps2():
    return load_set("thesis-scenario2")


def test_symbolic_jacobian_matches_the_exact_one(ps2):
    """The SymPy Jacobian at the nominal values equals CasADi's exact Jacobian (scaled)."""
    from lspump.model import equations as model

    J, syms, eq, x0, nominal = symbolic_jacobian(ps2, ["area_factor_control"])
    Jn = np.array(J.subs(nominal).evalf(), dtype=float)
    p = ps2.params
    S = model.state_scale(p)
    Je = model.jacobian(p, x0) * S[None, :] / S[:, None]
    np.testing.assert_allclose(Jn, Je, rtol=1e-10, atol=1e-9 * np.abs(Je).max())
    assert "x2" in eq  # the control pressure moves with the control piston area


def test_k_ag_order_2_is_a_polynomial_and_agrees_everywhere(ps2):
    rh = routh_hurwitz(ps2, "K_AG", 2)
    cp = rh.coefficients_in_parameters()
    K = sp.Symbol("K_AG", real=True)
    assert cp is not None and all(sp.Poly(c, K).degree() <= 1 for c in cp)
    chk = rh.run_check(n=9)
    assert chk.agree == 9 and chk.disagree == 0 and chk.max_root_error < 1e-10
    # the roots of P(s) are the reduced model's eigenvalues
    b = rh.coefficients_at()
    lam = singular_perturbation(ps2, 2).eigenvalues
    np.testing.assert_allclose(np.sort_complex(np.roots(b)), np.sort_complex(lam), rtol=1e-10)


def test_order_6_two_symbols_grid_check(ps2):
    """area_factor_control x K_AG on the order-6 reduction (which keeps scenario 2's hunting
    mode): Routh verdict = eigenvalue verdict at every grid point off the boundary and on the
    nominal branch; the crossing lies between 0.34 (unstable) and 0.54 (stable)."""
    rh = routh_hurwitz(ps2, "area_factor_control,K_AG", 6)
    assert rh.equilibrium_symbols and "x2" in rh.equilibrium_symbols
    assert rh.stable_at() is False  # scenario 2 hunts
    assert rh.stable_at({"area_factor_control": 1.0}) is True
    chk = rh.run_check(
        {"area_factor_control": np.linspace(0.15, 1.4, 8), "K_AG": np.linspace(0.0, 3000.0, 4)}
    )
    assert chk.n_points == 32 and chk.disagree == 0 and chk.no_equilibrium == 0
    on = [p for p in chk.points if p.nominal_branch]
    assert len(on) == 32 - chk.off_branch and chk.agree >= 28
    assert chk.max_root_error < 1e-8
    d = json.loads(rh.to_json())
    assert d["order"] == 6 and d["symbols"] == ["area_factor_control", "K_AG"]
    assert len(d["coefficients"]) == 7 and d["stable_nominal"] is False
    assert set(d["entries"]) and d["check"]["agree"] == chk.agree
    fig = rh.plot()
    assert fig.axes


def test_result_protocol(ps2):
    rh = routh_hurwitz(ps2, "K_AG", 4)
    rh.run_check(n=5)
    d = json.loads(rh.to_json())
    assert d["conditions"][0] == "b0 > 0" and len(d["conditions"]) == 5
    assert d["conditions_in_parameters"] is not None
    assert "Routh-Hurwitz on the order-4 reduction" in rh.summary()
    assert len(rh.to_frame()) == 5
    assert "<pre>" in rh._repr_html_()
