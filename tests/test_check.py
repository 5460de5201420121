"""lspump._check, the one argument checker, and the public entry points that use it.

The checker's contract (module docstring of :mod:`lspump._check`): NumPy scalars are numbers
wherever Python numbers are, ``bool`` and ``numpy.bool_`` never are, NaN and infinity are
refused, the result is a plain Python value, and the error is an
:class:`~lspump.errors.ArgumentError` whose message and attributes name the argument, the value
and the valid range. The second half calls public functions with NumPy-scalar arguments that
were refused before the checker (each inline check had its own type set) and compares the
result with the same call made with Python numbers.
"""

from __future__ import annotations

import importlib
import math
import pickle

import numpy as np
import pytest

import lspump
from lspump import _check
from lspump.errors import ArgumentError, ArgumentTypeError, LspumpError, LspumpTypeError

NUMPY_INTS = [np.int8(3), np.int32(3), np.int64(3), np.uint16(3), np.array(3)]
NUMPY_REALS = [np.float16(0.5), np.float32(0.5), np.float64(0.5), np.array(0.5), np.int64(1)]
BOOLS = [True, False, np.bool_(True), np.bool_(False), np.array(True)]
NOT_FINITE = [math.nan, math.inf, -math.inf, np.float64("nan"), np.float32("inf")]


# ------------------------------------------------------------------------ predicates
@pytest.mark.parametrize("v", [1, -2, 0.5, *NUMPY_INTS, *NUMPY_REALS, math.nan])
def test_is_real_numbers(v):
    assert _check.is_real(v)


@pytest.mark.parametrize("v", [*BOOLS, "1", None, [1.0], np.zeros(2), 1j, b"1"])
def test_is_real_refuses(v):
    assert not _check.is_real(v)


@pytest.mark.parametrize("v", [0, 7, -3, *NUMPY_INTS])
def test_is_integer_whole_numbers(v):
    assert _check.is_integer(v)


@pytest.mark.parametrize("v", [*BOOLS, 2.0, np.float64(2.0), "2", None, np.array([2])])
def test_is_integer_refuses(v):
    assert not _check.is_integer(v)


# ------------------------------------------------------------------------ real / positive
@pytest.mark.parametrize("v", NUMPY_REALS)
def test_real_accepts_numpy_and_returns_float(v):
    out = _check.real(v, "x", lo=0.0, hi=1.0)
    assert type(out) is float and out == float(v)


@pytest.mark.parametrize("v", BOOLS)
def test_real_refuses_bool(v):
    with pytest.raises(ArgumentTypeError) as e:
        _check.real(v, "x")
    assert e.value.argument == "x" and e.value.value is v
    assert isinstance(e.value, LspumpTypeError) and isinstance(e.value, TypeError)


@pytest.mark.parametrize("v", NOT_FINITE)
def test_real_refuses_nan_and_inf(v):
    with pytest.raises(ArgumentError, match=r"x must be a finite number, got"):
        _check.real(v, "x")
    with pytest.raises(ArgumentError, match=r"x must be a number in \[0, 1\]"):
        _check.real(v, "x", lo=0, hi=1)


@pytest.mark.parametrize("v", ["0.5", None, [0.5], 1j])
def test_real_refuses_other_types(v):
    with pytest.raises(ArgumentTypeError, match=r"x must be a number in \[0, 1\], got"):
        _check.real(v, "x", lo=0, hi=1)


@pytest.mark.parametrize(
    "kw, inside, outside, text",
    [
        (dict(lo=0.0, hi=1.0), [0.0, 1.0, 0.5], [-1e-12, 1.0 + 1e-12], "in [0, 1]"),
        (dict(lo=0.0, hi=1.0, lo_open=True), [1e-300, 1.0], [0.0, -1.0], "in (0, 1]"),
        (dict(lo=0.0, hi=1.0, hi_open=True), [0.0, 0.999], [1.0], "in [0, 1)"),
        (dict(lo=0.0, hi=1.0, lo_open=True, hi_open=True), [0.5], [0.0, 1.0], "in (0, 1)"),
        (dict(lo=2.0), [2.0, 1e300], [1.999], ">= 2"),
        (dict(lo=2.0, lo_open=True), [2.0001], [2.0], "> 2"),
        (dict(hi=-1.0), [-1.0, -1e300], [-0.5], "<= -1"),
        (dict(hi=-1.0, hi_open=True), [-1.5], [-1.0], "< -1"),
    ],
)
def test_real_open_and_closed_ends(kw, inside, outside, text):
    for v in inside:
        assert _check.real(v, "x", **kw) == v
    for v in outside:
        with pytest.raises(ArgumentError) as e:
            _check.real(v, "x", **kw)
        assert str(e.value) == f"x must be a number {text}, got {v!r}"
        assert (e.value.argument, e.value.value, e.value.valid) == ("x", v, text)


def test_real_unit_in_message_and_valid():
    with pytest.raises(ArgumentError) as e:
        _check.real(-1.0, "t_end", lo=0, lo_open=True, unit="s")
    assert str(e.value) == "t_end must be a number > 0 s, got -1.0"
    assert e.value.valid == "> 0 s"
    with pytest.raises(ArgumentTypeError, match=r"f must be a finite number \[Hz\], got 'a'"):
        _check.real("a", "f", unit="Hz")


def test_positive():
    assert _check.positive(np.float32(2.0), "t") == 2.0
    for v in (0, 0.0, -1e-300, -3):
        with pytest.raises(ArgumentError, match=r"t must be a number > 0 s, got"):
            _check.positive(v, "t", unit="s")
    with pytest.raises(ArgumentTypeError):
        _check.positive(True, "t")
    with pytest.raises(ArgumentError):
        _check.positive(math.inf, "t")


# ------------------------------------------------------------------------ integer
@pytest.mark.parametrize("v", NUMPY_INTS)
def test_integer_accepts_numpy_and_returns_int(v):
    out = _check.integer(v, "n", lo=1, hi=5)
    assert type(out) is int and out == 3


@pytest.mark.parametrize("v", [*BOOLS, 3.0, np.float64(3.0), "3", None, np.array([3])])
def test_integer_refuses_non_integers(v):
    with pytest.raises(ArgumentTypeError) as e:
        _check.integer(v, "n", lo=1, hi=5)
    assert str(e.value).startswith("n must be a whole number in [1, 5], got ")
    assert e.value.argument == "n" and e.value.valid == "in [1, 5]"


def test_integer_range_both_ends_inclusive():
    assert [_check.integer(v, "n", lo=1, hi=3) for v in (1, 2, 3)] == [1, 2, 3]
    for v in (0, 4, -1):
        with pytest.raises(ArgumentError) as e:
            _check.integer(v, "n", lo=1, hi=3)
        assert str(e.value) == f"n must be a whole number in [1, 3], got {v}"
        assert e.value.value == v
    with pytest.raises(ArgumentError, match=r"^n must be a whole number >= 1, got 0$"):
        _check.integer(np.int64(0), "n", lo=1)
    with pytest.raises(ArgumentError, match=r"^n must be a whole number <= 9, got 10$"):
        _check.integer(10, "n", hi=9)
    assert _check.integer(-(10**30), "n") == -(10**30)  # no range: any whole number
    with pytest.raises(ArgumentTypeError, match=r"^n must be a whole number, got 0.5$"):
        _check.integer(0.5, "n")


def test_large_bounds_are_written_short():
    with pytest.raises(ArgumentError, match=r"in \[1, 1e\+12\], got 0"):
        _check.integer(0, "max_steps", lo=1, hi=10**12)
    assert _check.range_text(1, 999_999) == "in [1, 999999]"


# ------------------------------------------------------------------------ boolean / choice
@pytest.mark.parametrize("v", [True, False, np.bool_(True), np.bool_(False)])
def test_boolean_accepts(v):
    out = _check.boolean(v, "flag")
    assert type(out) is bool and out == bool(v)


@pytest.mark.parametrize("v", [0, 1, np.int64(1), "True", None, 1.0])
def test_boolean_refuses(v):
    with pytest.raises(ArgumentTypeError) as e:
        _check.boolean(v, "flag")
    assert str(e.value) == f"flag must be True or False, got {v!r}"
    assert e.value.valid == "True or False"


def test_choice():
    opts = ("balanced", "modal", "singular-perturbation")
    assert _check.choice("modal", "method", opts) == "modal"
    with pytest.raises(ArgumentError) as e:
        _check.choice("modl", "method", opts)
    assert str(e.value) == (
        "method must be one of 'balanced', 'modal', 'singular-perturbation', got 'modl'"
        "; did you mean 'modal'?"
    )
    assert (e.value.argument, e.value.value) == ("method", "modl")
    assert e.value.valid == "'balanced', 'modal', 'singular-perturbation'"
    with pytest.raises(ArgumentError) as e:
        _check.choice("zzz", "method", opts)
    assert "did you mean" not in str(e.value)
    with pytest.raises(ArgumentTypeError, match=r"method must be one of .*, got 3"):
        _check.choice(3, "method", opts)
    assert _check.choice("a", "k", iter(["a", "b"])) == "a"  # any iterable of choices


def test_did_you_mean():
    assert _check.did_you_mean("margn", ["margin", "beta"]) == "; did you mean 'margin'?"
    two = _check.did_you_mean("K_SV", ["K_SVA", "K_SV2", "beta"])
    assert two in ("; did you mean 'K_SVA' or 'K_SV2'?", "; did you mean 'K_SV2' or 'K_SVA'?")
    assert _check.did_you_mean("xyz", ["margin", "beta"]) == ""
    assert _check.did_you_mean("a", []) == ""


# ------------------------------------------------------------------------ array
def test_array_shapes():
    a = _check.array([[1, 2, 3]] * 4, "X", shape=(None, 3))
    assert a.dtype == float and a.shape == (4, 3)
    assert _check.array(np.arange(8, dtype=np.int32), "x0", shape=(8,)).dtype == float
    with pytest.raises(ArgumentError) as e:
        _check.array(np.zeros((3, 3)), "A", shape=(8, 8))
    assert str(e.value) == "A must be an array of shape (8, 8), got shape (3, 3)"
    assert e.value.valid == "an array of shape (8, 8)"
    with pytest.raises(ArgumentError, match=r"shape \(N, 3\), got shape \(3,\)"):
        _check.array([1, 2, 3], "X", shape=(None, 3))


def test_array_refuses_non_finite_types_and_too_few():
    with pytest.raises(ArgumentError, match="x must hold finite numbers only"):
        _check.array([1.0, math.nan], "x")
    assert np.isnan(_check.array([1.0, math.nan], "x", finite=False)[1])
    for bad in ("abc", None, True, np.bool_(False), [1, "a"]):
        with pytest.raises(ArgumentTypeError):
            _check.array(bad, "x")
    with pytest.raises(ArgumentError, match="x must have at least 2 values, got 1"):
        _check.array([1.0], "x", min_size=2)


# ------------------------------------------------------------------------ the error itself
def test_errors_are_lspump_errors_and_pickle_with_attributes():
    with pytest.raises(ArgumentError) as e:
        _check.real(2.0, "[orbit] tol", lo=0, hi=1)
    err = e.value
    assert isinstance(err, LspumpError) and isinstance(err, ValueError)
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is ArgumentError
    assert str(back) == str(err) == "[orbit] tol must be a number in [0, 1], got 2.0"
    assert (back.argument, back.value, back.valid) == ("[orbit] tol", 2.0, "in [0, 1]")
    with pytest.raises(ArgumentTypeError) as e:
        _check.integer(np.int64(0).astype(float), "n", lo=1)
    back = pickle.loads(pickle.dumps(e.value))
    assert type(back) is ArgumentTypeError and isinstance(back, TypeError)
    assert back.argument == "n" and back.valid == ">= 1"


def test_no_name_gives_a_sentence_without_prefix():
    with pytest.raises(ArgumentError, match=r"^must be a number > 0, got -1$"):
        _check.positive(-1, "")


# ======================================================================== public API
@pytest.fixture(scope="module")
def ps():
    return lspump.load_set("thesis")


@pytest.fixture(scope="module")
def spool(op1):
    return lspump.loop_transfer(op1, "spool")


def test_simulate_numpy_times_match_python_floats(ps):
    a = lspump.simulate(ps, t_end=0.01, dt_save=1e-3, chunks=2)
    b = lspump.simulate(ps, t_end=np.float64(0.01), dt_save=np.float64(1e-3), chunks=np.int64(2))
    assert b.t.shape == a.t.shape == (11,)
    np.testing.assert_allclose(b.t, a.t, rtol=1e-7)
    np.testing.assert_allclose(b.x, a.x, rtol=1e-6, atol=0)


def test_solver_numpy_scalars_become_python_values():
    s = lspump.Solver(
        rtol=np.float32(1e-5), atol=np.float64(1e-7), max_steps=np.int64(1000),
        max_order=np.int32(3), stald=np.bool_(False),
    )  # fmt: skip
    assert type(s.rtol) is float and s.rtol == pytest.approx(1e-5, rel=1e-7)
    assert (type(s.max_steps), s.max_steps, type(s.max_order), s.max_order) == (int, 1000, int, 3)
    assert s.stald is False
    assert s == lspump.Solver(rtol=float(np.float32(1e-5)), atol=1e-7, max_steps=1000,
                              max_order=3, stald=False)  # fmt: skip


def test_counts_accept_numpy_integers(ps, spool):
    from lspump.reduce.linear import reduce_loop
    from lspump.reduce.nonlinear import default_slow_states
    from lspump.reduce.rlocus import root_locus
    from lspump.testbed.metrics import segment_bounds

    r_np, r_py = reduce_loop(spool, np.int64(4)), reduce_loop(spool, 4)
    assert type(r_np.order) is int and r_np.order == r_py.order == 4
    np.testing.assert_allclose(r_np.G_r.A, r_py.G_r.A)
    assert r_np.hinf_rel == r_py.hinf_rel
    assert default_slow_states(ps.params, np.int64(4)) == default_slow_states(ps.params, 4)
    l_np = root_locus(ps, {"K_AG": (10.0, 12.0, np.int64(3))}, n=np.int32(5))
    l_py = root_locus(ps, {"K_AG": (10.0, 12.0, 3)}, n=5)
    assert len(l_np.to_frame()) == len(l_py.to_frame()) > 0
    col = "critical re [rad/s]"
    np.testing.assert_allclose(l_np.to_frame()[col], l_py.to_frame()[col])
    assert (
        segment_bounds(4003, np.int64(2001))
        == segment_bounds(4003, 2001)
        == [
            (0, 2001),
            (2000, 4001),
        ]
    )


def test_reals_and_flags_accept_numpy(ps, op1):
    from lspump.testbed.profiles import dynamic_load_profile

    t1, p1 = dynamic_load_profile(duration=np.float64(8.0), step=np.int64(2), rate=np.float32(100))
    t2, p2 = dynamic_load_profile(duration=8.0, step=2.0, rate=100.0)
    np.testing.assert_array_equal(t1, t2)
    np.testing.assert_array_equal(p1, p2)
    u = lspump.Inputs.from_params(ps.params, A_o=np.float32(4e-5), omega_p=np.int64(300))
    assert u.A_o(0.0) == pytest.approx(4e-5, rel=1e-7) and u.omega_p(0.0) == 300.0
    op_np = lspump.trim(ps, all_branches=np.bool_(False))
    np.testing.assert_allclose(op_np.state, op1.state)
    assert ps.params.replace(margin=np.float32(2.1e6)).margin == pytest.approx(2.1e6)


def test_numpy_scalars_refused_by_the_old_type_sets_are_accepted(ps):
    """Each of these was an ``isinstance(v, int)`` or ``(int, float)`` check before."""
    from lspump.testbed.profiles import fcv_area_for_flow

    a = fcv_area_for_flow(ps.params, np.float32(3.0e-4))
    assert a == pytest.approx(fcv_area_for_flow(ps.params, 3.0e-4), rel=1e-7)
    s_np = lspump.sweep(ps, {"K_AG": [10.0, 12.0]}, chunk_size=np.int64(1))
    s_py = lspump.sweep(ps, {"K_AG": [10.0, 12.0]}, chunk_size=1)
    assert s_np.to_frame().equals(s_py.to_frame()) and len(s_py.to_frame()) > 0


def _fn(module: str, name: str):
    """``module.name``, imported when the case runs."""
    return getattr(importlib.import_module(module), name)


# each row: call, the argument the error must name, the text of its valid range
REFUSED = {
    "simulate t_end=True": (lambda ps, G: lspump.simulate(ps, t_end=True), "t_end", "> 0 s"),
    "simulate t_end=0": (lambda ps, G: lspump.simulate(ps, t_end=0), "t_end", "> 0 s"),
    "simulate dt_save=-1e-3": (
        lambda ps, G: lspump.simulate(ps, t_end=0.1, dt_save=np.float64(-1e-3)),
        "dt_save",
        "> 0 s",
    ),
    "simulate chunks=0": (lambda ps, G: lspump.simulate(ps, chunks=0), "chunks", ">= 1"),
    "simulate chunks=np.bool_": (
        lambda ps, G: lspump.simulate(ps, chunks=np.bool_(True)),
        "chunks",
        ">= 1",
    ),
    "Solver max_steps=0": (lambda ps, G: lspump.Solver(max_steps=0), "max_steps", "in [1, 1e+12]"),
    "Solver max_steps=True": (
        lambda ps, G: lspump.Solver(max_steps=True),
        "max_steps",
        "in [1, 1e+12]",
    ),
    "Solver rtol=-1": (lambda ps, G: lspump.Solver(rtol=-1), "rtol", "in [1e-14, 0.1]"),
    "Solver atol=nan": (lambda ps, G: lspump.Solver(atol=math.nan), "atol", "in [1e-14, 0.1]"),
    "Solver stald=1": (lambda ps, G: lspump.Solver(stald=1), "stald", "True or False"),
    "reduce_loop order=0": (
        lambda ps, G: _fn("lspump.reduce.linear", "reduce_loop")(G, 0),
        "order",
        "in [1, 8]",
    ),
    "reduce_loop order=True": (
        lambda ps, G: _fn("lspump.reduce.linear", "reduce_loop")(G, True),
        "order",
        "in [1, 8]",
    ),
    "root_locus n=1": (
        lambda ps, G: _fn("lspump.reduce.rlocus", "root_locus")(
            ps, {"K_AG": (1.0, 2.0)}, n=np.int64(1)
        ),
        "n",
        "in [2, 2000]",
    ),
    "root_locus min_match=0": (
        lambda ps, G: _fn("lspump.reduce.rlocus", "root_locus")(
            ps, {"K_AG": (1.0, 2.0)}, min_match=0
        ),
        "min_match",
        "in (0, 1]",
    ),
    "phase_plane n_grid=True": (
        lambda ps, G: _fn("lspump.reduce.phase_plane", "phase_plane")(ps, n_grid=True),
        "n_grid",
        "in [5, 81]",
    ),
    "phase_plane dt_save=0": (
        lambda ps, G: _fn("lspump.reduce.phase_plane", "phase_plane")(ps, dt_save=0.0),
        "dt_save",
        "in (0, 0.01] s",
    ),
    "compare_reduction keep_fraction=1": (
        lambda ps, G: _fn("lspump.reduce.study", "compare_reduction")((4,), keep_fraction=1.0),
        "keep_fraction",
        "in (0, 1)",
    ),
    "sweep chunk_size=0": (
        lambda ps, G: lspump.sweep(ps, {"K_AG": [10.0]}, chunk_size=np.int64(0)),
        "chunk_size",
        ">= 1",
    ),
    "sweep sim_seconds=True": (
        lambda ps, G: lspump.sweep(ps, {"K_AG": [10.0]}, sim_seconds=True),
        "sim_seconds",
        "in (0, 60] s",
    ),
    "verify freq_tol=0": (
        lambda ps, G: lspump.verify(lspump.analyze(G, lspump.saturation_for(G)), freq_tol=0),
        "freq_tol",
        "in (0, 1)",
    ),
    "eigen_sensitivity rel_step=-1": (
        lambda ps, G: lspump.eigen_sensitivity(ps, op=G.op, rel_step=-1.0),
        "rel_step",
        "in [1e-09, 0.01]",
    ),
    "trim all_branches=1": (lambda ps, G: lspump.trim(ps, all_branches=1), "all_branches", None),
    "linearize jacobian": (
        lambda ps, G: lspump.linearize(ps, jacobian="printed"),
        "jacobian",
        "'exact', 'appendix-b'",
    ),
    "bifurcation_study n_overlay=-1": (
        lambda ps, G: lspump.bifurcation_study(ps, "K_AG", 11.0, 12.0, n_overlay=-1),
        "n_overlay",
        "in [0, 200]",
    ),
    "dynamic_load_profile step=0": (
        lambda ps, G: _fn("lspump.testbed.profiles", "dynamic_load_profile")(step=0),
        "step",
        "> 0 s",
    ),
    "Inputs A_o=True": (
        lambda ps, G: lspump.Inputs.from_params(ps.params, A_o=np.bool_(True)),
        "A_o",
        "finite",
    ),
}


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_refused_up_front_naming_the_argument(ps, spool, case):
    call, name, valid = REFUSED[case]
    with pytest.raises(ArgumentError) as e:
        call(ps, spool)
    err = e.value
    assert err.argument == name, (case, err.argument, str(err))
    assert str(err).startswith(f"{name} ") or f"{name} must" in str(err), str(err)
    assert f"got {err.value!r}" in str(err) or f"got {err.value}" in str(err), str(err)
    if valid is not None:
        assert err.valid == valid and valid in str(err), (err.valid, str(err))
