"""Benchmark: the three example notebooks run top to bottom in a real IPython kernel (nbclient),
against an empty notebook on a fresh kernel measured in the same run (the kernel's start-up:
what no notebook can go below). Target: the three together under 2 minutes. Their content is
tested by tests/test_notebooks.py; the clock lives here.

    python benchmarks/bench_notebooks.py
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
NOTEBOOKS = ("scenario_study.ipynb", "validation_calibration.ipynb", "design_sweep.ipynb")
TARGET_S = 120.0


def run(nb) -> float:
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        NotebookClient(
            nb, timeout=240, kernel_name="python3", resources={"metadata": {"path": d}}
        ).execute()
        return time.perf_counter() - t0


def main():
    empty = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("pass")])
    t_empty = run(empty)
    times = {n: run(nbformat.read(EXAMPLES / n, as_version=4)) for n in NOTEBOOKS}
    total = sum(times.values())
    print(f"empty notebook (kernel start-up): {t_empty:.1f} s")
    for n, t in times.items():
        print(f"{n}: {t:.1f} s ({t / t_empty:.1f}x the empty notebook)")
    verdict = "met" if total < TARGET_S else "MISSED"
    print(f"total {total:.1f} s (target < {TARGET_S:.0f} s: {verdict})")


if __name__ == "__main__":
    main()
