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

from .describing import analyze, saturation_for
from .errors import LspumpError, NoEquilibriumError, SolverError
from .loop import loop_transfer
from .operating_point import trim
from .parameters import Parameters, check_key
from .units import parse_quantity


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
    if len(parts) == 4:
        if parts[3] != "log":
            raise LspumpError(f"--vary {spec!r}: the 4th field may only be 'log'")
        if a <= 0 or b <= 0:
            raise LspumpError(f"--vary {spec!r}: a log range needs positive ends")
        return key, np.geomspace(a, b, n)
    return key, np.linspace(a, b, n)


@dataclass
class SweepResult:
    """One row per design; eigenvalues kept for root loci."""

    keys: tuple[str, ...]
    rows: list[dict]
    eigenvalues: list[np.ndarray | None]

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame(self.rows)

    def to_json(self) -> dict:
        return {"keys": list(self.keys), "rows": self.rows}

    def plot_map(self, color: str = "max_real_eig"):
        """2-D stability map: ``color`` over the two swept keys, unstable region hatched."""
        from .plotting import _plt

        if len(self.keys) != 2:
            raise LspumpError("a stability map needs exactly two swept keys")
        plt = _plt()
        df = self.to_frame()
        k1, k2 = self.keys
        piv = df.pivot(index=k2, columns=k1, values=color)
        fig, ax = plt.subplots(figsize=(6.5, 4.8))
        from matplotlib.colors import TwoSlopeNorm

        v = piv.values.astype(float)
        lo, hi = np.nanmin(v), np.nanmax(v)
        norm = TwoSlopeNorm(0.0, min(lo, -1e-9), max(hi, 1e-9)) if color == "max_real_eig" \
            else None
        m = ax.pcolormesh(piv.columns, piv.index, v, shading="nearest", cmap="coolwarm",
                          norm=norm)
        fig.colorbar(m, ax=ax, label=color)
        st = df.pivot(index=k2, columns=k1, values="stable").astype(float)
        ax.contour(st.columns, st.index, st.values, levels=[0.5], colors="k")
        ax.set_xlabel(k1)
        ax.set_ylabel(k2)
        ax.set_title("stability map (black: stability boundary)")
        fig.tight_layout()
        return fig

    def plot_root_locus(self):
        """Eigenvalues of every design of a 1-D sweep, coloured by the swept value."""
        from .plotting import _plt

        if len(self.keys) != 1:
            raise LspumpError("a root locus needs exactly one swept key")
        plt = _plt()
        fig, ax = plt.subplots(figsize=(6.5, 4.8))
        vals = [r[self.keys[0]] for r in self.rows]
        for v, ev in zip(vals, self.eigenvalues):
            if ev is None:
                continue
            sc = ax.scatter(ev.real, ev.imag, c=np.full(ev.size, v), s=8, cmap="viridis",
                            vmin=min(vals), vmax=max(vals))
        fig.colorbar(sc, ax=ax, label=self.keys[0])
        ax.axvline(0, color="k", lw=0.5)
        ax.set_xlabel("Re [rad/s]")
        ax.set_ylabel("Im [rad/s]")
        ax.set_title("root locus of the exact Jacobian")
        fig.tight_layout()
        return fig


def _design_row(p: Parameters, cases: Sequence[str]) -> tuple[dict, np.ndarray | None]:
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
    return row, ev


def sweep(base: Parameters, grid: Mapping[str, Sequence[float]], *,
          cases: Sequence[str] = ("actuator", "spool"),
          progress: Callable[[float], None] | None = None) -> SweepResult:
    """Analyse every combination of ``grid`` (``{key: values}``, SI) on top of ``base``."""
    if not grid:
        raise LspumpError("a sweep needs at least one parameter to vary")
    keys = tuple(grid)
    for k in keys:
        check_key(k)
    combos = list(itertools.product(*(np.asarray(grid[k], float) for k in keys)))
    rows, eigs = [], []
    for i, values in enumerate(combos):
        ch = dict(zip(keys, (float(v) for v in values)))
        p = base.replace(**ch)
        row, ev = _design_row(p, cases)
        rows.append({**ch, **row})
        eigs.append(ev)
        if progress is not None:
            progress((i + 1) / len(combos))
    return SweepResult(keys, rows, eigs)
