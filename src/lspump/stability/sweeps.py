"""Design sweeps: stability and describing-function verdicts over a grid of parameters.

The thesis changed one piston area at a time by hand (Ch. 6) and proposed root-locus studies
over spool diameter, spring rates, FCV area and leakage as future work (Ch. 8). A sweep runs
the whole analysis (trim, eigenvalues of the exact Jacobian, G(s) and intersections for both
saturation cases) for every point of a grid, about 15 ms per design, and returns a table, a
stability map (2-D grids) or a root locus (1-D grids).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import numpy as np

from ..errors import LspumpError, LspumpTypeError, NoEquilibriumError, SolverError
from ..model import equations as model
from ..model.parameters import Parameters, check_key
from ..model.sets import ParameterSet, as_params
from ..results import Result
from ..solve.operating_point import trim
from ..solve.simulation import simulate
from ..solve.solver import Solver, as_solver
from ..units import parse_quantity
from .describing import analyze, saturation_for
from .loop import loop_transfer
from .verification import measure

__all__ = ["parse_range", "parse_ranges", "SweepResult", "sweep"]


def parse_range(spec: str) -> tuple[str, np.ndarray]:
    """``KEY=START:STOP:N`` (linear) or ``KEY=START:STOP:N:log``; values may carry units
    (``margin=18bar:26bar:9``)."""
    if "=" not in spec:
        raise LspumpError(f"--vary {spec!r}: expected KEY=START:STOP:N")
    key, rng = spec.split("=", 1)
    key = key.strip()
    f = check_key(key)
    parts = rng.split(":")
    if len(parts) not in (3, 4):
        raise LspumpError(f"--vary {spec!r}: expected KEY=START:STOP:N[:log]")
    unit = f.metadata["unit"] or None
    a = parse_quantity(parts[0], unit, what=f"--vary {key}")
    b = parse_quantity(parts[1], unit, what=f"--vary {key}")
    try:
        n = int(parts[2])
    except ValueError:
        raise LspumpError(f"--vary {spec!r}: N must be an integer, got {parts[2]!r}") from None
    if not 1 <= n <= 10000:
        raise LspumpError(f"--vary {spec!r}: N must be in 1..10000")
    if n > 1 and a == b:
        raise LspumpError(f"--vary {spec!r}: START equals STOP; use N = 1 or a range")
    if len(parts) == 4:
        if parts[3] != "log":
            raise LspumpError(f"--vary {spec!r}: the 4th field may only be 'log'")
        if a <= 0 or b <= 0:
            raise LspumpError(f"--vary {spec!r}: a log range needs positive ends")
        return key, np.geomspace(a, b, n)
    return key, np.linspace(a, b, n)


def parse_ranges(specs: Sequence[str], max_keys: int | None = None) -> dict[str, np.ndarray]:
    """Several ``--vary`` specs as ``{key: values}``; a key given twice is an error."""
    grid: dict[str, np.ndarray] = {}
    for spec in specs:
        k, v = parse_range(spec)
        if k in grid:
            raise LspumpError(f"--vary: {k} is given twice; vary each key once")
        grid[k] = v
    if max_keys is not None and len(grid) > max_keys:
        raise LspumpError(f"--vary: at most {max_keys} keys, got {len(grid)}")
    return grid


@dataclass
class SweepResult(Result):
    """One row per design; eigenvalues kept for root loci."""

    keys: tuple[str, ...]
    rows: list[dict]
    eigenvalues: list[np.ndarray | None]

    @property
    def units(self) -> dict[str, str]:
        return {k: check_key(k).metadata["unit"] for k in self.keys}

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame(self.rows)

    def to_dict(self) -> dict:
        """The ``lspump sweep --json`` contract."""
        return {"keys": list(self.keys), "rows": self.rows}

    def summary(self) -> str:
        n = len(self.rows)
        n_op = sum(r["branch"] is not None for r in self.rows)
        n_st = sum(bool(r["stable"]) for r in self.rows)
        return (f"sweep over {', '.join(self.keys)}: {n} designs, {n_op} with an operating "
                f"point, {n_st} stable, {n_op - n_st} unstable")

    def plot(self, color: str = "max_real_eig"):
        """A stability map (two keys) or a root locus (one key)."""
        return self.plot_map(color) if len(self.keys) == 2 else self.plot_root_locus()

    def plot_map(self, color: str = "max_real_eig"):
        """2-D stability map: ``color`` over the two swept keys, the boundary in black."""
        from ..plotting.stability import plot_stability_map

        if len(self.keys) != 2:
            raise LspumpError("a stability map needs exactly two swept keys")
        return plot_stability_map(self, color)

    def plot_root_locus(self):
        """Eigenvalues of every design of a 1-D sweep, coloured by the swept value."""
        from ..plotting.stability import plot_root_locus

        if len(self.keys) != 1:
            raise LspumpError("a root locus needs exactly one swept key")
        return plot_root_locus(self)


def _design_row(p: Parameters, cases: Sequence[str], sim_seconds: float | None = None,
                solver: Solver | None = None) -> tuple[dict, np.ndarray | None]:
    row: dict = {}
    try:
        op = trim(p)
    except (NoEquilibriumError, SolverError) as e:
        row.update(branch=None, stable=False, max_real_eig=math.nan, unstable_hz=None,
                   note=str(e)[:200])
        return row, None
    ev = op.eigenvalues
    unst = ev[(ev.real > 0) & (ev.imag > 0)]
    row.update(branch=op.branch, stable=op.stable, max_real_eig=float(ev.real.max()),
               unstable_hz=float(unst.imag[np.argmax(unst.real)] / (2 * math.pi))
               if unst.size else None, margin_pressure=op.margin_pressure, note="")
    for case in cases:
        G = loop_transfer(op, case)
        try:
            a = analyze(G, saturation_for(G))
        except LspumpError as e:
            row[f"{case}_lc_hz"] = None
            row[f"{case}_lc_amplitude"] = None
            row[f"{case}_filtering_holds"] = None
            row["note"] = (row["note"] + f" {case}: {str(e)[:80]}").strip()
            continue
        lc = [i for i in a.intersections if i.stable]
        best = max(lc, key=lambda i: i.amplitude) if lc else None
        row[f"{case}_lc_hz"] = best.frequency_hz if best else None
        row[f"{case}_lc_amplitude"] = best.amplitude if best else None
        row[f"{case}_filtering_holds"] = a.filtering["holds"]
    if sim_seconds:
        i6 = model.state_names(p).index("x6")
        x0 = op.state + 1e-3 * np.where(op.state != 0, op.state, model.state_scale(p))
        try:
            r = simulate(p, t_end=sim_seconds, x0=x0, dt_save=5e-4, solver=solver)
            m = measure(r.t, r.x[:, i6] - op.state[i6], p.y_max)
            row.update(sim_sustained=m.sustained, sim_hz=m.frequency_hz)
        except SolverError as e:
            row.update(sim_sustained=None, sim_hz=None)
            row["note"] = (row["note"] + f" simulation: {str(e)[:80]}").strip()
    return row, ev


def sweep(base: Parameters | ParameterSet, grid: Mapping[str, Sequence[float]], *,
          cases: Sequence[str] = ("actuator", "spool"),
          progress: Callable[[float], None] | None = None, sim_seconds: float | None = None,
          solver: Solver | None = None) -> SweepResult:
    """Analyse every combination of ``grid`` (``{key: values}``, SI) on top of ``base``.

    Per design: trim, eigenvalues of the exact Jacobian and the describing-function analysis of
    each case in ``cases``; with ``sim_seconds`` also a nonlinear simulation of that length from
    the operating point perturbed by 1/1000 (columns ``sim_sustained``, ``sim_hz``: the
    actuator's oscillation over the last 30 %), integrated by ``solver``."""
    base, _ = as_params(base, "sweep: base")
    if not isinstance(grid, Mapping) or not grid:
        raise LspumpError("a sweep needs at least one parameter to vary ({key: values})")
    for c in cases:
        if c not in ("actuator", "spool"):
            raise LspumpError(f"sweep: case {c!r} is not 'actuator' or 'spool'")
    if sim_seconds is not None and (isinstance(sim_seconds, bool) or
                                    not isinstance(sim_seconds, (int, float)) or
                                    not 0 < sim_seconds <= 60):
        raise LspumpError(f"sweep: sim_seconds must be in (0, 60] s, got {sim_seconds!r}")
    solver = as_solver(solver)
    keys = tuple(grid)
    values = {}
    for k in keys:
        if check_key(k).metadata["check"] != "number":
            raise LspumpError(f"sweep: {k} is not a numeric parameter")
        try:
            arr = np.asarray(grid[k], dtype=float).ravel()
        except (TypeError, ValueError):
            raise LspumpTypeError(f"sweep: the values of {k} must be numbers") from None
        if arr.size == 0:
            raise LspumpError(f"sweep: no values given for {k}")
        for v in (arr.min(), arr.max()):  # physical range checked before any work
            base.replace(**{k: float(v)})
        values[k] = arr
    combos = list(itertools.product(*(values[k] for k in keys)))
    rows, eigs = [], []
    for i, values in enumerate(combos):
        ch = dict(zip(keys, (float(v) for v in values)))
        p = base.replace(**ch)
        row, ev = _design_row(p, cases, sim_seconds, solver)
        rows.append({**ch, **row})
        eigs.append(ev)
        if progress is not None:
            progress((i + 1) / len(combos))
    return SweepResult(keys, rows, eigs)
