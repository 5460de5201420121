"""The optional model extensions (pump leakage, transient flow force, Reynolds orifice
transition, spool overlap): exact Jacobian vs central differences, closed forms, continuity."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from lspump.model import equations as M
from lspump.model import sets as P
from lspump.solve import operating_point as O

SCALE = dict(M.STATE_SCALE)
LEAK = {"leak_discharge": 1e-12, "leak_control": 5e-14}
TRANSIENT = {"damping_length_supply": 7e-3, "damping_length_tank": -5e-3}
REYNOLDS = {"Re_critical": 150.0}
OVERLAP = {"spool_overlap": 2e-5}
ALL = {**LEAK, **TRANSIENT, **REYNOLDS, **OVERLAP}
OPTIONS = {
    "leak": LEAK,
    "transient": TRANSIENT,
    "reynolds": REYNOLDS,
    "overlap": OVERLAP,
    "all": ALL,
}


def consts_ns(p):
    c = M.constants(p)
    return SimpleNamespace(**{k: c[i] for i, k in enumerate(M.CONSTANT_NAMES)})


def fd_jacobian(p, x, u, h_rel=1e-6):
    """Central differences of the plain-Python right-hand side (independent of CasADi)."""
    c = list(M.constants(p))
    sc = np.array([SCALE[n] for n in M.state_names(p)])
    J = np.zeros((x.size, x.size))
    for j in range(x.size):
        e = np.zeros(x.size)
        e[j] = h_rel * sc[j]
        J[:, j] = (
            np.array(M.rhs_float(x + e, u, c, p.load_model))
            - np.array(M.rhs_float(x - e, u, c, p.load_model))
        ) / (2 * e[j])
    return J, sc


def assert_jac_close(J, Jfd, sc, tol=1e-6):
    A, B = J * sc[None, :], Jfd * sc[None, :]
    row = np.maximum(np.abs(A).max(axis=1), 1e-300)[:, None]
    err = np.abs(A - B) / row
    assert err.max() < tol, (
        f"max scaled difference {err.max():.2e} at {np.unravel_index(err.argmax(), err.shape)}"
    )


# ------------------------------------------------------------------ exact Jacobian
@pytest.mark.parametrize("opt", list(OPTIONS))
@pytest.mark.parametrize("name", ["thesis", "thesis-scenario2", "thesis-scenario3", "table2"])
def test_exact_jacobian_at_operating_point_with_option(name, opt):
    p = P.load(name, OPTIONS[opt])
    op = O.trim(p)
    x = op.state.copy()
    names = M.state_names(p)
    # move off the exact branch point / stop contact a central difference cannot straddle
    i4 = names.index("x4")
    if abs(x[i4] - p.x4_min) < 1e-6:
        x[i4] = p.x4_min + 5e-5
    J = M.jacobian(p, x, op.inputs)
    Jfd, sc = fd_jacobian(p, x, op.inputs)
    assert_jac_close(J, Jfd, sc)


@pytest.mark.parametrize("opt", list(OPTIONS))
@pytest.mark.parametrize("dx4", [-4e-4, -1.2e-4, 6e-5, 3e-4])
def test_exact_jacobian_random_states_both_edges(opt, dx4):
    p = P.load("thesis", OPTIONS[opt])
    rng = np.random.default_rng(int(1e6 * abs(dx4)))
    u = M.default_inputs(p)
    for _ in range(4):
        f = rng.uniform(0.6, 1.4, 3)
        x = np.array(
            [
                1.2e7 * f[0],
                3e6 * f[1],
                9e6 * f[2],
                p.x_null + dx4,
                2e-2 * rng.normal(),
                p.y_max * rng.uniform(0.1, 0.9),
                3e-2 * rng.normal(),
                30.0,
            ]
        )
        Jfd, sc = fd_jacobian(p, x, u)
        assert_jac_close(M.jacobian(p, x, u), Jfd, sc)


def test_exact_jacobian_laminar_regimes_near_tank_pressure():
    """Control pressure a few kPa above tank and small openings: the Reynolds law's laminar
    and transition branches (not only the turbulent one) are exercised."""
    p = P.load("thesis", {**ALL, "Re_critical": 12.0})
    c = consts_ns(p)
    u = M.default_inputs(p)
    seen = set()
    for x2, dx4 in [
        (2e3, -p.spool_overlap - 3e-6),
        (8e3, -p.spool_overlap - 4e-5),
        (3e4, -p.spool_overlap - 2e-4),
        (5e5, p.spool_overlap + 2e-7),
    ]:
        x = np.array([1.1e7, x2, 9e6, p.x_null + dx4, 1e-2, 0.012, -1e-2, 30.0])
        o = abs(dx4) - p.spool_overlap
        dp = x2 if dx4 < 0 else x[0] - x2
        z = c.C_d * 2 * o * c.s2r * math.sqrt(dp) / (c.nu * c.Re_critical)
        seen.add("laminar" if z <= 0.5 else "turbulent" if z >= 1.5 else "transition")
        Jfd, sc = fd_jacobian(p, x, u, h_rel=1e-7)
        assert_jac_close(M.jacobian(p, x, u), Jfd, sc, tol=2e-6)
    assert seen == {"laminar", "transition", "turbulent"}


@pytest.mark.parametrize("opt", ["reynolds", "all"])
def test_input_jacobian_with_reynolds_fcv(opt):
    p = P.load("thesis", OPTIONS[opt])
    x = O.trim(p).state
    u = M.default_inputs(p)
    c = list(M.constants(p))
    Ju = M.input_jacobian(p, x, u)
    for j, h in [(0, 1e-9), (1, 1e-3)]:
        e = np.zeros(3)
        e[j] = h
        fd = (np.array(M.rhs_float(x, u + e, c)) - np.array(M.rhs_float(x, u - e, c))) / (2 * h)
        np.testing.assert_allclose(Ju[:, j], fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


# ------------------------------------------------------------------ Reynolds orifice law
def _law(p, dp, dh):
    c = consts_ns(p)
    return M._phi_reynolds(dp, dh, c, M.FLOAT), c


@pytest.mark.parametrize("dh", [2e-6, 4e-5, 2.25e-4, 6.9e-3])
def test_reynolds_law_derivatives_equal_central_differences(dh):
    p = P.load("thesis", {"Re_critical": 12.0})
    for dp in np.r_[-np.geomspace(1e7, 1e-2, 60), np.geomspace(1e-2, 1e7, 60)]:
        (phi, phi_dp, phi_dh), _ = _law(p, dp, dh)
        h = 1e-6 * abs(dp)
        fd_dp = (_law(p, dp + h, dh)[0][0] - _law(p, dp - h, dh)[0][0]) / (2 * h)
        hd = 1e-6 * dh
        fd_dh = (_law(p, dp, dh + hd)[0][0] - _law(p, dp, dh - hd)[0][0]) / (2 * hd)
        assert phi_dp == pytest.approx(fd_dp, rel=1e-5, abs=1e-12 * abs(phi_dp) + 1e-300)
        assert phi_dh == pytest.approx(fd_dh, rel=1e-5, abs=1e-9 * abs(phi) / dh + 1e-300)


def test_reynolds_law_limits_are_the_laminar_and_turbulent_formulas():
    p = P.load("thesis", {"Re_critical": 12.0, "nu": 3.2e-5})
    A, dh = 3.75e-5, math.sqrt(4 * 3.75e-5 / math.pi)
    pcr = p.rho / 2 * (p.Re_critical * p.nu / (p.C_d * dh)) ** 2  # Re_t = Re_cr here
    # laminar: flow = 2 C_d² A D_h Δp / (ρ ν Re_cr)  (Simscape's hydraulic orifice)
    for dp in (1e-3 * pcr, 0.1 * pcr, -0.2 * pcr):
        (phi, _, _), c = _law(p, dp, dh)
        q = p.C_d * A * c.s2r * phi
        assert q == pytest.approx(
            2 * p.C_d**2 * A * dh * dp / (p.rho * p.nu * p.Re_critical), rel=1e-12
        )
    # turbulent: Eq. 2 exactly
    for dp in (2.25 * pcr * 1.0001, 10 * pcr, -1e3 * pcr):
        (phi, _, _), c = _law(p, dp, dh)
        assert p.C_d * A * c.s2r * phi == pytest.approx(
            p.C_d * A * math.copysign(math.sqrt(2 * abs(dp) / p.rho), dp), rel=1e-12
        )


def test_reynolds_law_is_c1_and_monotone_across_the_transition():
    p = P.load("thesis", {"Re_critical": 40.0})
    dh = 1e-4
    c = consts_ns(p)
    kappa = c.C_d * c.s2r * dh / (c.nu * c.Re_critical)
    for z in (0.5, 1.5):  # the two joints, z = κ sqrt(Δp)
        dp = (z / kappa) ** 2
        lo, hi = _law(p, dp * (1 - 1e-9), dh)[0], _law(p, dp * (1 + 1e-9), dh)[0]
        assert lo[0] == pytest.approx(hi[0], rel=1e-8)
        assert lo[1] == pytest.approx(hi[1], rel=1e-6)
    dps = np.geomspace(1e-3, 1e6, 4000)
    q = np.array([_law(p, d, dh)[0][0] for d in dps])
    slope = np.array([_law(p, d, dh)[0][1] for d in dps])
    assert np.all(np.diff(q) > 0) and np.all(slope > 0)


def test_option_off_keeps_the_band_law():
    p = P.load("thesis")
    c = consts_ns(p)
    for dp in (-3e6, -1.0, 0.0, 5e3, 1.1e7):
        phi, phi_dp, phi_dh = M._phi(dp, 1e-4, c, M.FLOAT)
        assert phi * c.s2r == pytest.approx(M._orifice(dp, c, M.FLOAT), rel=1e-15, abs=1e-300)
        h = 1e-3 + 1e-7 * abs(dp)
        fd = (M._orifice(dp + h, c, M.FLOAT) - M._orifice(dp - h, c, M.FLOAT)) / (2 * h)
        assert phi_dp * c.s2r == pytest.approx(fd, rel=1e-6)
        assert phi_dh == 0.0


# ------------------------------------------------------------------ transient flow force
def test_transient_force_velocity_term_is_merritts_damping():
    """∂f5/∂x5 changes by −ρ L_s C_d π d sqrt(2/ρ) φ(x1 − x2)/m_spool on the supply edge: the
    damping B = L C_d π d sqrt(2 ρ Δp) of Merritt's transient flow force (turbulent Δp)."""
    base = P.load("thesis")
    op = O.trim(base)
    x = op.state
    for L in (-7e-3, 4e-3, 1.5e-2):
        p = base.replace(damping_length_supply=L, damping_length_tank=0.02)
        dJ = M.jacobian(p, x)[4, 4] - M.jacobian(base, x)[4, 4]
        B = L * p.C_d * math.pi * p.d * math.sqrt(2 * p.rho * (x[0] - x[1]))
        assert dJ * p.m_spool == pytest.approx(-B, rel=1e-4)  # Eq. 2 vs band: < 1e-5


@pytest.mark.parametrize("opt", [TRANSIENT, {**TRANSIENT, **REYNOLDS}, ALL])
def test_transient_force_uses_the_exact_opening_rate_of_the_metering_flow(opt):
    """The opening-rate part of dq/dt of each edge (flow_breakdown) equals the central
    difference of the edge flow in x4 times x5, and the force is −ρ Σ ±L_e of them."""
    p = P.load("thesis", opt)
    rng = np.random.default_rng(5)
    for dx4 in (-3e-4, -1e-4, 8e-5, 2.5e-4):
        x = np.array([1.2e7, 2.5e6, 9e6, p.x_null + dx4, 0.0, 0.012, 0.0, 30.0])
        x[4], x[6] = 3e-2 * rng.normal(), 1e-2 * rng.normal()
        fb = M.flow_breakdown(p, x)
        e = np.zeros(8)
        e[3] = 1e-9
        for key in ("q_meter_supply", "q_meter_tank"):
            fd = (M.flow_breakdown(p, x + e)[key] - M.flow_breakdown(p, x - e)[key]) / 2e-9 * x[4]
            assert fb["d" + key + "_dt"] == pytest.approx(fd, rel=1e-6, abs=1e-12)
        F = -p.rho * (
            p.damping_length_supply * fb["dq_meter_supply_dt"]
            - p.damping_length_tank * fb["dq_meter_tank_dt"]
        )
        assert fb["F_transient_spool"] == pytest.approx(F, rel=1e-12)
        assert F != 0.0


# ------------------------------------------------------------------ leakage and overlap
def test_leakage_flows_at_rest_close_in_closed_form():
    p = P.load("thesis", LEAK)
    op = O.trim(p)
    fb = M.flow_breakdown(p, op.state)
    x1, x2 = op.state[:2]
    assert fb["q_pump"] == pytest.approx(fb["q_fcv"] + p.leak_discharge * x1, rel=1e-9)
    assert fb["q_meter_supply"] == pytest.approx(fb["q_ksva"] + p.leak_control * x2, rel=1e-9)


def test_overlap_dead_zone_and_operating_point_shift():
    base = P.load("thesis")
    ov = 5e-5
    p = base.replace(spool_overlap=ov)
    # inside the dead zone neither edge passes flow; the K_SVA leak still vents x2
    for dx4 in (-0.99 * ov, -0.3 * ov, 0.0, 0.7 * ov):
        x = np.array([1.2e7, 2e6, 9e6, p.x_null + dx4, 0.0, 0.012, 0.0, 30.0])
        fb = M.flow_breakdown(p, x)
        assert fb["q_meter_supply"] == 0.0 and fb["q_meter_tank"] == 0.0
        assert fb["F_flow_spool"] == 0.0 and fb["q_pdfcv"] == -fb["q_ksva"]
    # outside, each edge is the critical-centre edge moved by the overlap
    for dx4 in (-3e-4, 2e-4):
        x = np.array([1.2e7, 2e6, 9e6, p.x_null + dx4 + math.copysign(ov, dx4), 0, 0.012, 0, 30])
        x0 = x.copy()
        x0[3] = base.x_null + dx4
        a, b = M.flow_breakdown(p, x), M.flow_breakdown(base, x0)
        for k in ("q_meter_supply", "q_meter_tank", "F_flow_spool"):
            assert a[k] == pytest.approx(b[k], rel=1e-12)
    # regulating equilibrium: the spool sits the overlap further out, the margin rises by
    # about k_spool ov / A_A (the spring is compressed by ov more)
    o0, o1 = O.trim(base), O.trim(p)
    assert o1.state[3] - o0.state[3] == pytest.approx(ov, rel=0.02)
    dm = (o1.state[0] - o1.state[2]) - (o0.state[0] - o0.state[2])
    assert dm == pytest.approx(p.k_spool * ov / p.A_A, rel=0.03)
    # exactly: Eq. 12 at rest, with the flow force on the opening beyond the overlap
    f0, f1 = M.flow_breakdown(base, o0.state), M.flow_breakdown(p, o1.state)
    assert dm * p.A_A == pytest.approx(
        p.k_spool * (o1.state[3] - o0.state[3]) - (f1["F_flow_spool"] - f0["F_flow_spool"]),
        rel=1e-6,
    )


def test_defaults_are_off():
    p = P.load("thesis")
    assert (
        p.leak_discharge,
        p.leak_control,
        p.damping_length_supply,
        p.damping_length_tank,
        p.Re_critical,
        p.spool_overlap,
    ) == (0.0,) * 6
    assert M.EXTENSION_CONSTANT_NAMES == M.CONSTANT_NAMES[-len(M.EXTENSION_CONSTANT_NAMES) :]
    c = dict(zip(M.CONSTANT_NAMES, M.constants(p)))
    assert all(c[k] == getattr(p, k) for k in M.EXTENSION_CONSTANT_NAMES)
