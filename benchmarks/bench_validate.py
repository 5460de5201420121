"""Benchmark: validate a 2-minute synthetic test-bed run at 1 kHz (issue target: < 5 s).

Measured in this one run, against a baseline measured in the same run:

* baseline: CasADi's CVODES interface (``Solver("casadi")``, the path without a compiler);
* cold: the native driver (``lspump.solve.native``) with an empty cache folder (C compile of the
  model and driver included, as on a machine's first run);
* warm: the native driver in a "new process" (in-memory cache emptied) that loads the
  compiled library from the cache folder;
* CLI: ``lspump validate FILE.csv --params table2 --json`` end to end in a fresh Python
  process (interpreter start, imports, CSV read, validation, JSON), cold and warm cache;
* accuracy: the default tolerance (1e-4) against the same validation at 1e-7.

    python benchmarks/bench_validate.py
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from lspump.model import sets as parameters
from lspump.solve import native
from lspump.solve.solver import Solver
from lspump.testbed.metrics import validate
from lspump.testbed.synthetic import make_synthetic, write_synthetic


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def main():
    tmp = Path(tempfile.mkdtemp(prefix="lspump-bench-"))
    os.environ["LSPUMP_CACHE_DIR"] = str(tmp / "data-cache")
    data = make_synthetic(duration=120.0)
    csv = write_synthetic(tmp / "synthetic_dynamic_120s.csv", data)
    p = parameters.load("table2")
    t_base, base = _timed(lambda: validate(p, data, solver=Solver("casadi", rtol=1e-4, atol=1e-4)))
    os.environ["LSPUMP_CACHE_DIR"] = str(tmp / "cache")  # empty: the next run compiles
    native._LIBS.clear()
    t_cold, cold = _timed(lambda: validate(p, data))
    native._LIBS.clear()
    t_warm, warm = _timed(lambda: validate(p, data))
    steps = warm.sim.info["steps"]
    print(f"120 s at 1 kHz ({data.n} samples), {steps} CVODES steps:")
    print(f"  CasADi CVODES (baseline) {t_base:6.2f} s  ({base.sim.info['steps']} steps)")
    print(
        f"  native, cold cache     {t_cold:6.2f} s  ({t_base / t_cold:.2f}x, compile "
        f"{cold.sim.info.get('build_seconds', 0):.2f} s)  "
        f"target < 5 s: {'met' if t_cold < 5 else 'NOT met'}"
    )
    print(
        f"  native, warm cache     {t_warm:6.2f} s  ({t_base / t_warm:.2f}x)  "
        f"target < 5 s: {'met' if t_warm < 5 else 'NOT met'}"
    )
    for label, fresh in (("cold", True), ("warm", False)):
        env = dict(os.environ, LSPUMP_CACHE_DIR=str(tmp / ("cli-cache" if fresh else "cache")))
        cmd = [
            sys.executable,
            "-c",
            "from lspump.cli import main; main()",
            "validate",
            str(csv),
            "--params",
            "table2",
            "--json",
        ]
        t_cli, r = _timed(
            lambda c=cmd, e=env: subprocess.run(c, env=e, capture_output=True, text=True)
        )
        ok = "ok" if r.returncode == 0 else f"FAILED rc={r.returncode}: {r.stderr[-300:]}"
        print(f"  CLI end to end, {label:4s}  {t_cli:6.2f} s  ({ok})")
    # accuracy of the default tolerance (1e-4): the same validation at 1e-7
    t_tight, tight = _timed(lambda: validate(p, data, solver=Solver(rtol=1e-7, atol=1e-7)))
    d_set = abs(warm.rmse_sets - tight.rmse_sets).max()
    d_x1 = abs(warm.sim.discharge_pressure - tight.sim.discharge_pressure).max()
    print(
        f"  accuracy vs rtol 1e-7 ({t_tight:.1f} s, {tight.sim.info['steps']} steps): per-set "
        f"RMSE within {d_set:.1f} Pa, discharge pressure within {d_x1:.0f} Pa"
    )
    s = warm.rmse_summary()
    b = base.rmse_summary()
    print(
        f"RMSE I/D mean {s['I']['mean'] / 1e3:.2f}/{s['D']['mean'] / 1e3:.2f} kPa "
        f"(CasADi path {b['I']['mean'] / 1e3:.2f}/{b['D']['mean'] / 1e3:.2f}, "
        f"cold {cold.rmse_summary()['I']['mean'] / 1e3:.2f}/{cold.rmse_summary()['D']['mean'] / 1e3:.2f})"
    )


if __name__ == "__main__":
    main()
