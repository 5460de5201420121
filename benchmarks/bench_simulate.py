"""Benchmark: lspump's fast path against a plain-Python model integrated by SciPy LSODA,
measured in the same run (issue: >= 30x on scenarios 2 and 3, aim 100x), plus one warm trim
with eigenvalues, one warm describing-function analysis and the memory of a 60 s run.

    python benchmarks/bench_simulate.py            # 6 s from rest (the baseline takes minutes)
    python benchmarks/bench_simulate.py --t-end 1  # quicker
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

from lspump.model import equations as model
from lspump.model import sets as parameters
from lspump.model.equations import STATE_SCALE
from lspump.signals import dominant_frequency
from lspump.solve import operating_point
from lspump.solve.simulation import simulate
from lspump.solve.solver import Solver
from lspump.stability import describing, loop


def baseline(p, t_end, rtol, atol):
    """The same model written plainly in Python (model.rhs_float), solve_ivp LSODA."""
    c = list(model.constants(p))
    u = list(model.default_inputs(p))
    S = np.array([STATE_SCALE[n] for n in model.state_names(p)])
    t_eval = np.linspace(0, t_end, int(round(t_end / 1e-3)) + 1)
    t0 = time.perf_counter()
    sol = solve_ivp(
        lambda t, x: model.rhs_float(x, u, c),
        (0, t_end),
        model.initial_state(p),
        method="LSODA",
        rtol=rtol,
        atol=atol * S,
        t_eval=t_eval,
    )
    return time.perf_counter() - t0, sol.t, sol.y.T


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--t-end", type=float, default=6.0)
    ap.add_argument("--cases", default="thesis,thesis-scenario2,thesis-scenario3")
    a = ap.parse_args()
    rtol = atol = 1e-6
    print(f"cases from rest, {a.t_end} s, rtol = atol = {rtol} (scaled states)")
    print(
        "native s: the default fast path (lspump.solve.native, CVODES with stability limit "
        "detection; its one-time compile per machine in brackets); casadi s: CasADi's CVODES "
        "interface (the path without a C compiler)"
    )
    print(
        f"{'case':18s} {'baseline s':>11s} {'native s':>9s} {'ratio':>7s} {'casadi s':>9s} "
        f"{'ratio':>7s} {'f_base Hz':>10s} {'f_native Hz':>11s} {'steps nat/cas':>15s}"
    )
    for name in a.cases.split(","):
        p = parameters.load(name)
        from lspump.solve import native

        native._LIBS.clear()
        cold = simulate(p, t_end=0.01, solver=Solver("native"))  # compile (or load) the driver
        cas = simulate(p, t_end=a.t_end, solver=Solver("casadi", rtol=rtol, atol=atol))
        res = simulate(p, t_end=a.t_end, solver=Solver("native", rtol=rtol, atol=atol))
        wn, wc = res.solver["wall_seconds"], cas.solver["wall_seconds"]
        wb, tb, xb = baseline(p, a.t_end, rtol, atol)
        i6 = model.state_names(p).index("x6")
        half = tb >= a.t_end / 2
        fb = dominant_frequency(tb[half], xb[half, i6])
        mask = res.window()
        ff = dominant_frequency(res.t[mask], res.signal("x6")[mask])
        fs = lambda f: "-" if f is None else f"{f:.3f}"  # noqa: E731
        print(
            f"{name:18s} {wb:11.2f} {wn:9.3f} {wb / wn:7.1f} {wc:9.3f} {wb / wc:7.1f} "
            f"{fs(fb):>10s} {fs(ff):>11s} {res.solver['steps']:>7d}/{cas.solver['steps']:<7d}"
            f"  [compile {cold.solver['build_seconds']:.2f} s]"
        )
    p = parameters.load("thesis")
    operating_point.trim(p)
    n = 50
    t0 = time.perf_counter()
    for _ in range(n):
        operating_point.trim(p)
    print(f"trim with eigenvalues (warm): {(time.perf_counter() - t0) / n * 1e3:.2f} ms")
    p2 = parameters.load("thesis-scenario2")
    t0 = time.perf_counter()
    for _ in range(10):
        op = operating_point.trim(p2)
        G = loop.loop_transfer(op, "spool")
        describing.analyze(G, describing.saturation_for(G))
    print(
        f"full DF analysis (trim, Jacobian, G(s), intersections), warm: "
        f"{(time.perf_counter() - t0) / 10 * 1e3:.1f} ms"
    )
    code = (
        "import resource;import lspump;"
        "r=lspump.simulate(lspump.load('thesis-scenario2'),t_end=60.0,dt_save=1e-3);"
        "r.to_frame();print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)"
    )
    rss = int(
        subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True
        ).stdout.split()[-1]
    )
    base = int(
        subprocess.run(
            [
                sys.executable,
                "-c",
                "import resource,lspump.solve.simulation,pandas;"
                "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)",
            ],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.split()[-1]
    )
    print(
        f"60 s run saved at 1 kHz (+ DataFrame): peak RSS {rss / 1024:.0f} MB "
        f"(imports alone {base / 1024:.0f} MB)"
    )


if __name__ == "__main__":
    main()
