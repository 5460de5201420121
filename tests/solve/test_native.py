"""The native CVODES driver: agreement with CasADi's interface, stability limit detection, the compiled cache."""

import numpy as np
from helpers import native_or_skip

from lspump.model import sets as P
from lspump.model.equations import STATE_SCALE
from lspump.solve.simulation import simulate
from lspump.solve.solver import Solver


def test_native_and_casadi_paths_agree():
    """The native driver and CasADi's CVODES interface (different linear solvers, STALD on
    one side) integrate the same equations: at rtol 1e-9 they agree to 1e-6 of each state's
    scale on scenario 3 (both stops, valve branch switches)."""
    native_or_skip()
    p = P.load("thesis-scenario3")
    a = simulate(p, t_end=0.5, solver=Solver("casadi", rtol=1e-9, atol=1e-9))
    b = simulate(p, t_end=0.5, solver=Solver("native", rtol=1e-9, atol=1e-9))
    assert b.solver["integrator"] == "native" and a.solver["integrator"] == "casadi"
    scale = np.array([STATE_SCALE[n] for n in a.state_names])
    peak = np.maximum(np.abs(a.x).max(axis=0), scale)
    assert (np.abs(a.x - b.x) / peak).max() < 1e-6


def test_stald_no_spurious_oscillation_after_settling():
    """Once the thesis run has settled, BDF orders 3-5 are unstable for its lightly damped
    modes at the step sizes CVODES wants (lspump.native docstring); with stability limit
    detection the spool velocity stays at the reference's level (< 1e-7 m/s peak-to-peak over
    6-8 s; reference 2e-8 m/s at 4.5 s) and a settled system costs almost no steps."""
    native_or_skip()
    p = P.load("thesis")
    r8 = simulate(p, t_end=8.0)
    r4 = simulate(p, t_end=4.0, chunks=10)
    assert r8.solver["stald_order_reductions"] > 0
    tail = r8.t >= 6.0
    assert np.ptp(r8.signal("x5")[tail]) < 1e-7
    assert r8.solver["steps"] < 1.15 * r4.solver["steps"]


def test_native_library_is_cached(tmp_path, monkeypatch):
    """The compiled driver lands in the cache folder; a later process (here: an emptied
    in-memory cache) loads it instead of compiling and gets bit-identical results."""
    native_or_skip()
    from lspump.solve import native

    monkeypatch.setenv("LSPUMP_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(native, "_LIBS", {})
    p = P.load("thesis")
    a = simulate(p, t_end=0.3)
    files = list(tmp_path.glob("cvodes-native-motor-*.so"))
    assert len(files) == 1 and not list(tmp_path.glob(".build-*"))
    monkeypatch.setattr(native, "_LIBS", {})

    def no_compiler(*args, **kwargs):
        raise AssertionError("the cached library should have been loaded, not compiled")

    monkeypatch.setattr(native.subprocess, "run", no_compiler)
    b = simulate(p, t_end=0.3)
    assert b.solver["integrator"] == "native"
    np.testing.assert_array_equal(a.x, b.x)


def test_native_works_with_an_unwritable_cache(tmp_path, monkeypatch):
    """A cache folder that cannot be created only costs the compile: the run still uses the
    native driver (built in a temporary folder that is removed once loaded)."""
    native_or_skip()
    from lspump.solve import native

    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("LSPUMP_CACHE_DIR", str(blocker / "cache"))
    monkeypatch.setattr(native, "_LIBS", {})
    r = simulate(P.load("thesis"), t_end=0.1)
    assert r.solver["integrator"] == "native"
    assert blocker.is_file()
