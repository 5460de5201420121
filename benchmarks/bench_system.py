"""Benchmark: the component model (issue 17, "Speed") against the landed main, in ONE run.

Both sides run the same workloads, each in its own subprocess with ``PYTHONPATH`` set to its
``src/`` (the baseline extracted read-only with ``git archive REF src``; the working tree as it
is) and the same interpreter and venv, pinned to one core, with the native cache in a fresh
temporary ``LSPUMP_CACHE_DIR``; ``--rounds`` pairs of workers run alternately (B A, A B, ...)
and their samples are pooled:

1. the thesis's circuits (set ``thesis``: motor load, set ``table2``: test bed): model build
   (first compile: the CasADi model, then the native C driver), a 5 s simulation from rest on
   the native path and on the CasADi path, and the CasADi ``f`` and ``jac_x`` cost per call at
   the end state of that run. Checks that both sides compute the same thing: the end states,
   the step counts, ``f`` at that state and the instruction counts of ``f`` and ``jac_x``;
2. ``lspump system show FILE`` wall time (a fresh ``lspump`` process on
   ``examples/systems/excavator.toml``; when the subcommand does not exist yet:
   ``system_for(structure)`` + ``System.describe()`` in a fresh process, marked), next to the
   CLI's start-up (``lspump --help``) of both sides;
3. the excavator example (``examples/systems/excavator.toml`` over its work cycle
   ``excavator_cycle.toml``, from the trim at t = 0; when the file is absent or does not load,
   an equivalent circuit built here from the registered component types, or a stand-in of the
   same size, or the row skipped with the reason) on the native path (target < 3 s on one core)
   and on the CasADi path.

Columns: medians of ``--repeats`` (>= 5) x ``--rounds``; ratio = after / before (< 1: faster)
of the median wall times, of the fastest samples (min) and of the median CPU times (process +
children: the least disturbed when other work shares the machine). The table is printed;
``--json PATH`` writes every sample. No timing is asserted anywhere (tests do not time).

    python benchmarks/bench_system.py
    python benchmarks/bench_system.py --baseline 62e0e23 --repeats 7 --json bench_system.json
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_BASELINE = "62e0e23"
SETS = ("thesis", "table2")
EXCAVATOR = ROOT / "examples" / "systems" / "excavator.toml"
EXCAVATOR_CYCLE = ROOT / "examples" / "systems" / "excavator_cycle.toml"
CLI = "from lspump.cli import main; main()"
ONE_THREAD = {
    k: "1"
    for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS")
}


# --------------------------------------------------------------------------- worker side
# Runs inside the subprocess of one side: only the standard library, NumPy and that side's
# lspump, written against both APIs (``load_model`` before, ``model_key`` after).


def _pin(core: int) -> None:
    if hasattr(os, "sched_setaffinity"):
        try:
            os.sched_setaffinity(0, {core})
        except OSError:
            pass


def _med(xs):
    return statistics.median(xs)


def _clear_caches() -> None:
    """Forget every compiled model of this process (the first-compile measurement)."""
    from lspump.model import equations as model
    from lspump.solve import native, simulation

    model.compiled.cache_clear()
    native._LIBS.clear()
    simulation._INTEGRATORS.clear()
    try:
        from lspump.model import system

        system._system.cache_clear()
    except ImportError:  # the baseline has no component model
        pass


def _key(p):
    return getattr(p, "model_key", p.load_model)


def _cpu() -> float:
    """CPU seconds of this process and its finished children (the C compiler)."""
    t = os.times()  # children: 10 ms ticks; this process: process_time's fine clock
    return time.process_time() + t.children_user + t.children_system


_LAST_CPU = [0.0]


def _timed(fn):
    """(wall time [s], fn()); the CPU time [s] of the call is left in ``_LAST_CPU[0]``."""
    c0, t0 = _cpu(), time.perf_counter()
    out = fn()
    wall = time.perf_counter() - t0
    _LAST_CPU[0] = _cpu() - c0
    return wall, out


def _per_call(fn, n: int, repeats: int) -> tuple[list[float], list[float]]:
    """``repeats`` samples of the mean wall and CPU time [s] of one call of ``fn`` (``n``
    calls each)."""
    fn()
    out, cpu = [], []
    for _ in range(repeats):
        c0, t0 = _cpu(), time.perf_counter()
        for _ in range(n):
            fn()
        out.append((time.perf_counter() - t0) / n)
        cpu.append((_cpu() - c0) / n)
    return out, cpu


def _bench_set(name: str, repeats: int, t_end: float, n_calls: int) -> dict:
    import numpy as np

    from lspump.model import equations as model
    from lspump.model import sets
    from lspump.solve import native
    from lspump.solve.simulation import simulate
    from lspump.solve.solver import Solver

    p = sets.load(name)
    p = getattr(p, "params", p)
    key = _key(p)
    casadi_build, native_build, build_cpu = [], [], []
    home = os.environ.get("LSPUMP_CACHE_DIR")  # the parent's folder, removed at its end
    for _ in range(repeats):
        _clear_caches()
        os.environ["LSPUMP_CACHE_DIR"] = tempfile.mkdtemp(prefix="first-compile-", dir=home)
        tc, _ = _timed(lambda: model.compiled(key))
        cc = _LAST_CPU[0]
        tn, _ = _timed(lambda: native.library(key))
        casadi_build.append(tc)
        native_build.append(tn)
        build_cpu.append(cc + _LAST_CPU[0])
    samples = {
        "build_casadi_s": casadi_build,
        "build_native_s": native_build,
        "build_s": [a + b for a, b in zip(casadi_build, native_build)],
        "cpu_build_s": build_cpu,
    }
    row = {"set": name, "n_x": len(model.state_names(p)), "samples": samples}
    for integ in ("native", "casadi"):
        solver = Solver(integ)
        res = simulate(p, t_end=t_end, solver=solver)  # warm: the integrator built once
        walls, cpus, steps = [], [], None
        for _ in range(repeats):
            dt, res = _timed(lambda s=solver: simulate(p, t_end=t_end, solver=s))
            walls.append(dt)
            cpus.append(_LAST_CPU[0])
            steps = res.solver.get("steps")
        samples[f"sim_{integ}_s"] = walls
        samples[f"cpu_sim_{integ}_s"] = cpus
        row[f"steps_{integ}"] = steps
        row[f"integrator_{integ}"] = res.solver.get("integrator")
        row[f"x_end_{integ}"] = dict(zip(model.state_names(p), map(float, res.x[-1])))
    m = model.compiled(key)
    x = np.asarray(res.x[-1], dtype=float)
    u = np.asarray(model.default_inputs(p), dtype=float)
    c = np.asarray(model.constants(p), dtype=float)
    for k, fn in (("f", m.f), ("jac", m.jac_x)):
        wall, cpu = _per_call(lambda fn=fn: fn(x, u, c), n_calls, repeats)
        samples[f"{k}_us"] = [1e6 * v for v in wall]
        samples[f"cpu_{k}_us"] = [1e6 * v for v in cpu]
    row.update({k: _med(v) for k, v in samples.items()})
    row["f_instructions"] = m.f.n_instructions()  # deterministic: the size of the expression
    row["jac_instructions"] = m.jac_x.n_instructions()
    row["f_end"] = dict(zip(model.state_names(p), map(float, np.asarray(m.f(x, u, c)).ravel())))
    row["scale"] = dict(zip(model.state_names(p), map(float, model.state_scale(key))))
    return row


def _ensure_component_modules() -> None:
    """Import the component modules other helpers write (they register their types), if any."""
    import importlib
    import pkgutil

    from lspump.model import components

    for mod in pkgutil.iter_modules(components.__path__):
        try:
            importlib.import_module(f"{components.__name__}.{mod.name}")
        except Exception:  # noqa: BLE001  (a module being written: its types stay missing)
            pass


def _value(spec) -> float:
    """A required parameter's value for the equivalent circuit: the middle of its typical
    range (geometric for a positive range)."""
    lo, hi = spec.typical
    if lo > 0 and hi > 0:
        return math.sqrt(lo * hi)
    return 0.5 * (lo + hi)


#: The excavator's consumers for the equivalent circuit (a 14-20 t machine, engineering
#: judgement): (section name, load type, values [SI]); the metering area is the lever input
#: NAME.area, pre-compensated sections (the classic LS valve block).
_CONSUMERS = (
    (
        "boom",
        "cylinder",
        {"area": 4e-5, "bore": 0.12, "rod": 0.085, "stroke": 1.2, "mass": 2000.0, "force": 6e4},
    ),
    (
        "arm",
        "cylinder",
        {"area": 3e-5, "bore": 0.115, "rod": 0.08, "stroke": 1.4, "mass": 1200.0, "force": 3e4},
    ),
    (
        "bucket",
        "cylinder",
        {"area": 2e-5, "bore": 0.1, "rod": 0.07, "stroke": 1.0, "mass": 800.0, "force": 1.5e4},
    ),
    ("swing", "motor", {"area": 2e-5, "V_m": 16e-6, "J_m": 0.5, "b_m": 0.5}),
)
_SECTION_OPTS = {"area_input": True, "compensator": "pre"}


def _spec(typ: str, name: str, ports: dict, options: dict | None = None, values=None):
    """A ComponentSpec of a registered type: the options the class knows, every parameter at
    ``values`` [SI], else its default, else (required) the middle of its typical range."""
    from lspump.model.components.base import COMPONENT_TYPES, ComponentSpec

    cls = COMPONENT_TYPES[typ]
    known = {o.key for o in getattr(cls, "options", ())}
    opts = {k: v for k, v in (options or {}).items() if k in known}
    inst = cls(name, opts, ports)  # a section's keys depend on its load option
    values = values or {}
    vals = tuple(
        (
            ps.key,
            float(values[ps.key])
            if ps.key in values
            else float(ps.default)
            if ps.default is not None
            else _value(ps),
        )
        for ps in inst.parameters
    )
    return ComponentSpec(typ, name, tuple(sorted(opts.items())), tuple(sorted(ports.items())), vals)


#: Values [SI] of the lines for the equivalent circuit (a mid-size excavator: relief at 35 MPa,
#: a 2 m 3/4" hose, a 3 m 6 mm LS line with a 0.8 mm damping nozzle and a 0.5 mm bleed).
_RELIEF = {"cracking_pressure": 35e6}
_HOSE = {"length": 2.0, "inner_diameter": 0.019}
_HOSE_OPTS = {"segments": 4, "inertance": True}
_LSL = {
    "length": 3.0,
    "inner_diameter": 0.006,
    "volume": 3.0 * math.pi / 4 * 0.006**2,
    "nozzle_diameter": 0.8e-3,
    "bleed_diameter": 0.5e-3,
}


def _equivalent_circuit(p):
    """An excavator-like circuit from the registered types (the wiring conventions of docs/components.md):
    relief, hose to the valve block, four sections (three cylinders and the swing motor),
    the shuttle network and an LS line. Without section/shuttle types: a stand-in of about the
    same size (the thesis's motor circuit behind a relief, a 4-segment hose with inertance and
    a 4-segment LS line). Returns (params, label); raises RuntimeError naming what is missing."""
    import dataclasses

    from lspump.model.components.base import COMPONENT_TYPES, ComponentSpec
    from lspump.model.system import Circuit

    _ensure_component_modules()
    lines = [t for t in ("relief", "hose", "ls_line") if t not in COMPONENT_TYPES]
    if lines:
        raise RuntimeError(
            f"no excavator.toml and component types {', '.join(lines)} not registered "
            f"(registered: {', '.join(sorted(COMPONENT_TYPES))})"
        )
    pump_ls = (("C", "C"), ("LS", "LS"), ("P", "P"), ("X", "C"))
    comps = [
        ComponentSpec("pump", "pump", (), pump_ls, ()),
        _spec("relief", "relief", {"a": "P", "b": "T"}, values=_RELIEF),
        _spec("hose", "hose", {"a": "P", "b": "VB"}, _HOSE_OPTS, _HOSE),
    ]
    missing = [t for t in ("section", "shuttle") if t not in COMPONENT_TYPES]
    if not missing:
        for name, load, vals in _CONSUMERS:
            opts = {"load": load, **_SECTION_OPTS}
            comps.append(_spec("section", name, {"in": "VB"}, opts, vals))
        ins = {f"in{i + 1}": f"{n}.LS" for i, (n, _, _) in enumerate(_CONSUMERS)}
        comps.append(
            _spec("shuttle", "shuttle", {**ins, "out": "LSH"}, {"inputs": len(_CONSUMERS)})
        )
        comps.append(_spec("ls_line", "ls_line", {"a": "LSH", "b": "LS"}, {"segments": 2}, _LSL))
        label = "equivalent circuit built in bench_system.py"
    else:
        thesis = (("thesis", True),)
        comps += [
            ComponentSpec("fcv", "fcv", (), (("a", "VB"), ("b", "L")), ()),
            ComponentSpec("motor", "motor", thesis, (("a", "L"),), ()),
            _spec("ls_line", "ls_line", {"a": "L", "b": "LS"}, {"segments": 4}, _LSL),
        ]
        label = (
            f"STAND-IN, not the excavator (types {', '.join(missing)} not registered): thesis "
            "motor circuit + relief + 4-segment hose with inertance + 4-segment LS line"
        )
    return dataclasses.replace(p, circuit=Circuit(tuple(comps), source="bench_system.py")), label


def _work_cycle(p, t_end: float):
    """A lever work cycle: each lever (the sections' metering-area inputs ``NAME.area``, or the
    FCV area ``A_o`` of a circuit without sections) ramps in 0.3 s from 10 % to 100 % of its
    default, holds, and ramps back, in its own staggered window; the rest stay constant."""
    from lspump.model.inputs import Inputs, Signal

    sysm = p.system
    base = Inputs.from_params(p)
    used = set(getattr(sysm, "used_inputs", sysm.input_names))
    cands = [(n, float(base.signal(n)(0.0))) for n in base.names if n in used]
    levers = [(n, v) for n, v in cands if n.endswith(".area") and v != 0.0]
    cands = levers or [(n, v) for n, v in cands if n == "A_o" and v != 0.0]
    w = min(3.0, 0.4 * t_end)
    over = {}
    for k, (n, v) in enumerate(cands):
        t_on = 0.5 + k * (t_end - 1.0 - w) / max(len(cands) - 1, 1)
        pts = [(0.0, 0.1 * v), (t_on, 0.1 * v), (t_on + 0.3, v), (t_on + w - 0.3, v)]
        pts += [(t_on + w, 0.1 * v), (t_end, 0.1 * v)]
        over[n] = Signal.schedule(pts, name=n)
    info = {"inputs": list(base.names), "varied": sorted(over), "n_u": sysm.n_u}
    return Inputs.from_params(p, **over), info


def _signals(inputs):
    return [inputs.signal(n) for n in inputs.names]


def _read_cycle_inputs(p, path: Path):
    """The ``[inputs."NAME"]`` schedules (``unit``, ``points``) and the ``[[phase]]`` end of a
    work-cycle file as Inputs of ``p`` (for a cycle reader that does not know component
    inputs yet). Returns (inputs, duration [s])."""
    import tomllib

    from lspump.model.inputs import Inputs, Signal
    from lspump.units import parse_quantity, to_si

    doc = tomllib.loads(path.read_text())
    over = {}
    for name, body in doc.get("inputs", {}).items():
        unit = body.get("unit", "")
        pts = [(float(t), to_si(float(v), unit) if unit else float(v)) for t, v in body["points"]]
        over[name] = Signal.schedule(pts, name=name)
    ends = [parse_quantity(ph["end"], "s") for ph in doc.get("phase", [])]
    return Inputs.from_params(p, **over), max(ends)


def _bench_excavator(repeats: int, t_end: float) -> dict:
    import lspump
    from lspump.model import equations as model
    from lspump.solve.simulation import simulate
    from lspump.solve.solver import Solver

    _ensure_component_modules()  # types not yet in components/__init__.py register on import
    p, why = None, "no examples/systems/excavator.toml"
    if EXCAVATOR.exists():
        try:
            p = lspump.load(str(EXCAVATOR))
            source = str(EXCAVATOR.relative_to(ROOT))
        except Exception as e:  # noqa: BLE001  (the file being written: the stand-in runs)
            why = f"{EXCAVATOR.name} does not load: {str(e).splitlines()[0][:160]}"
    if p is None:
        base = lspump.load("thesis")
        p, source = _equivalent_circuit(getattr(base, "params", base))
        source = f"{source} [{why}]"
    p = getattr(p, "params", p)
    x0, dt_save = None, 1e-3
    if source.endswith(".toml") and EXCAVATOR_CYCLE.exists():  # the example's own work cycle
        from lspump.efficiency.cycle import load_cycle
        from lspump.solve.operating_point import trim

        start = "trim"
        try:
            cyc = load_cycle(EXCAVATOR_CYCLE)
            inputs, t_end, dt_save, start = cyc.inputs(p), cyc.duration, cyc.dt, cyc.start
            how = ""
        except Exception as e:  # noqa: BLE001  (the cycle reader lacks component inputs)
            inputs, t_end = _read_cycle_inputs(p, EXCAVATOR_CYCLE)
            how = f" read by bench_system.py (load_cycle: {str(e).splitlines()[0][-80:]})"
        varied = [n for n, sig in zip(inputs.names, _signals(inputs)) if not sig.is_constant]
        info = {"inputs": list(inputs.names), "varied": varied, "n_u": p.system.n_u}
        info["cycle"] = str(EXCAVATOR_CYCLE.relative_to(ROOT)) + how
        if start == "trim":
            try:
                x0 = trim(p, inputs.at(0.0)).state
                info["start"] = "trim at t = 0"
            except Exception as e:  # noqa: BLE001  (reported; the run starts from rest)
                info["start"] = f"rest (trim failed: {type(e).__name__}: {str(e)[:120]})"
    else:
        inputs, info = _work_cycle(p, t_end)
        info["cycle"] = "staggered lever ramps (bench_system._work_cycle)"
    info.setdefault("start", "rest")
    row = {"source": source, "n_x": p.system.n_x, "t_end": t_end, **info}

    def run(solver):
        return simulate(p, t_end=t_end, x0=x0, inputs=inputs, dt_save=dt_save, solver=solver)

    _clear_caches()
    native = Solver("native")
    cold, res = _timed(lambda: run(native))
    row["cold_s"] = cold  # includes the first compile of this structure
    walls, cpus = [], []
    for _ in range(repeats):
        dt, res = _timed(lambda: run(native))
        walls.append(dt)
        cpus.append(_LAST_CPU[0])
    row.update(
        sim_s=_med(walls),
        cpu_s=_med(cpus),
        samples=walls,
        integrator=res.solver.get("integrator"),
        fallback=res.solver.get("fallback"),
        steps=res.solver.get("steps"),
        states=list(model.state_names(p)),
        x1_max_MPa=float(res.signal("x1").max() / 1e6),  # a sanity check of the run
    )
    # the CasADi path (no C compiler): the same run, its end state against the native one
    cas = Solver("casadi")
    cold, rc = _timed(lambda: run(cas))
    walls = []
    for _ in range(repeats):
        dt, rc = _timed(lambda: run(cas))
        walls.append(dt)
    S = model.state_scale(p)
    row.update(
        casadi_cold_s=cold,
        casadi_s=_med(walls),
        casadi_samples=walls,
        casadi_steps=rc.solver.get("steps"),
        dx_native_casadi=float(max(abs(res.x[-1] - rc.x[-1]) / S)),
    )
    return row


def _bench_describe(repeats: int, file: str | None) -> dict:
    """``system_for(structure)`` + ``describe()`` in this (fresh) process, caches cleared."""
    import lspump
    from lspump.model import system

    if file:
        p = getattr(lspump.load(file), "params", None)
        key = p.model_key
    else:
        key = "motor"
    walls = []
    for _ in range(repeats):
        system._system.cache_clear()
        dt, _ = _timed(lambda: system.system_for(key).describe())
        walls.append(dt)
    return {"describe_s": _med(walls)}


def worker(cfg: dict) -> dict:
    _pin(cfg["core"])
    import lspump

    where = Path(lspump.__file__).resolve()
    if Path(cfg["src"]).resolve() not in where.parents:
        raise SystemExit(f"worker imported {where}, not the side's {cfg['src']}")
    out: dict = {"lspump": str(where.parent), "version": getattr(lspump, "__version__", "?")}
    if cfg["task"] == "describe":
        out.update(_bench_describe(cfg["repeats"], cfg.get("file")))
        return out
    out["sets"] = [_bench_set(n, cfg["repeats"], cfg["t_end"], cfg["calls"]) for n in SETS]
    if cfg.get("excavator"):
        try:
            out["excavator"] = _bench_excavator(cfg["repeats"], cfg["cycle"])
        except Exception as e:  # noqa: BLE001  (reported as a skipped row with the reason)
            out["excavator"] = {"skipped": f"{type(e).__name__}: {str(e).splitlines()[0][:300]}"}
    return out


# --------------------------------------------------------------------------- parent side


def _env(src: Path, cache: str) -> dict:
    env = {**os.environ, **ONE_THREAD, "PYTHONPATH": str(src), "LSPUMP_CACHE_DIR": cache}
    env.pop("PYTHONSTARTUP", None)
    return env


def _run_worker(src: Path, cfg: dict, cache: str) -> dict:
    cfg = {**cfg, "src": str(src)}
    r = subprocess.run(
        [sys.executable, str(Path(__file__).resolve()), "--worker", json.dumps(cfg)],
        env=_env(src, cache),
        capture_output=True,
        text=True,
        cwd=str(ROOT),
    )
    if r.returncode != 0:
        raise SystemExit(f"worker for {src} failed:\n{r.stderr[-3000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def _extract(ref: str, into: str) -> Path:
    """``git archive REF src`` unpacked into ``into`` (read-only: no checkout)."""
    arch = subprocess.run(
        ["git", "-C", str(ROOT), "archive", ref, "src"], capture_output=True, check=False
    )
    if arch.returncode != 0:
        raise SystemExit(f"git archive {ref} failed: {arch.stderr.decode()[-500:]}")
    subprocess.run(["tar", "-x", "-C", into], input=arch.stdout, check=True)
    return Path(into) / "src"


def _has_system_show(src: Path, cache: str) -> bool:
    r = subprocess.run(
        [sys.executable, "-c", CLI, "system", "show", "--help"],
        env=_env(src, cache),
        capture_output=True,
        text=True,
        cwd=str(ROOT),
    )
    return r.returncode == 0


def _cli_wall(src: Path, args: list[str], repeats: int, core: int, cache: str) -> dict:
    """Wall and CPU times [s] of ``lspump ARGS`` in fresh processes pinned to ``core`` (one
    unmeasured run first), and the worst exit code."""
    pin = ["taskset", "-c", str(core)] if _which("taskset") else []
    cmd = [*pin, sys.executable, "-c", CLI, *args]
    kw = {"env": _env(src, cache), "capture_output": True, "cwd": str(ROOT)}
    subprocess.run(cmd, **kw)
    walls, cpus, rc, err = [], [], 0, ""
    for _ in range(repeats):
        c0 = os.times()
        t0 = time.perf_counter()
        r = subprocess.run(cmd, **kw)
        walls.append(time.perf_counter() - t0)
        c1 = os.times()
        cpus.append(c1.children_user + c1.children_system - c0.children_user - c0.children_system)
        if r.returncode:
            rc, err = r.returncode, r.stderr.decode()[-300:]
    out = {"wall_s": statistics.median(walls), "cpu_s": statistics.median(cpus)}
    out.update(walls=walls, cpus=cpus, rc=rc)
    if rc:
        out["stderr"] = err
    return out


def _system_show(src: Path, repeats: int, core: int, cache: str) -> dict:
    """Wall time of ``lspump system show FILE`` (fresh processes), or the fallback."""
    file = str(EXCAVATOR) if EXCAVATOR.exists() else None
    if file is None:  # the smallest system file: the pump set's own circuit
        file = str(Path(cache) / "thesis_system.toml")
        Path(file).write_text('[system]\npump = "thesis"\nname = "bench"\n')
    if _has_system_show(src, cache):
        row = _cli_wall(src, ["system", "show", file], repeats, core, cache)
        row["how"] = f"lspump system show {Path(file).name}"
        if row["rc"]:
            row["how"] += f" FAILED (exit {row['rc']}): {row['stderr'].splitlines()[-1][:120]}"
        return row
    # no subcommand yet: system_for + describe, in a fresh process (imports included in wall)
    cfg = {"task": "describe", "repeats": repeats, "core": core, "file": None}
    walls, inner = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = _run_worker(src, cfg, cache)
        walls.append(time.perf_counter() - t0)
        inner.append(out["describe_s"])
    return {
        "how": "no `system show` yet: system_for('motor') + describe() (process wall incl. imports)",
        "wall_s": statistics.median(walls),
        "describe_s": statistics.median(inner),
    }


def _which(name: str) -> bool:
    import shutil

    return shutil.which(name) is not None


def _pool(runs: list[dict]) -> dict:
    """One side's worker outputs merged: samples concatenated, medians recomputed."""
    out = dict(runs[0])
    out["sets"] = []
    for rows in zip(*(r["sets"] for r in runs)):
        row = dict(rows[0])
        row["samples"] = {k: [v for r in rows for v in r["samples"][k]] for k in rows[0]["samples"]}
        row.update({k: statistics.median(v) for k, v in row["samples"].items()})
        out["sets"].append(row)
    out["excavator"] = next((r["excavator"] for r in runs if "excavator" in r), None)
    return out


def _x_diff(a: dict, b: dict, scale: dict) -> float:
    """Largest |a - b| / scale over the states both have (the end states of two sides)."""
    common = [n for n in a if n in b]
    return max(abs(a[n] - b[n]) / scale.get(n, 1.0) for n in common) if common else float("nan")


def _table(before: dict, after: dict, extra: dict, args) -> list[str]:
    lines = [
        f"baseline {args.baseline} ({before['lspump']}) vs working tree ({after['lspump']}); "
        f"medians of {args.repeats} x {args.rounds} alternating rounds, one core, "
        f"ratio = after/before; load average {extra['loadavg'][0][0]:.2f} -> "
        f"{extra['loadavg'][1][0]:.2f} on {os.cpu_count()} CPUs",
        "ratio: of the median wall times; min: of the fastest samples; cpu: of the median CPU "
        "times (process + children), the least disturbed by other load on the machine",
        f"{'workload':44s} {'before':>10s} {'after':>10s} {'ratio':>6s} {'min':>6s} "
        f"{'cpu':>6s}  note",
    ]

    def row(label, b, a, unit, note="", samples=None, cpu=None):
        fmt = lambda v: "-" if v is None else f"{v:.4g} {unit}"  # noqa: E731
        ratio = f"{a / b:6.3f}" if (a is not None and b) else "     -"
        mr = cr = "-"
        if samples is not None:
            mr = f"{min(samples[1]) / min(samples[0]):.3f}"
        if cpu is not None and cpu[0]:
            cr = f"{statistics.median(cpu[1]) / statistics.median(cpu[0]):.3f}"
        lines.append(f"{label:44s} {fmt(b):>10s} {fmt(a):>10s} {ratio} {mr:>6s} {cr:>6s}  {note}")

    for sb, sa in zip(before["sets"], after["sets"]):
        n = f"{sa['set']} ({sa['n_x']} states)"
        row(
            f"{n}: build (CasADi + native cc)",
            sb["build_s"],
            sa["build_s"],
            "s",
            f"CasADi {sb['build_casadi_s']:.3f}->{sa['build_casadi_s']:.3f} s",
            (sb["samples"]["build_s"], sa["samples"]["build_s"]),
            (sb["samples"]["cpu_build_s"], sa["samples"]["cpu_build_s"]),
        )
        for integ in ("native", "casadi"):
            dx = _x_diff(sb[f"x_end_{integ}"], sa[f"x_end_{integ}"], sa["scale"])
            row(
                f"{n}: {args.t_end:g} s sim, {integ}",
                sb[f"sim_{integ}_s"],
                sa[f"sim_{integ}_s"],
                "s",
                f"steps {sb[f'steps_{integ}']}->{sa[f'steps_{integ}']}, |dx_end|/S {dx:.1e}",
                (sb["samples"][f"sim_{integ}_s"], sa["samples"][f"sim_{integ}_s"]),
                (sb["samples"][f"cpu_sim_{integ}_s"], sa["samples"][f"cpu_sim_{integ}_s"]),
            )
        df = _x_diff(sb["f_end"], sa["f_end"], {k: 1.0 for k in sa["f_end"]})
        for k, what, note in (("f", "f", f"max |df| {df:.1e}, "), ("jac", "jac_x", "")):
            row(
                f"{n}: CasADi {what} per call",
                sb[f"{k}_us"],
                sa[f"{k}_us"],
                "us",
                f"{note}instructions {sb[f'{k}_instructions']}->{sa[f'{k}_instructions']}",
                (sb["samples"][f"{k}_us"], sa["samples"][f"{k}_us"]),
                (sb["samples"][f"cpu_{k}_us"], sa["samples"][f"cpu_{k}_us"]),
            )
    hb, ha = extra["cli_help_before"], extra["cli_help_after"]
    row(
        "CLI start-up (lspump --help)",
        hb["wall_s"],
        ha["wall_s"],
        "s",
        f"CPU {hb['cpu_s']:.3f} -> {ha['cpu_s']:.3f} s",
        (hb["walls"], ha["walls"]),
        (hb["cpus"], ha["cpus"]),
    )
    s = extra["system_show"]
    cpu = f"CPU {s['cpu_s']:.3f} s; " if "cpu_s" in s else ""
    row("system show (target < 1 s)", None, s["wall_s"], "s", cpu + s["how"])
    ex = after.get("excavator")
    if ex is None:
        pass
    elif "skipped" in ex:
        lines.append(f"{'excavator 10 s work cycle (target < 3 s)':44s} skipped: {ex['skipped']}")
    else:
        row(
            f"excavator ({ex['n_x']} states), {ex['t_end']:g} s cycle (< 3 s)",
            None,
            ex["sim_s"],
            "s",
            f"CPU {ex['cpu_s']:.3f} s, {ex['integrator']}, {ex['steps']} steps, "
            f"first run {ex['cold_s']:.2f} s, "
            f"max x1 {ex['x1_max_MPa']:.1f} MPa, from {ex['start']}; {ex['source']}, "
            f"{ex['cycle']} (varied {','.join(ex['varied'])})",
        )
        row(
            f"excavator ({ex['n_x']} states), {ex['t_end']:g} s, casadi",
            None,
            ex["casadi_s"],
            "s",
            f"{ex['casadi_steps']} steps, first run {ex['casadi_cold_s']:.2f} s, "
            f"|x_end native - casadi|/S {ex['dx_native_casadi']:.1e}",
        )
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", default=DEFAULT_BASELINE, help="git ref of the 'before' side")
    ap.add_argument("--repeats", type=int, default=5, help="repeats per measurement (>= 5)")
    ap.add_argument("--t-end", type=float, default=5.0, help="thesis simulations [s]")
    ap.add_argument("--cycle", type=float, default=10.0, help="excavator work cycle [s]")
    ap.add_argument(
        "--rounds",
        type=int,
        default=3,
        help="worker pairs per side, run alternately; their samples are pooled",
    )
    ap.add_argument("--calls", type=int, default=2000, help="f / jac_x calls per repeat")
    ap.add_argument("--core", type=int, default=None, help="CPU to pin to (default: first allowed)")
    ap.add_argument("--json", default=None, help="write every number to this JSON file")
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker is not None:
        print(json.dumps(worker(json.loads(a.worker))))
        return
    if a.repeats < 5:
        ap.error("--repeats must be >= 5 (medians of at least 5 runs)")
    core = a.core
    if core is None:
        core = min(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 0
    cfg = {
        "task": "all",
        "repeats": a.repeats,
        "t_end": a.t_end,
        "cycle": a.cycle,
        "calls": a.calls,
        "core": core,
    }
    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="lspump-bench-system-") as tmp:
        base_src = _extract(a.baseline, tmp)
        cache_b = tempfile.mkdtemp(dir=tmp, prefix="cache-before-")
        cache_a = tempfile.mkdtemp(dir=tmp, prefix="cache-after-")
        runs: dict = {"before": [], "after": []}
        for r in range(a.rounds):  # alternating B A | A B | ... against drift of the machine
            order = ("before", "after") if r % 2 == 0 else ("after", "before")
            for side in order:
                src, cache = (base_src, cache_b) if side == "before" else (ROOT / "src", cache_a)
                runs[side].append(
                    _run_worker(src, {**cfg, "excavator": side == "after" and r == 0}, cache)
                )
        before, after = _pool(runs["before"]), _pool(runs["after"])
        extra = {
            "system_show": _system_show(ROOT / "src", a.repeats, core, cache_a),
            "cli_help_before": _cli_wall(base_src, ["--help"], a.repeats, core, cache_b),
            "cli_help_after": _cli_wall(ROOT / "src", ["--help"], a.repeats, core, cache_a),
            "loadavg": [load0, os.getloadavg()],
        }
    lines = _table(before, after, extra, a)
    print("\n".join(lines))
    if a.json:
        doc = {
            "baseline": a.baseline,
            "config": cfg,
            "before": before,
            "after": after,
            **extra,
            "table": lines,
        }
        Path(a.json).write_text(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main()
