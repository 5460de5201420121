"""Public functions validate their arguments: wrong types and meaningless values raise
lspump's own errors (LspumpTypeError is also a TypeError) naming the argument, never a
TypeError/AttributeError from deep inside or a silent acceptance."""

import numpy as np
import pytest

import lspump
from lspump.errors import LspumpError, LspumpTypeError


@pytest.fixture(scope="module")
def p():
    return lspump.load("thesis")


@pytest.fixture(scope="module")
def op(p):
    return lspump.trim(p)


@pytest.fixture(scope="module")
def G(op):
    return lspump.loop_transfer(op, "spool")


CALLS = {
    # simulate
    "simulate-set-name": (
        lambda p, op, G: lspump.simulate("thesis"),
        LspumpTypeError,
        "load it first",
    ),
    "simulate-t_end-bool": (
        lambda p, op, G: lspump.simulate(p, t_end=True),
        LspumpTypeError,
        "t_end must be a number",
    ),
    "simulate-t_end-text": (
        lambda p, op, G: lspump.simulate(p, t_end="1"),
        LspumpTypeError,
        "t_end must be a number",
    ),
    "simulate-t_end-neg": (
        lambda p, op, G: lspump.simulate(p, t_end=-1.0),
        LspumpError,
        "t_end must be a number > 0 s, got -1",
    ),
    "simulate-dt-neg": (
        lambda p, op, G: lspump.simulate(p, t_end=0.1, dt_save=-1e-3),
        LspumpError,
        "dt_save must be a number > 0 s, got -0.001",
    ),
    "simulate-grid": (
        lambda p, op, G: lspump.simulate(p, t_end=1.0, dt_save=0.3),
        LspumpError,
        "not a whole number of dt_save",
    ),
    "simulate-samples": (
        lambda p, op, G: lspump.simulate(p, t_end=1e6, dt_save=1e-4),
        LspumpError,
        "limit 2e+07",
    ),
    "simulate-x0-short": (
        lambda p, op, G: lspump.simulate(p, t_end=0.1, x0=[1, 2]),
        LspumpError,
        "x0 must be 8 numbers",
    ),
    "simulate-x0-text": (
        lambda p, op, G: lspump.simulate(p, t_end=0.1, x0="abc"),
        LspumpTypeError,
        "x0 must be 8 numbers",
    ),
    "simulate-x0-nan": (
        lambda p, op, G: lspump.simulate(p, t_end=0.1, x0=[np.nan] * 8),
        LspumpError,
        "x0 contains NaN",
    ),
    "simulate-inputs": (
        lambda p, op, G: lspump.simulate(p, t_end=0.1, inputs=5),
        LspumpTypeError,
        "inputs must be lspump Inputs",
    ),
    "simulate-progress": (
        lambda p, op, G: lspump.simulate(p, t_end=0.1, progress=3),
        LspumpTypeError,
        "progress must be a callable",
    ),
    "simulate-chunks": (
        lambda p, op, G: lspump.simulate(p, t_end=0.1, chunks=0),
        LspumpError,
        "chunks must be a whole number >= 1",
    ),
    "simulate-solver": (
        lambda p, op, G: lspump.simulate(p, t_end=0.1, solver="native"),
        LspumpTypeError,
        "solver must be a lspump Solver",
    ),
    # solver
    "solver-rtol-0": (
        lambda p, op, G: lspump.Solver(rtol=0),
        LspumpError,
        "solver rtol must be a number in [1e-14, 0.1], got 0",
    ),
    "solver-atol-big": (
        lambda p, op, G: lspump.Solver(atol=1.0),
        LspumpError,
        "atol must be a number in [1e-14, 0.1], got 1.0",
    ),
    "solver-rtol-text": (
        lambda p, op, G: lspump.Solver(rtol="1e-6"),
        LspumpTypeError,
        "rtol must be a number",
    ),
    "solver-steps-0": (
        lambda p, op, G: lspump.Solver(max_steps=0),
        LspumpError,
        "max_steps must be a whole number in [1, 1e+12], got 0",
    ),
    "solver-steps-float": (
        lambda p, op, G: lspump.Solver(max_steps=1.5),
        LspumpTypeError,
        "max_steps must be a whole number",
    ),
    "solver-order": (
        lambda p, op, G: lspump.Solver(max_order=7),
        LspumpError,
        "max_order must be a whole number in [1, 5], got 7",
    ),
    "solver-integrator": (
        lambda p, op, G: lspump.Solver("rk4"),
        LspumpError,
        "integrator must be one of",
    ),
    "solver-stald": (
        lambda p, op, G: lspump.Solver(stald="yes"),
        LspumpTypeError,
        "stald must be True or False",
    ),
    # parameters
    "load-number": (
        lambda p, op, G: lspump.load(5),
        LspumpTypeError,
        "a parameter set is a built-in name",
    ),
    "load-overrides-text": (
        lambda p, op, G: lspump.load("thesis", "margin=21bar"),
        LspumpTypeError,
        "overrides must be a mapping",
    ),
    "override-list": (
        lambda p, op, G: lspump.load("thesis", {"margin": [1]}),
        LspumpError,
        "parameter margin: [1] is not a number",
    ),
    "override-bool": (
        lambda p, op, G: lspump.load("thesis", {"N": True}),
        LspumpError,
        "parameter N: True is not a number",
    ),
    "replace-unknown": (
        lambda p, op, G: p.replace(bogus=1),
        LspumpError,
        "unknown parameter 'bogus'",
    ),
    "replace-text": (
        lambda p, op, G: p.replace(beta="2GPa"),
        LspumpError,
        "parameter beta (fluid bulk modulus): '2GPa' is not a number",
    ),
    "replace-fraction": (lambda p, op, G: p.replace(N=9.5), LspumpError, "must be a whole number"),
    "with-overrides-list": (
        lambda p, op, G: p.with_overrides([("margin", 1)]),
        LspumpTypeError,
        "overrides must be a mapping",
    ),
    # inputs
    "inputs-negative-area": (
        lambda p, op, G: lspump.Inputs.from_params(p, A_o=-1e-6),
        LspumpError,
        "input A_o: value -1e-06 m^2 is outside",
    ),
    "inputs-negative-speed": (
        lambda p, op, G: lspump.Inputs.from_params(p, omega_p=-5.0),
        LspumpError,
        "input omega_p: value -5 rad/s",
    ),
    "inputs-unknown": (
        lambda p, op, G: lspump.Inputs.from_params(p, flow=1.0),
        LspumpError,
        "unknown input(s) ['flow']",
    ),
    "inputs-text": (
        lambda p, op, G: lspump.Inputs.from_params(p, A_o="big"),
        LspumpTypeError,
        "input A_o: 'big' is not a number",
    ),
    "signal-decreasing": (
        lambda p, op, G: lspump.Signal(np.array([0.0, 1.0, 0.5]), np.ones(3), "p_load"),
        LspumpError,
        "strictly increasing",
    ),
    "signal-nan": (
        lambda p, op, G: lspump.Signal(np.array([0.0, 1.0]), np.array([1.0, np.nan]), "p_load"),
        LspumpError,
        "NaN",
    ),
    "schedule-shape": (
        lambda p, op, G: lspump.Signal.schedule([1, 2, 3], "A_o"),
        LspumpError,
        "list of (time, value) pairs",
    ),
    # trim and linearize
    "trim-name": (
        lambda p, op, G: lspump.trim("thesis"),
        LspumpTypeError,
        "trim: p must be lspump Parameters",
    ),
    "trim-u-short": (
        lambda p, op, G: lspump.trim(p, u=[1.0]),
        LspumpError,
        "inputs u must be 3 finite numbers",
    ),
    "trim-u-speed": (
        lambda p, op, G: lspump.trim(p, u=[3e-5, -10.0, 0.0]),
        LspumpError,
        "input omega_p = -10 is outside",
    ),
    "trim-u-stopped": (
        lambda p, op, G: lspump.trim(p, u=[3e-5, 0.0, 0.0]),
        LspumpError,
        "a stopped pump delivers no flow",
    ),
    "trim-branch": (
        lambda p, op, G: lspump.trim(p, branch="middle"),
        LspumpError,
        "branch must be one of 'upper', 'lower', got 'middle'",
    ),
    "trim-x0": (
        lambda p, op, G: lspump.trim(p, x0=[1.0, 2.0]),
        LspumpError,
        "x0 must be 8 numbers",
    ),
    "linearize-op": (
        lambda p, op, G: lspump.linearize(p, op="x"),
        LspumpTypeError,
        "op must be an OperatingPoint",
    ),
    "linearize-jacobian": (
        lambda p, op, G: lspump.linearize(p, jacobian="printed"),
        LspumpError,
        "jacobian must be one of 'exact', 'appendix-b', got 'printed'",
    ),
    "rhs-state": (
        lambda p, op, G: lspump.model.rhs(p, [1.0, 2.0]),
        LspumpError,
        "x must be 8 numbers",
    ),
    "rhs-params": (
        lambda p, op, G: lspump.model.rhs("thesis", np.zeros(8)),
        LspumpTypeError,
        "expected lspump Parameters",
    ),
    # stability
    "loop-op": (
        lambda p, op, G: lspump.loop_transfer("x"),
        LspumpTypeError,
        "op must be an OperatingPoint",
    ),
    "loop-case": (
        lambda p, op, G: lspump.loop_transfer(op, "valve"),
        LspumpError,
        "case must be one of",
    ),
    "loop-routing": (
        lambda p, op, G: lspump.loop_transfer(op, routing="diag"),
        LspumpError,
        "routing must be",
    ),
    "loop-routing-state": (
        lambda p, op, G: lspump.loop_transfer(op, routing=["x9"]),
        LspumpError,
        "routing rows ['x9'] are not states",
    ),
    "loop-A-shape": (
        lambda p, op, G: lspump.loop_transfer(op, A=np.eye(3)),
        LspumpError,
        "A must be an array of shape (8, 8), got shape (3, 3)",
    ),
    "analyze-G": (
        lambda p, op, G: lspump.analyze(1, 2),
        LspumpTypeError,
        "G must be a LoopTransfer",
    ),
    "analyze-nl": (
        lambda p, op, G: lspump.analyze(G, "sat"),
        LspumpTypeError,
        "nonlinearity must be a Saturation",
    ),
    "analyze-grid": (
        lambda p, op, G: lspump.analyze(G, lspump.Saturation(-1e-3, 1e-3), w_min=10.0, w_max=1.0),
        LspumpError,
        "w_max must be a number > 10 rad/s, got 1.0",
    ),
    "saturation-limits": (
        lambda p, op, G: lspump.Saturation(1.0, 2.0),
        LspumpError,
        "limits must satisfy lo < 0 < hi",
    ),
    "saturation-slope": (
        lambda p, op, G: lspump.Saturation(-1.0, 1.0, k=0.0),
        LspumpError,
        "slope k must be a number > 0, got 0",
    ),
    "deadzone": (
        lambda p, op, G: lspump.DeadZone(-1.0),
        LspumpError,
        "dead zone delta must be a number > 0, got -1.0",
    ),
    "saturation-for": (
        lambda p, op, G: lspump.saturation_for("G"),
        LspumpTypeError,
        "saturation_for: G must be a LoopTransfer",
    ),
    "verify-analysis": (
        lambda p, op, G: lspump.verify("x"),
        LspumpTypeError,
        "analysis must be a DescribingFunctionAnalysis",
    ),
    "verify-perturbation": (
        lambda p, op, G: lspump.verify(
            lspump.analyze(G, lspump.saturation_for(G)), perturbation=2.0
        ),
        LspumpError,
        "perturbation must be a number in (0, 1)",
    ),
    "verify-t_end": (
        lambda p, op, G: lspump.verify(lspump.analyze(G, lspump.saturation_for(G)), t_end=-1.0),
        LspumpError,
        "t_end must be a number > 0 s, got -1",
    ),
    "compare-op": (
        lambda p, op, G: lspump.compare_linear_nonlinear("x"),
        LspumpTypeError,
        "op must be an OperatingPoint",
    ),
    "sweep-empty": (
        lambda p, op, G: lspump.sweep(p, {}),
        LspumpError,
        "needs at least one parameter",
    ),
    "sweep-unknown": (
        lambda p, op, G: lspump.sweep(p, {"bogus": [1]}),
        LspumpError,
        "unknown parameter 'bogus'",
    ),
    "sweep-absurd": (
        lambda p, op, G: lspump.sweep(p, {"beta": [1e9, 1e300]}),
        LspumpError,
        "outside the physical range",
    ),
    "sweep-no-values": (
        lambda p, op, G: lspump.sweep(p, {"beta": []}),
        LspumpError,
        "no values given for beta",
    ),
    "sweep-case": (
        lambda p, op, G: lspump.sweep(p, {"K_AG": [1]}, cases=("valve",)),
        LspumpError,
        "cases must be one of 'actuator', 'spool', got 'valve'",
    ),
    "sweep-text-values": (
        lambda p, op, G: lspump.sweep(p, {"K_AG": ["a"]}),
        LspumpTypeError,
        "values of K_AG must be numbers",
    ),
    "sweep-sim-seconds": (
        lambda p, op, G: lspump.sweep(p, {"K_AG": [1]}, sim_seconds=-1),
        LspumpError,
        "sim_seconds must be a number in (0, 60] s, got -1",
    ),
    # study
    "study-unknown": (
        lambda p, op, G: lspump.run_study("scenario9"),
        LspumpError,
        "unknown parameter set 'scenario9'",
    ),
    "study-type": (
        lambda p, op, G: lspump.run_study(5),
        LspumpError,
        "scenario must be scenario1..3",
    ),
    "study-jacobian": (
        lambda p, op, G: lspump.run_study("scenario1", jacobian="x"),
        LspumpError,
        "jacobian must be",
    ),
}


@pytest.mark.parametrize("case", sorted(CALLS))
def test_raises_lspump_error(p, op, G, case):
    fn, kind, needle = CALLS[case]
    with pytest.raises(kind) as e:
        fn(p, op, G)
    assert needle in str(e.value), str(e.value)
    assert isinstance(e.value, LspumpError)


def test_type_errors_are_type_errors_too():
    with pytest.raises(TypeError):
        lspump.simulate("thesis")
