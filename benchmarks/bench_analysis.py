"""Benchmark: one full describing-function analysis of a design (trim, exact Jacobian, G(s),
intersections, verdicts), warm, against a plain approach measured in the same run: SciPy
fsolve on the plain-Python RHS (finite-difference Jacobian), central-difference
linearization, python-control's describing_function_response on a grid. Issue target:
under 20 ms per design.

    python benchmarks/bench_analysis.py
"""

from __future__ import annotations

import time

import control
import numpy as np
from scipy.optimize import fsolve

from lspump.model import equations as model
from lspump.model import sets as parameters
from lspump.solve import operating_point
from lspump.stability import describing, loop


def baseline(p, x_guess):
    c = list(model.constants(p))
    u = list(model.default_inputs(p))
    S = np.array([1e6, 1e6, 1e6, 1e-4, 1e-2, 1e-3, 1e-2, 1.0])
    x = (
        fsolve(
            lambda z: (
                np.array(model.rhs_float(z * S, u, c))
                / np.array([1e9, 1e9, 1e9, 1e-1, 1e4, 1e-1, 1e2, 1e1])
            ),
            x_guess / S,
            xtol=1e-12,
        )
        * S
    )
    J = np.zeros((8, 8))
    for j in range(8):
        h = 1e-6 * S[j]
        e = np.zeros(8)
        e[j] = h
        J[:, j] = (
            np.array(model.rhs_float(x + e, u, c)) - np.array(model.rhs_float(x - e, u, c))
        ) / (2 * h)
    A = J.copy()
    B = np.zeros((8, 1))
    B[1, 0], A[1, 3] = J[1, 3], 0.0
    C = np.zeros((1, 8))
    C[0, 3] = 1
    H = -control.tf(control.ss(A, B, C, 0))
    a = 1e-3
    resp = control.describing_function_response(
        H,
        control.saturation_nonlinearity(a),
        np.geomspace(a * 1.001, a * 50, 200),
        np.geomspace(1, 1e4, 2000),
        refine=True,
    )
    return resp.intersections


def main():
    p = parameters.load("thesis-scenario2")
    x0 = operating_point.trim(p).state

    def lspump_once(pp):
        op = operating_point.trim(pp)
        G = loop.loop_transfer(op, "spool")
        return describing.analyze(G, describing.saturation_for(G)).intersections

    lspump_once(p)
    baseline(p, x0 * 1.01)
    n = 20
    t0 = time.perf_counter()
    for _ in range(n):
        lspump_once(p)
    t_l = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for _ in range(3):
        baseline(p, x0 * 1.01)
    t_b = (time.perf_counter() - t0) / 3
    print(
        f"DF analysis per design, warm: lspump {t_l * 1e3:.1f} ms, plain approach "
        f"{t_b * 1e3:.1f} ms, ratio {t_b / t_l:.1f}x (target < 20 ms)"
    )
    # a screening sweep: margin x control-area grid
    grid = [(m, a) for m in np.linspace(1.6e6, 2.6e6, 10) for a in np.linspace(0.25, 1.0, 10)]
    t0 = time.perf_counter()
    for m, a in grid:
        try:
            lspump_once(p.replace(margin=m, area_factor_control=a))
        except Exception:  # noqa: BLE001 - designs without a linear range count as screened
            pass
    dt = time.perf_counter() - t0
    print(
        f"screening sweep: {len(grid)} designs in {dt:.2f} s = {len(grid) / dt * 60:.0f} "
        "designs per minute"
    )


if __name__ == "__main__":
    main()
