"""Simulation: settling on the trimmed point, fast path against the reference path, results API, inputs, errors."""

import numpy as np
import pytest
from helpers import native_or_skip

from lspump.errors import LspumpError
from lspump.model import sets as P
from lspump.model.equations import STATE_SCALE
from lspump.model.inputs import Inputs, Signal
from lspump.solve import operating_point as O
from lspump.solve.simulation import simulate
from lspump.solve.solver import Solver


@pytest.fixture(scope="module")
def thesis_run():
    return simulate(P.load("thesis"), t_end=5.0, parameter_set="thesis")


def test_thesis_from_rest_settles_on_trimmed_point(thesis_run):
    """Ch. 4.2: a 5 s run from rest reaches the operating point; tail average vs Newton."""
    res = thesis_run
    op = O.trim(res.params)
    tail = res.x[res.t >= 4.5].mean(axis=0)
    scale = np.array([STATE_SCALE[n] for n in res.state_names])
    rel = np.abs(tail - op.state) / np.maximum(np.abs(op.state), scale)
    assert rel.max() < 1e-4, dict(zip(res.state_names, rel))


def test_default_initial_state_is_ch41(thesis_run):
    x0 = thesis_run.x[0]
    assert x0[3] == pytest.approx(thesis_run.params.x_null)
    assert np.all(np.delete(x0, 3) == 0)


@pytest.mark.slow
def test_fast_matches_reference_stable_case(thesis_run):
    """Issue: stable case final state to 1e-6 relative. Positions, pressures and the motor
    speed are compared relative to their final value; the two velocities, whose final value is
    zero, relative to their peak magnitude during the run (a relative error of a zero is
    undefined)."""
    ref = simulate(P.load("thesis"), t_end=5.0, solver=Solver.reference())
    fast = thesis_run
    names = fast.state_names
    for i, n in enumerate(names):
        if n in ("x5", "x7"):
            denom = np.abs(ref.x[:, i]).max()
        else:
            denom = abs(ref.x[-1, i])
        assert abs(fast.x[-1, i] - ref.x[-1, i]) / denom < 1e-6, n


@pytest.mark.slow
@pytest.mark.parametrize("name,t_end", [("thesis-scenario2", 1.5), ("thesis-scenario3", 2.0)])
def test_fast_matches_reference_limit_cycles(name, t_end):
    """Issue: dominant frequency within 1 %, peak-to-peak within 2 % (x1, x4, x6)."""
    p = P.load(name)
    fast = simulate(p, t_end=t_end)
    ref = simulate(p, t_end=t_end, solver=Solver.reference())
    w = (t_end / 3, t_end)
    mf, mr = fast.metrics(["x1", "x4", "x6"], window=w), ref.metrics(["x1", "x4", "x6"], window=w)
    for s in ("x1", "x4", "x6"):
        fr, ff = mr[s]["dominant_frequency_hz"], mf[s]["dominant_frequency_hz"]
        assert ff == pytest.approx(fr, rel=0.01), s
        assert mf[s]["peak_to_peak"] == pytest.approx(mr[s]["peak_to_peak"], rel=0.02), s


def test_scenario3_actuator_hits_both_stops():
    res = simulate(P.load("thesis-scenario3"), t_end=3.0)
    x6 = res.signal("x6")[res.t > 1.0]
    y_max = res.params.y_max
    assert x6.min() < 1e-4 and x6.max() > y_max - 1e-4
    # penalty stops: penetration stays tiny (< 0.1 mm)
    assert x6.min() > -1e-4 and x6.max() < y_max + 1e-4


def test_result_frame_units_and_export(tmp_path, thesis_run):
    df = thesis_run.to_frame()
    assert "x1 [Pa]" in df and "x6 [m]" in df and "swash_angle [rad]" in df
    assert "margin_pressure [Pa]" in df and "pump_flow [m^3/s]" in df
    out = thesis_run.save(tmp_path / "r.parquet")
    import pandas as pd

    back = pd.read_parquet(out)
    np.testing.assert_allclose(back["x1 [Pa]"].to_numpy(), thesis_run.x[:, 0])
    thesis_run.save(tmp_path / "r.csv")
    with pytest.raises(LspumpError, match="suffix"):
        thesis_run.save(tmp_path / "r.txt")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "r.parquet"]


def test_metrics_keys_and_window(thesis_run):
    m = thesis_run.metrics()
    assert set(m) == {f"x{i}" for i in range(1, 9)} | {"swash_angle", "margin_pressure"}
    for v in m.values():
        assert set(v) == {"min", "max", "mean", "peak_to_peak", "dominant_frequency_hz"}
        assert v["min"] <= v["mean"] <= v["max"]
    with pytest.raises(LspumpError, match="window"):
        thesis_run.metrics(window=(10.0, 11.0))


def test_plot_writes_figs_16_to_20(tmp_path, thesis_run):
    figs = thesis_run.plot(tmp_path)
    assert len(figs) == 5
    assert len(list(tmp_path.glob("fig*.png"))) == 5


def test_progress_callback_monotone():
    seen = []
    simulate(P.load("thesis"), t_end=0.2, progress=lambda f, t: seen.append(f), chunks=5)
    assert seen == sorted(seen) and seen[-1] == pytest.approx(1.0) and len(seen) == 5


def test_time_varying_inputs_change_the_flow():
    p = P.load("thesis")
    op = O.trim(p)
    inp = Inputs.from_params(p, A_o=Signal.schedule([(0, p.A_o), (0.5, p.A_o), (0.6, 1.2 * p.A_o)]))
    res = simulate(p, t_end=2.0, x0=op.state, inputs=inp)
    assert res.signal("A_o")[-1] == pytest.approx(1.2 * p.A_o)
    q0, q1 = res.signal("fcv_flow")[0], res.signal("fcv_flow")[-1]
    assert q1 > 1.1 * q0  # LS pump: flow follows the FCV area at ~constant margin


def test_testbed_mode_follows_load_pressure():
    p = P.load("table2")
    t = np.array([0.0, 1.0, 1.001, 3.0])
    pl = np.array([5e6, 5e6, 8e6, 8e6])
    op = O.trim(p, np.array([p.A_o, p.omega_p, 5e6]))
    res = simulate(p, t_end=3.0, x0=op.state, inputs=Inputs.from_params(p, p_load=(t, pl)))
    assert res.x.shape[1] == 6
    late = res.t > 2.5
    # independent reference: trim (Newton on the static equations) at the new load. 1.5 s after
    # the step the slowest mode (-29.3 1/s) has decayed by e^-44: what is left is the
    # integrator's tolerance, so 1e-6 relative; the step itself moved the margin by 0.7 %.
    op8 = O.trim(p, np.array([p.A_o, p.omega_p, 8e6]))
    assert max(op8.eigenvalues.real) < -25
    m = res.signal("margin_pressure")[late]
    assert m.mean() == pytest.approx(op8.margin_pressure, rel=1e-6)
    assert np.ptp(m) < 1e-6 * op8.margin_pressure
    assert abs(op8.margin_pressure / op.margin_pressure - 1) > 5e-3


@pytest.mark.parametrize(
    "kw,msg",
    [
        ({"t_end": -1}, "t_end"),
        ({"t_end": float("nan")}, "t_end"),
        ({"dt_save": 0}, "dt_save"),
        ({"solver": "rk4"}, "solver"),
        ({"x0": [1, 2]}, "x0"),
    ],
)
def test_bad_simulation_arguments(kw, msg):
    args = {"t_end": 0.1, **kw}
    with pytest.raises(LspumpError, match=msg):
        simulate(P.load("thesis"), **args)


def _sampled_testbed_inputs(p, t_end, seed=3):
    """Test-bed inputs sampled at 1 kHz: a noisy load step 4 -> 12 MPa (the validation case)
    and a pump-speed ramp, so all three input columns vary and must stay in their place."""
    t = np.arange(int(round(t_end * 1000)) + 1) / 1000.0
    rng = np.random.default_rng(seed)
    pl = np.where(t < 0.15, 4e6, 12e6) + rng.normal(0, 45e3, t.size)
    w = p.omega_p * (1 + 0.05 * t / t_end)
    return Inputs.from_params(p, p_load=(t, pl), omega_p=(t, w))


@pytest.fixture(scope="module")
def sampled_reference():
    p = P.load("table2")
    inp = _sampled_testbed_inputs(p, 0.4)
    x0 = O.trim(p, inp.at(0.0)).state
    ref = simulate(p, t_end=0.4, x0=x0, inputs=inp, solver=Solver.reference(1e-8, 1e-8))
    return p, inp, x0, ref


@pytest.mark.slow
@pytest.mark.parametrize("jit", [True, False])
def test_fast_matches_reference_with_sampled_inputs(sampled_reference, jit):
    """Sampled data drive both fast paths through linear interpolation inside the right-hand
    side (native: in C; CasADi: a 'linear' interpolant), with no CVODES restart at output
    points: same trajectory as the reference path, which interpolates the same samples with
    np.interp. The fast path runs at 1e-10 so that the difference is the reference's own error
    at 1e-8 (measured 6e-6 of the spool velocity's peak, < 1.3e-6 of every other state's):
    bound 1e-5 of each state's peak."""
    if jit:
        native_or_skip()
    p, inp, x0, ref = sampled_reference
    integrator = "native" if jit else "casadi"
    fast = simulate(
        p, t_end=0.4, x0=x0, inputs=inp, solver=Solver(integrator, rtol=1e-10, atol=1e-10)
    )
    assert fast.solver["integrator"] == integrator
    np.testing.assert_array_equal(fast.u, inp.at(fast.t))
    scale = np.array([STATE_SCALE[n] for n in fast.state_names])
    peak = np.maximum(np.abs(ref.x).max(axis=0), scale)
    err = (np.abs(fast.x - ref.x) / peak).max(axis=0)
    assert err.max() < 1e-5, dict(zip(fast.state_names, err))
    # the load step moved the pump: discharge pressure follows the load plus the margin
    assert fast.x[-1, 0] > 12e6 + 2e6


@pytest.mark.parametrize("jit", [True, False])
def test_solver_failure_is_a_clear_error(jit):
    """A step budget that cannot cover the run is a SolverError naming where and why."""
    from lspump.errors import SolverError

    if jit:
        native_or_skip()
    with pytest.raises(SolverError, match=r"failed between t = 0 s and .*(max_steps|steps)"):
        simulate(
            P.load("thesis-scenario2"),
            t_end=0.5,
            solver=Solver("native" if jit else "casadi", max_steps=50),
        )
