"""Benchmark: design campaigns against the speed targets of issue 10, baselines measured in the
same run on the same machine.

1. a 10,000-design ``eig`` + ``df`` screen (thesis, K_AG x margin, 100 x 100): the campaign on
   a local Dask cluster (one worker per core) against the sequential sweep of before
   (trim + the full describing-function analysis of both cases, one design after another in
   one process). Target: <= 20 s wall (the sequential sweep: 101 s when the issue was written).
2. scaling from 1 to 2 local Dask workers on the same campaign (target >= 1.8x);
3. Dask against a plain process pool on the same chunks (target: Dask's overhead < 10 %);
4. 1,000 designs with a 6 s nonlinear verification each (``eig`` + ``df`` + ``sim``; the
   4-key screen's box, a mix of stable and hunting designs), target <= 60 s wall;
5. memory: peak RSS of this process and its workers for 2,000 and 10,000 designs (flat).

    python benchmarks/bench_campaign.py            # everything (about 6 minutes on 2 cores)
    python benchmarks/bench_campaign.py --quick    # the sequential baseline on 1 in 10 designs

The machine is shared: the load average before each step is printed beside the numbers; CPU
seconds of the sequential baseline are printed too.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

SCREEN = """[campaign]
name = "bench: 10,000-design screen"
params = "thesis"
sampler = "grid"
levels = ["eig", "df"]
[vary]
K_AG = {{ low = 1, high = 30, n = {nk}, scale = "log" }}
margin = {{ low = "16bar", high = "26bar", n = {nm} }}
"""

VERIFY = """[campaign]
name = "bench: 1,000 designs with 6 s verification"
params = "thesis"
sampler = "lhs"
n = 1000
seed = 1
levels = ["eig", "df", "sim"]
[vary]
K_AG = { low = 1, high = 30, scale = "log" }
area_factor_control = { low = 0.3, high = 1.0 }
k_spool = { low = "8 N/mm", high = "34 N/mm", scale = "log" }
V_c = { low = "0.25L", high = "1L", scale = "log" }
[sim]
t_end = 6.0
"""


def load() -> str:
    return "load %.2f" % os.getloadavg()[0]


class Probe:
    """Progress callback sampling this process and its children (the workers): peak resident
    memory, and CPU seconds (user + system) per process, so that the CPU the run took is known
    even when other jobs share the machine."""

    def __init__(self):
        import psutil

        self.me = psutil.Process()
        self.peak = 0
        self.cpu0 = sum(self.me.cpu_times()[:2])
        self.cpu: dict[int, float] = {}

    def __call__(self, done, total):
        rss = self.me.memory_info().rss
        self.cpu[self.me.pid] = sum(self.me.cpu_times()[:2]) - self.cpu0
        for c in self.me.children(recursive=True):
            try:
                rss += c.memory_info().rss
                self.cpu[c.pid] = max(self.cpu.get(c.pid, 0.0), sum(c.cpu_times()[:2]))
            except Exception:  # noqa: BLE001 - a child that just ended
                pass
        self.peak = max(self.peak, rss)

    @property
    def cpu_seconds(self) -> float:
        return sum(self.cpu.values())


def timed_chunk(spec, k):
    """One chunk as a task, with the CPU seconds of the thread that ran it."""
    from lspump.campaign import evaluate_chunk

    t0 = time.thread_time()
    n = evaluate_chunk(spec, k).num_rows
    return n, time.thread_time() - t0


def same_batches(text: str, engine: str, workers: int):
    """The chunks of ``text`` mapped on an engine's backend (no store): wall time of the
    mapping once the workers are up (the first task per worker pays its imports, as in a
    campaign), and the CPU seconds inside the tasks."""
    from lspump.campaign import parse_spec
    from lspump.campaign.engine import backend

    spec = parse_spec(text)
    with backend(engine, workers) as b:
        t0 = time.perf_counter()
        out = list(
            b.imap_unordered(
                timed_chunk, [(k, (spec, k)) for k in range(spec.n_chunks)], 2 * b.workers
            )
        )
        wall = time.perf_counter() - t0
    cpu = sum(c for _, (_, c) in out)
    print(
        f"    {engine:9s}: {wall:.2f} s for {spec.n_chunks} chunks once up, {cpu:.2f} s CPU "
        f"in the tasks [{load()}]",
        flush=True,
    )
    return wall, cpu


def campaign(text: str, root: Path, name: str, **kw):
    from lspump.campaign import parse_spec, run_campaign

    d = root / name
    shutil.rmtree(d, ignore_errors=True)
    spec = parse_spec(text)
    print(
        f"  [{load()}] {name}: {spec.n_designs} designs, chunks of {spec.chunk_size} ...",
        flush=True,
    )
    probe = Probe()
    t0 = time.perf_counter()
    run = run_campaign(spec, d, progress=probe, **kw)
    wall = time.perf_counter() - t0
    print(
        f"    wall {wall:.2f} s (compute {run.compute_seconds:.2f} s) on {run.workers} "
        f"{run.engine} worker(s); CPU {probe.cpu_seconds:.1f} s in all processes, peak RSS "
        f"{probe.peak / 2**20:.0f} MB",
        flush=True,
    )
    run.probe = probe
    return run, wall


def sequential_baseline(every: int):
    """The sweep as it was: trim, then loop_transfer + analyze for both saturation cases, for
    every design, in this process."""
    import numpy as np

    from lspump.errors import LspumpError
    from lspump.model import sets
    from lspump.solve.operating_point import trim
    from lspump.stability.describing import analyze, saturation_for
    from lspump.stability.loop import loop_transfer

    base = sets.load("thesis")
    grid = [(k, m) for k in np.geomspace(1, 30, 100) for m in np.linspace(1.6e6, 2.6e6, 100)]
    grid = grid[::every]

    def one(p):
        try:
            op = trim(p)
        except LspumpError:
            return
        for case in ("actuator", "spool"):
            G = loop_transfer(op, case)
            try:
                analyze(G, saturation_for(G))
            except LspumpError:
                pass

    one(base)  # warm
    print(f"  [{load()}] sequential sweep (before this issue): {len(grid)} designs ...", flush=True)
    t0, c0 = time.perf_counter(), time.process_time()
    for k, m in grid:
        one(base.replace(K_AG=float(k), margin=float(m)))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    scale = 10000 / len(grid)
    print(
        f"    {wall:.2f} s wall, {cpu:.2f} s CPU for {len(grid)} designs"
        + (f" -> {wall * scale:.1f} s for 10,000 (x{scale:g})" if scale != 1 else ""),
        flush=True,
    )
    return wall * scale, cpu * scale


def main(argv):
    quick = "--quick" in argv
    from lspump.campaign import default_workers

    cores = default_workers()
    print(f"bench_campaign: {cores} cores, {load()}")
    root = Path(tempfile.mkdtemp(prefix="lspump-bench-campaign-"))
    try:
        base_wall, base_cpu = sequential_baseline(10 if quick else 1)
        text = SCREEN.format(nk=100, nm=100)
        r2, w2 = campaign(text, root, "dask-2", engine="dask", workers=cores)
        rp, wp = campaign(text, root, "pool-2", engine="processes", workers=cores)
        r1, w1 = campaign(text, root, "dask-1", engine="dask", workers=1)
        rs, ws = campaign(
            SCREEN.format(nk=40, nm=50), root, "dask-2-2000", engine="dask", workers=cores
        )
        rv, wv = campaign(VERIFY, root, "verify-1000", engine="dask", workers=cores)
        print(f"  [{load()}] the same chunks on both backends, alternately (3 rounds):")
        sb = {"dask": [], "processes": []}
        for _ in range(3):
            for eng in ("processes", "dask"):
                sb[eng].append(same_batches(text, eng, cores))
        c2, cp, c1 = r2.probe.cpu_seconds, rp.probe.cpu_seconds, r1.probe.cpu_seconds
        print()
        print("results (targets of issue 10); 'CPU' = CPU seconds of all processes of the run,")
        print("'ideal' = CPU / cores + start-up: the wall time on an otherwise idle machine")
        print(
            f"  10,000-design eig+df screen: {w2:.1f} s wall on {cores} Dask workers (CPU "
            f"{c2:.1f} s, ideal {c2 / cores + (w2 - r2.compute_seconds):.1f} s); sequential "
            f"sweep {base_wall:.1f} s wall, {base_cpu:.1f} s CPU: {base_wall / w2:.1f}x wall, "
            f"{base_cpu / c2:.1f}x CPU  (target <= 20 s)"
        )
        print(
            f"  1 -> {cores} Dask workers: wall {w1:.1f} -> {w2:.1f} s = {w1 / w2:.2f}x; "
            f"compute {r1.compute_seconds:.1f} -> {r2.compute_seconds:.1f} s = "
            f"{r1.compute_seconds / r2.compute_seconds:.2f}x; CPU {c1:.1f} vs {c2:.1f} s "
            f"(ideal speed-up {cores * c1 / c2:.2f}x)  (target >= 1.8x)"
        )
        print(
            f"  Dask vs process pool, same chunks: wall {w2:.2f} vs {wp:.2f} s = "
            f"{100 * (w2 / wp - 1):+.1f} %; compute {r2.compute_seconds:.2f} vs "
            f"{rp.compute_seconds:.2f} s = "
            f"{100 * (r2.compute_seconds / rp.compute_seconds - 1):+.1f} %; CPU {c2:.1f} vs "
            f"{cp:.1f} s = {100 * (c2 / cp - 1):+.1f} %  (target < 10 %)"
        )
        bw = {e: min(w for w, _ in v) for e, v in sb.items()}
        bc = {e: min(c for _, c in v) for e, v in sb.items()}
        print(
            f"  Dask vs process pool, the chunks alone (best of 3): wall {bw['dask']:.2f} vs "
            f"{bw['processes']:.2f} s = {100 * (bw['dask'] / bw['processes'] - 1):+.1f} %; CPU "
            f"in the tasks {bc['dask']:.2f} vs {bc['processes']:.2f} s = "
            f"{100 * (bc['dask'] / bc['processes'] - 1):+.1f} %"
        )
        cv = rv.probe.cpu_seconds
        print(
            f"  1,000 designs with 6 s verification: {wv:.1f} s wall (CPU {cv:.1f} s, ideal "
            f"{cv / cores + (wv - rv.compute_seconds):.1f} s)  (target <= 60 s); "
            f"{rv.summary_.get('sim_hunts', {}).get('count')} of 1000 hunt in simulation"
        )
        print(
            f"  peak RSS (this process + workers): {rs.probe.peak / 2**20:.0f} MB for 2,000 "
            f"designs, {r2.probe.peak / 2**20:.0f} MB for 10,000"
        )
        same = r2.summary_["n_unstable"] == r1.summary_["n_unstable"] == rp.summary_["n_unstable"]
        print(f"  same verdicts on every engine: {same}")
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main(sys.argv[1:])
