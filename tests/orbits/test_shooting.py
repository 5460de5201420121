"""Periodic orbits by multiple shooting: textbook cases with known answers, an oscillator on a
penalty stop against a tight simulation, Floquet multipliers against perturbed simulations,
and the thesis's scenarios against long tight-tolerance simulations."""

import math

import numpy as np
import pytest
from orbit_systems import hopf_normal_form, stop_oscillator, van_der_pol
from regression_values import assert_regression
from scipy.integrate import solve_ivp

import lspump
from lspump.errors import LspumpError, NoCycleError
from lspump.orbits import OrbitGuess, find_orbit, shoot
from lspump.orbits.system import pump_system
from lspump.signals import dominant_frequency
from lspump.solve.solver import Solver


@pytest.mark.parametrize("segments", [1, 3])
@pytest.mark.parametrize("scale", [(1.0, 1.0), (5.0, 0.1)])
def test_hopf_normal_form_exact_radius_period_multipliers(segments, scale):
    mu, omega, a, b = 0.25, 2.0, -1.0, 0.5
    s = hopf_normal_form(mu, omega, a, b, scale)
    r = math.sqrt(-mu / a)
    T = 2 * math.pi / (omega + b * r * r)
    o = shoot(s, OrbitGuess(np.array([0.9 * r, 0.1]), 1.1 * T), segments=segments, tol=1e-9)
    assert o.converged and o.residual < 1e-9
    assert o.period == pytest.approx(T, rel=1e-8)
    radius = np.hypot(o.x[:, 0], o.x[:, 1])
    assert np.max(np.abs(radius - r)) < 1e-7
    assert o.trivial_multiplier_error < 1e-7
    assert o.nontrivial_multipliers[0].real == pytest.approx(math.exp(-2 * mu * T), rel=1e-6)
    assert o.stable


@pytest.mark.parametrize("mu,period", [(1.0, 6.6632868593), (5.0, 11.6122306727)])
def test_van_der_pol_published_period(mu, period):
    """Published periods of the Van der Pol cycle (mu = 1: 6.66328686, mu = 5: 11.6122307),
    from a guess 1 % off in period (the relaxation oscillation at mu = 5 needs a guess that close:
    from 5 % off Newton does not reach the tolerance, and says so)."""
    o = shoot(
        van_der_pol(mu),
        OrbitGuess(np.array([2.0, 0.0]), period * 1.01),
        segments=4,
        tol=1e-9,
        solver=Solver(rtol=1e-11, atol=1e-11),
    )
    assert o.converged
    assert o.period == pytest.approx(period, rel=1e-9)
    assert o.maximum["x"] == pytest.approx(2.0, abs=0.03)  # amplitude ~2 (2.0086 at mu = 1)
    assert o.trivial_multiplier_error < 1e-7 and o.stable


def _stop_reference(sysm, t_end=200.0):
    c = sysm.constants
    mu, lev, k, cc = c

    def f(t, y):
        pen = max(0.0, k * (y[0] - lev) + cc * y[1]) if y[0] > lev else 0.0
        return [y[1], mu * (1 - y[0] ** 2) * y[1] - y[0] - pen]

    ev = lambda t, y: y[0]  # noqa: E731  (upward crossings of x = 0: far from the stop)
    sol = solve_ivp(
        f,
        (0, t_end),
        [1.0, 0.0],
        method="Radau",
        rtol=1e-11,
        atol=1e-12,
        events=ev,
        dense_output=True,
        max_step=0.05,
    )
    te = sol.t_events[0][sol.y_events[0][:, 1] > 0]
    T = float(np.median(np.diff(te[-6:])))
    tt = np.linspace(te[-2], te[-1], 20001)
    y = sol.sol(tt)
    return T, y, sol.sol(te[-1])


def test_orbit_on_a_penalty_stop_matches_a_tight_simulation():
    """Van der Pol held by a penalty stop at x = 1.5: the contact force jumps at first contact,
    so the monodromy needs the saltation matrix. Period and extremes against a Radau run at
    1e-11, the trivial multiplier against 1 (without saltation it is far off)."""
    s = stop_oscillator()
    T_ref, y_ref, x_on = _stop_reference(s)
    o = shoot(
        s,
        OrbitGuess(x_on + [0.01, 0.0], T_ref * 1.01),
        segments=3,
        tol=1e-7,
        solver=Solver(rtol=1e-11, atol=1e-11),
        n_dense=40000,
    )
    assert o.converged
    assert o.period == pytest.approx(T_ref, rel=1e-7)
    assert o.maximum["x"] == pytest.approx(y_ref[0].max(), abs=1e-6)
    assert o.minimum["x"] == pytest.approx(y_ref[0].min(), rel=1e-6)
    assert 0 < o.contact_fraction["stop"] < 0.5
    assert o.trivial_multiplier_error < 1e-6
    # the same monodromy without the saltation update misses the trivial multiplier
    r = s.driver.flow(o.x0, o.period, s.constants, rtol=1e-11, atol=1e-11, saltation=False)
    mu = np.linalg.eigvals(r.Sz)
    assert np.min(np.abs(mu - 1)) > 1e-2


def test_floquet_multiplier_against_a_perturbed_simulation():
    """The non-trivial multiplier predicts how a perturbation along its eigenvector shrinks per
    period; measured with the flow map itself (no sensitivities) at tight tolerance."""
    s = stop_oscillator(zeta=0.2)  # a less inelastic stop: a multiplier of order 0.1
    T_ref, _, x_on = _stop_reference(s)
    o = shoot(
        s, OrbitGuess(x_on, T_ref), segments=2, tol=1e-8, solver=Solver(rtol=1e-11, atol=1e-11)
    )
    assert o.converged
    mu = o.nontrivial_multipliers[0]
    r = s.driver.flow(o.x0, o.period, s.constants, rtol=1e-11, atol=1e-11)
    w, V = np.linalg.eig(r.Phi)
    v = np.real(V[:, int(np.argmin(np.abs(w - mu)))])
    d0 = 1e-4 * v / np.linalg.norm(v)
    # after one period a perturbation along the eigenvector is mu times itself (the orbit
    # returns to x0): central differences of the flow map, which knows nothing of saltation
    xp, xm = (
        s.driver.flow(
            o.x0 + sgn * d0, o.period, s.constants, rtol=1e-13, atol=1e-13, sens=False
        ).x_end
        for sgn in (1, -1)
    )
    ratio = (xp - xm) / 2 @ d0 / (d0 @ d0)
    assert ratio == pytest.approx(mu.real, rel=1e-3)


@pytest.fixture(scope="module")
def tight_tail():
    """Long simulations at rtol 1e-9 (8 s), last 2 s, for the thesis scenarios."""
    out = {}
    for name in ("thesis-scenario2", "thesis-scenario3"):
        r = lspump.simulate(
            lspump.load(name), t_end=8.0, dt_save=5e-5, solver=Solver(rtol=1e-9, atol=1e-9)
        )
        out[name] = (r.t[r.t >= 6.0], r.x[r.t >= 6.0], r.state_names)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", ["thesis-scenario2", "thesis-scenario3"])
def test_thesis_orbits_against_long_simulation(tight_tail, name):
    """Issue: frequency within 0.1 %, peak-to-peak within 1 % of a long tight-tolerance
    simulation; the trivial multiplier within 1e-5 of 1."""
    o = find_orbit(lspump.load_set(name))
    t, X, names = tight_tail[name]
    assert o.converged and o.residual <= 1e-5
    assert o.trivial_multiplier_error < 1e-5
    f_sim = dominant_frequency(t, X[:, names.index("x6")])
    assert o.frequency_hz == pytest.approx(f_sim, rel=1e-3)
    for s in ("x1", "x4", "x6"):
        assert o.amplitude[s] == pytest.approx(np.ptp(X[:, names.index(s)]), rel=0.01), s
    assert o.stable


def test_scenario_orbits_regression_values():
    """What lspump computes for the thesis's two hunting scenarios (docs/stability.md): regression
    values (tests/regression_values.py; the independent check is the long simulation above)."""
    o2 = find_orbit(lspump.load_set("thesis-scenario2"))
    assert_regression(o2.frequency_hz, "orbit_scenario2_frequency_hz")
    assert_regression(o2.max_multiplier, "orbit_scenario2_max_multiplier")
    assert o2.stable
    assert_regression(
        o2.contact_fraction["actuator_full_stroke"], "orbit_scenario2_contact_actuator_full_stroke"
    )
    assert o2.contact_fraction["spool_low"] == 0 and o2.contact_fraction["vented_branch"] == 0
    o3 = find_orbit(lspump.load_set("thesis-scenario3"))
    assert_regression(o3.frequency_hz, "orbit_scenario3_frequency_hz")
    assert o3.contact_fraction["spool_low"] == pytest.approx(1.0)  # the spool never leaves its stop
    assert_regression(
        o3.contact_fraction["actuator_zero_stroke"], "orbit_scenario3_contact_actuator_zero_stroke"
    )
    assert_regression(
        o3.contact_fraction["actuator_full_stroke"], "orbit_scenario3_contact_actuator_full_stroke"
    )
    assert o3.max_multiplier < 0.01


def test_no_cycle_on_the_stable_thesis_pump():
    with pytest.raises(NoCycleError, match="settles.*linearly stable"):
        find_orbit(lspump.load_set("thesis"))


def test_unconverged_is_never_called_converged():
    s = pump_system(lspump.load("thesis-scenario2"))
    o2 = find_orbit(lspump.load_set("thesis-scenario2"))
    o = shoot(s, OrbitGuess(o2.x0, o2.period * 1.3), max_iter=1)
    assert not o.converged and o.residual > o.tol
    with pytest.raises(LspumpError, match="not converged: shooting residual"):
        find_orbit(s, OrbitGuess(o2.x0, o2.period * 1.3), max_iter=1)


def test_orbit_result_protocol():
    o = find_orbit(lspump.load_set("thesis-scenario2"))
    d = o.to_dict()
    assert {
        "converged",
        "residual",
        "period_s",
        "frequency_hz",
        "floquet_multipliers",
        "trivial_multiplier_error",
        "stable",
        "amplitude",
        "min",
        "max",
        "contact_fraction",
    } <= set(d)
    assert set(d["amplitude"]) == {f"x{i}" for i in range(1, 9)}
    h = o.harmonics(3)["x6"]
    assert h[0]["amplitude"] > h[1]["amplitude"] > 0
    df = o.to_frame()
    assert "x6 [m]" in df and df.shape[0] == o.x.shape[0]
    assert set(o.plot()) == {"states", "phase_portraits"}


# A design whose cycle (3.70 Hz) hits both actuator stops: with two uniform segments the second
# segment started on a stop impact and Newton stalled at a residual of 1.5.
_BOTH_STOPS = {
    "area_factor_control": 0.752005,
    "area_factor_bias": 1.357525,
    "K_AG": 1.814282,
    "margin": 2632832.0,
    "K_SVA": 8.628194e-07,
    "V_L": 0.000879744,
}


@pytest.mark.parametrize("segments", [1, 2, 3, 4])
def test_segment_starts_avoid_the_stop_impacts(segments):
    from lspump.orbits.shooting import _segment_boundaries

    p = lspump.load_set("thesis", _BOTH_STOPS)
    s = pump_system(p)
    g = lspump.orbits.guess_from_simulation(p, solver=Solver(rtol=1e-6, atol=1e-6))
    o = shoot(s, g, segments=segments)
    assert o.converged and o.iterations <= 6
    assert o.frequency_hz == pytest.approx(3.7004, abs=1e-3)
    assert sum(o.stats["segment_fractions"]) == pytest.approx(1.0)
    if segments > 1:  # every start at least 3 % of the period from any stop crossing
        b = _segment_boundaries(s, o.x, segments, s.constants)
        i6 = s.state_names.index("x6")
        G = o.x.shape[0] - 1
        for lvl in (0.0, p.params.y_max):
            d = o.x[:, i6] - lvl
            cross = np.nonzero(np.sign(d[:-1]) != np.sign(d[1:]))[0]
            assert cross.size  # the cycle does cross both stops
            for j in b[1:-1]:
                gap = np.abs(cross + 0.5 - j)
                assert np.min(np.minimum(gap, G - gap)) > 0.03 * G


def test_slow_cycle_behind_a_fast_mode_is_found():
    """The equilibrium's least stable mode is at 82 Hz but the cycle it grows into has a period
    of 0.286 s: the simulation window grows until it holds several periods."""
    p = lspump.load_set(
        "thesis",
        {
            "area_factor_control": 0.600625,
            "area_factor_bias": 1.148163,
            "K_AG": 0.890116,
            "margin": 2078487.0,
            "K_SVA": 7.768821e-07,
            "V_L": 0.000724451,
        },
    )
    o = find_orbit(p)
    assert o.frequency_hz == pytest.approx(3.4995, abs=1e-3) and o.stable


def test_lightly_damped_stable_design_settles():
    """area_factor_control = 0.5 on thesis: linearly stable (-1.65 +- 424.6j rad/s, close to
    the Hopf point at 0.462); the velocities keep a ripple at the integration noise, which
    must not be taken for a cycle (it was reported 'irregular' before the settle tests were
    restricted to positions and pressures)."""
    with pytest.raises(NoCycleError) as e:
        find_orbit(lspump.load_set("thesis", {"area_factor_control": 0.5}))
    assert e.value.kind == "settles" and "linearly stable" in str(e.value)


def test_irregular_motion_is_not_called_a_cycle():
    """area_factor_control = 0.3 on thesis: the hunting never repeats (crossing intervals
    0.020-0.026 s, peaks 11.7-26.4 mm over 30 s)."""
    with pytest.raises(NoCycleError) as e:
        find_orbit(lspump.load_set("thesis", {"area_factor_control": 0.3}))
    assert e.value.kind == "irregular"
    import pickle

    assert pickle.loads(pickle.dumps(e.value)).kind == "irregular"  # crosses processes
