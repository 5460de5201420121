"""Benchmark: validate a 2-minute synthetic test-bed run at 1 kHz (issue target: < 5 s), the
default (JIT-compiled for long runs) path against the interpreted CasADi path in the same run.

    python benchmarks/bench_validate.py
"""

from __future__ import annotations

import time

from lspump import parameters, validation


def main():
    data = validation.make_synthetic(duration=120.0)
    p = parameters.load("table2")
    t0 = time.perf_counter()
    base = validation.validate(p, data, jit=False)
    t_base = time.perf_counter() - t0
    t0 = time.perf_counter()
    fast = validation.validate(p, data)
    t_fast = time.perf_counter() - t0
    print(f"120 s at 1 kHz: interpreted {t_base:.2f} s, default {t_fast:.2f} s "
          f"(ratio {t_base / t_fast:.2f}x; target < 5 s: {'met' if t_fast < 5 else 'NOT met'})")
    s = fast.summary()
    print(f"RMSE I mean {s['I']['mean'] / 1e3:.1f} kPa, D mean {s['D']['mean'] / 1e3:.1f} kPa "
          f"(interpreted: {base.summary()['I']['mean'] / 1e3:.1f} kPa)")


if __name__ == "__main__":
    main()
