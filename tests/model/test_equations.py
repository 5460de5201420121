"""Model equations: exact Jacobian vs central finite differences, closed-form checks."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lspump.model import equations as M
from lspump.model import sets as P
from lspump.solve import operating_point as O

SCALE = np.array([1e6, 1e6, 1e6, 1e-4, 1e-2, 1e-3, 1e-2, 1.0])


def fd_jacobian(p, x, u, h_rel=1e-6):
    """Central differences of the plain-Python RHS (independent of CasADi)."""
    c = list(M.constants(p))
    n = x.size
    J = np.zeros((n, n))
    for j in range(n):
        h = h_rel * scale_of(p)[j]
        e = np.zeros(n)
        e[j] = h
        J[:, j] = (
            np.array(M.rhs_float(x + e, u, c, p.load_model))
            - np.array(M.rhs_float(x - e, u, c, p.load_model))
        ) / (2 * h)
    return J


def assert_jac_close(J, Jfd, scale, tol=1e-6):
    """Entries compared as the effect of a typical change of each state (J_ij * s_j),
    relative to the largest such effect in the row."""
    A, B = J * scale[None, :], Jfd * scale[None, :]
    row = np.maximum(np.abs(A).max(axis=1), 1e-300)[:, None]
    err = np.abs(A - B) / row
    assert err.max() < tol, (
        f"max scaled difference {err.max():.2e} at {np.unravel_index(err.argmax(), err.shape)}"
    )


def scale_of(p):
    return SCALE if p.load_model == "motor" else SCALE[[0, 1, 3, 4, 5, 6]]


@pytest.mark.parametrize("name", ["thesis", "thesis-scenario2", "thesis-scenario3", "table2"])
def test_exact_jacobian_equals_central_differences_at_operating_point(name):
    p = P.load(name)
    op = O.trim(p)
    J = M.jacobian(p, op.state, op.inputs)
    assert_jac_close(J, fd_jacobian(p, op.state, op.inputs), scale_of(p))


def test_both_branches_covered():
    assert O.trim(P.load("thesis")).branch == "upper"
    assert O.trim(P.load("thesis-scenario3")).branch == "lower"


@settings(max_examples=40, deadline=None)
@given(
    st.floats(-0.9e-3, 0.9e-3).filter(lambda v: abs(v) > 2e-5),
    st.floats(0.5, 1.5),
    st.floats(0.2, 0.8),
    st.floats(0.05, 0.95),
)
def test_exact_jacobian_random_states_both_branches(dx4, f1, f2, f6):
    p = P.load("thesis")
    x = np.array(
        [
            1.2e7 * f1,
            1.2e7 * f1 * f2,
            1.0e7 * f1 * 0.8,
            p.x_null + dx4,
            1e-3,
            p.y_max * f6,
            -2e-3,
            30.0,
        ]
    )
    u = M.default_inputs(p)
    assert_jac_close(M.jacobian(p, x, u), fd_jacobian(p, x, u), SCALE)


def test_compiled_rhs_equals_plain_python():
    p = P.load("thesis-scenario2")
    rng = np.random.default_rng(1)
    u = M.default_inputs(p)
    c = list(M.constants(p))
    for _ in range(20):
        x = np.array([1.2e7, 3e6, 1e7, p.x_null, 0, 0.012, 0, 33]) * (
            1 + 0.3 * rng.standard_normal(8)
        )
        np.testing.assert_allclose(M.rhs(p, x, u), M.rhs_float(x, u, c), rtol=1e-12, atol=1e-9)


def test_orifice_regularisation_is_sqrt_away_from_zero_and_linear_near_it():
    p = P.load("thesis")
    c = M.constants(p)
    ns = type("C", (), {k: c[i] for i, k in enumerate(M.CONSTANT_NAMES)})
    s2r = math.sqrt(2 / p.rho)
    for dp in (2.2e6, 1.1e7):  # Eq. 2 at the operating point: relative error < 1e-5
        assert M._orifice(dp, ns, M.FLOAT) == pytest.approx(s2r * math.sqrt(dp), rel=1e-5)
        assert M._orifice(-dp, ns, M.FLOAT) == pytest.approx(-s2r * math.sqrt(dp), rel=1e-5)
    small = 1.0
    assert M._orifice(small, ns, M.FLOAT) == pytest.approx(
        s2r * small / math.sqrt(p.dp_laminar), rel=1e-6
    )


def test_operating_point_flow_and_force_balance_closed_form():
    """At App. B's point: pump flow = FCV flow = motor flow (Eqs. 5, 6, 10, 22) and the spool
    force balance (Eq. 12) hold; this is the reconciliation of docs/reconciliations.md R2-R3."""
    p = P.load("thesis")
    x = O.trim(p).state
    out = M.outputs_numpy(x[None, :], M.default_inputs(p)[None, :], M.constants(p), "motor")
    q = p.V_m * x[7]
    assert out["pump_flow"][0] == pytest.approx(q, rel=1e-9)
    assert out["fcv_flow"][0] == pytest.approx(q, rel=1e-9)
    assert x[2] * p.V_m == pytest.approx(p.b_m * x[7], rel=1e-9)
    spool = (x[0] - x[2]) * p.A_A - (p.x_p + x[3]) * p.k_spool + out["flow_force"][0]
    assert abs(spool) < 1e-6
    assert out["flow_force"][0] < 0  # closing (docs/reconciliations.md R3)


def test_end_stop_pushes_back_and_never_pulls():
    p = P.load("thesis")
    c = M.constants(p)
    ns = type("C", (), {k: c[i] for i, k in enumerate(M.CONSTANT_NAMES)})
    f_in = M._stop_force(-1e-5, 0.0, 0.0, p.y_max, ns.k_sa, ns.c_sa, M.FLOAT)
    assert f_in == pytest.approx(p.k_stop_actuator * 1e-5)
    # separating fast: damping would pull, the contact force is clipped at zero
    assert M._stop_force(-1e-6, 10.0, 0.0, p.y_max, ns.k_sa, ns.c_sa, M.FLOAT) == 0.0
    assert M._stop_force(p.y_max + 1e-5, 0.0, 0.0, p.y_max, ns.k_sa, ns.c_sa, M.FLOAT) < 0
    assert M._stop_force(0.01, 1.0, 0.0, p.y_max, ns.k_sa, ns.c_sa, M.FLOAT) == 0.0
