"""Option objects of the orbit algorithms: validation (NumPy scalars accepted, bad values named
with their range), the settings really reach the algorithms (step sizes change the points as
the step schedule predicts), results record them, and every orbits result loads back from its
document."""

import json
import math

import numpy as np
import pytest
from orbit_systems import hopf_normal_form, van_der_pol

from lspump import Solver
from lspump.errors import ArgumentError, ArgumentTypeError, LspumpError, LspumpTypeError
from lspump.orbits import (
    ContinuationOptions,
    ContinuationResult,
    HarmonicBalanceOptions,
    HarmonicBalanceResult,
    HBConvergence,
    OrbitGuess,
    PeriodicOrbit,
    SettleOptions,
    ShootingOptions,
    SpecialPoint,
    find_orbit,
    hb_convergence,
    shoot,
)
from lspump.orbits.continuation import continue_system
from lspump.orbits.harmonic_balance import harmonic_balance
from lspump.orbits.system import entry_family


# ---------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "cls, kw, argument, needle",
    [
        (ShootingOptions, {"tol": -1}, "tol", r"tol must be a number in \(0, 0.1\], got -1"),
        (ShootingOptions, {"max_iter": 0}, "max_iter", r"max_iter must be a whole number in \[1"),
        (ShootingOptions, {"segments": 65}, "segments", r"segments .* in \[1, 64\], got 65"),
        (ShootingOptions, {"segments": 2.0}, "segments", "segments must be a whole number"),
        (ShootingOptions, {"segments": True}, "segments", "segments must be a whole number"),
        (ShootingOptions, {"tol": float("nan")}, "tol", "tol must be a number"),
        (ShootingOptions, {"min_period_ratio": 1.0}, "min_period_ratio", r"in \(0, 1\)"),
        (ShootingOptions, {"settle": {"t_max": 3}}, "settle", "settle must be a SettleOptions"),
        (SettleOptions, {"t_max": 0}, "t_max", r"t_max must be a number in \(0, 3600\] s"),
        (SettleOptions, {"settle_tol": np.float64(0.9)}, "settle_tol", r"in \(0, 0.5\]"),
        (ContinuationOptions, {"segments": 1}, "segments", r"in \[2, 16\], got 1"),
        (ContinuationOptions, {"h_max": -0.1}, "h_max", "h_max must be a number"),
        (ContinuationOptions, {"h0": 0.5}, "h0", "h0 must lie between h_min and h_max"),
        (ContinuationOptions, {"cycle_h_min": 1.0}, "cycle_h0", "cycle_h0 must lie between"),
        (ContinuationOptions, {"newton_max_iter": 0}, "newton_max_iter", r"in \[1, 100\]"),
        (HarmonicBalanceOptions, {"harmonics": 0}, "harmonics", r"in \[1, 400\], got 0"),
        (HarmonicBalanceOptions, {"tol": 0.0}, "tol", "tol must be a number"),
        (HarmonicBalanceOptions, {"pseudo_dt": -1.0}, "pseudo_dt", r"rad, got -1"),
        (HarmonicBalanceOptions, {"events": 1}, "events", "events must be True or False"),
        (HarmonicBalanceOptions, {"boost": 0.5}, "boost", r"in \[1, 100\]"),
    ],
)
def test_bad_option_values_name_the_field_and_the_range(cls, kw, argument, needle):
    with pytest.raises(LspumpError, match=needle) as e:
        cls(**kw)
    assert isinstance(e.value, (ArgumentError, LspumpTypeError))
    assert e.value.argument == argument


def test_numpy_scalars_are_accepted_as_plain_numbers():
    o = ShootingOptions(segments=np.int64(2), tol=np.float32(1e-6), max_iter=np.int32(7))
    assert o.segments == 2 and type(o.segments) is int
    assert type(o.tol) is float and o.tol == pytest.approx(1e-6, rel=1e-6)
    assert type(o.max_iter) is int and o.max_iter == 7
    c = ContinuationOptions(max_cycle_points=np.int16(5), h_max=np.float64(0.05))
    assert type(c.max_cycle_points) is int and type(c.h_max) is float
    h = HarmonicBalanceOptions(events=np.bool_(False), n_time=np.uint16(128))
    assert h.events is False and h.n_time == 128 and type(h.n_time) is int
    with pytest.raises(ArgumentTypeError):
        ShootingOptions(segments=np.bool_(True))


def test_entry_points_take_numpy_scalars_and_check_option_types():
    """find_orbit(p, segments=np.int64(2)) was refused: now it is 2 segments."""
    s = van_der_pol(1.0)
    g = OrbitGuess(np.array([2.0, 0.0]), 6.66)
    o = find_orbit(s, g, segments=np.int64(2), tol=np.float64(1e-8))
    assert o.converged and o.options.segments == 2 and o.stats["segments"] == 2
    with pytest.raises(LspumpTypeError, match="options must be a lspump ShootingOptions"):
        shoot(s, g, options={"segments": 2})
    with pytest.raises(ArgumentError, match="max_iter must be a whole number") as e:
        find_orbit(s, g, max_iter=0)
    assert e.value.argument == "max_iter"


def test_options_replace_and_dict_round_trip():
    o = ShootingOptions(segments=3, settle=SettleOptions(t_max=5.0))
    assert ShootingOptions.from_dict(json.loads(json.dumps(o.to_dict()))) == o
    assert o.replace(tol=1e-7).tol == 1e-7 and o.replace(tol=1e-7).segments == 3
    with pytest.raises(ArgumentError):
        o.replace(tol=-1.0)
    with pytest.raises(LspumpError, match="unknown setting 'h_mx'; did you mean 'h_max'"):
        ContinuationOptions.from_dict({"h_mx": 0.1})
    for cls in (ContinuationOptions, HarmonicBalanceOptions, SettleOptions):
        assert cls.from_dict(cls().to_dict()) == cls()


# ---------------------------------------------------------------------- the settings are used
def _expected_points(h0, h_max, growth=1.5):
    """The equilibria of a branch whose tangent is the parameter axis (the normal form's
    x = 0): steps h0, 1.5 h0, ... capped at h_max, the last one landing on the end."""
    nu, h, n = 0.0, h0, 1
    while nu < 1.0 - 1e-12:
        nu, n, h = min(1.0, nu + h), n + 1, min(h * growth, h_max)
    return n


@pytest.mark.parametrize("h0, h_max", [(0.01, 0.1), (0.01, 0.02), (0.005, 0.25)])
def test_continuation_passes_its_step_sizes_down(h0, h_max):
    s = hopf_normal_form(mu=-0.3, a=-1.0)
    fam = entry_family(s, 0, "mu")
    opts = ContinuationOptions(h0=h0, h_max=h_max)
    r = continue_system(s, fam, np.zeros(2), -0.3, -0.3, 0.3, cycles=False, options=opts)
    assert len(r.equilibria) == _expected_points(h0, h_max)
    steps = np.diff(r.equilibria["value"].to_numpy()) / 0.6
    assert steps.max() <= h_max * (1 + 1e-9) and steps[0] == pytest.approx(h0, rel=1e-9)
    assert r.options == opts and r.to_dict()["options"] == opts.to_dict()
    (h,) = r.special_points("hopf")
    assert abs(h.value) < 1e-9  # the same Hopf point whatever the steps


def test_cycle_step_limit_along_the_parameter_is_used():
    """The cycles' largest step along the parameter (a share of the range) bounds every step
    of the branch; a smaller one takes more points to cover the same range."""
    s = hopf_normal_form(mu=-0.3, a=-1.0)
    fam = entry_family(s, 0, "mu")
    out = {}
    for share in (0.05, 0.02):
        opts = ContinuationOptions(cycle_max_range_step=share, max_cycle_points=200)
        r = continue_system(s, fam, np.zeros(2), -0.3, -0.3, 0.3, options=opts)
        (b,) = r.branches
        v = b.frame["value"].to_numpy()
        assert v.max() > 0.29  # to the end of the range
        # past the first steps off the Hopf point every predictor step is the cap (the
        # corrector moves the point off it by a few per cent)
        assert np.median(np.abs(np.diff(v))) == pytest.approx(share * 0.6, rel=0.1)
        out[share] = len(b)
    assert out[0.02] > out[0.05] + 10


def test_shooting_period_bounds_and_settings_are_recorded():
    s = van_der_pol(1.0)
    g = OrbitGuess(np.array([2.0, 0.0]), 6.66)
    opts = ShootingOptions(segments=3, tol=1e-9, max_iter=30, max_period_ratio=1.5)
    o = shoot(s, g, options=opts, solver=Solver(rtol=1e-10, atol=1e-10))
    assert o.converged and o.options == opts and o.tol == 1e-9
    d = o.to_dict()
    assert d["options"] == opts.to_dict() and d["solver"]["rtol"] == 1e-10
    # from a guess 30 % long the period must fall to 0.77 of it: a lower bound of 0.9 keeps
    # Newton from getting there (never called converged), the default 0.2 does not
    slow = OrbitGuess(np.array([2.0, 0.0]), 1.3 * 6.66)
    bounded = shoot(s, slow, options=opts.replace(min_period_ratio=0.9))
    assert not bounded.converged and bounded.period >= 0.9 * slow.period
    free = shoot(s, slow, options=opts)
    assert free.converged and free.period == pytest.approx(o.period, rel=1e-7)


def test_harmonic_balance_options_and_harmonics():
    s = van_der_pol(1.0)
    g = OrbitGuess(np.array([2.0, 0.0]), 6.6)
    opts = HarmonicBalanceOptions(harmonics=3, tol=1e-9)
    r = harmonic_balance(s, guess=g, options=opts)
    assert r.H == 3 and r.options == opts and r.tol == 1e-9 and r.converged
    assert r.to_dict()["options"]["harmonics"] == 3
    r0 = harmonic_balance(s, 3, guess=g, options=opts.replace(max_iter=0, pseudo_dt=None))
    assert r0.iterations == 0 and not r0.converged  # the guess evaluated, not solved
    with pytest.raises(LspumpError, match=r"H must be a whole number in \[1, 400\]"):
        harmonic_balance(s, 0, guess=g)
    r5 = harmonic_balance(s, np.int64(5), guess=g)
    assert r5.H == 5 and r5.options.harmonics == 5


# ---------------------------------------------------------------------- typed results, read back
def _same_document(result, cls):
    doc = json.loads(result.to_json())
    back = cls.from_dict(doc)
    assert type(back) is cls
    assert json.loads(back.to_json()) == doc
    return back


def test_every_orbits_result_loads_back_from_its_document():
    s = van_der_pol(1.0)
    o = shoot(s, OrbitGuess(np.array([2.0, 0.0]), 6.66), segments=3, tol=1e-9)
    back = _same_document(o, PeriodicOrbit)
    assert back.period == o.period and back.amplitude == o.amplitude
    assert np.array_equal(back.x, o.x) and np.array_equal(back.t, o.t)
    assert np.array_equal(back.multipliers, o.multipliers) and back.options == o.options
    assert "periodic orbit" in back.summary()
    full = PeriodicOrbit.from_frame(o.to_frame(), json.loads(o.to_json()))
    assert np.array_equal(full.x, o.x) and np.array_equal(full.t, o.t)
    hb = harmonic_balance(s, 5, guess=o)
    hb_back = _same_document(hb, HarmonicBalanceResult)
    assert np.array_equal(hb_back.coefficients, hb.coefficients)
    assert np.allclose(hb_back.evaluate([0.0, 1.0]), hb.evaluate([0.0, 1.0]), rtol=0, atol=0)
    cv = hb_convergence(s, (1, 3), orbit=o)
    cv_back = _same_document(cv, HBConvergence)
    assert [r.H for r in cv_back.results] == [1, 3] and cv_back.options == cv.options
    nf = hopf_normal_form(mu=-0.3, a=-1.0)
    r = continue_system(
        nf,
        entry_family(nf, 0, "mu"),
        np.zeros(2),
        -0.3,
        -0.3,
        0.3,
        options=ContinuationOptions(max_cycle_points=8),
    )
    r_back = _same_document(r, ContinuationResult)
    assert r_back.equilibria.equals(r.equilibria)
    assert len(r_back.branches) == 1 and r_back.branches[0].frame.equals(r.branches[0].frame)
    assert r_back.bifurcations == r.bifurcations and r_back.options == r.options


def test_special_points_are_typed():
    nf = hopf_normal_form(mu=-0.3, a=1.0)
    r = continue_system(nf, entry_family(nf, 0, "mu"), np.zeros(2), 0.3, 0.3, -0.3, cycles=False)
    (h,) = r.bifurcations
    assert isinstance(h, SpecialPoint) and h.kind == "hopf" and h.criticality == "subcritical"
    assert h.frequency_hz == pytest.approx(1 / math.pi, rel=1e-10)
    d = h.to_dict()
    assert d["type"] == "hopf" and SpecialPoint.from_dict(d) == h
    assert r.equilibria["stable"].dtype == bool and r.equilibria["x"].dtype == float
