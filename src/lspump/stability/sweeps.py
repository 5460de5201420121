"""Design sweeps: stability and describing-function verdicts over a grid of parameters.

The thesis changed one piston area at a time by hand (Ch. 6) and proposed root-locus studies
over spool diameter, spring rates, FCV area and leakage as future work (Ch. 8). A sweep runs
the whole analysis (trim, eigenvalues of the exact Jacobian, G(s) and intersections for both
saturation cases) for every point of a grid, about 3 ms per design, and returns a table, a
stability map (2-D grids) or a root locus (1-D grids). Larger screens, other samplers,
tolerance studies and parallel runs are campaigns (:mod:`lspump.campaign`); a sweep's blocks of
designs can run on the campaign engine (``runner=``).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Callable, Mapping, Sequence

import numpy as np
from scipy.optimize import brentq

from .._check import choice, integer, real
from ..errors import LspumpError, LspumpTypeError, NoEquilibriumError, SolverError
from ..model import equations as model
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..results import Result, saved_fields
from ..solve.keys import key_info
from ..solve.operating_point import OperatingPoint, trim
from ..solve.simulation import simulate
from ..solve.solver import Solver, as_solver
from ..units import parse_quantity
from .describing import _loeb_stable, analyze, filtering_metrics, saturation_for
from .loop import loop_transfer
from .verification import measure

__all__ = [
    "parse_range",
    "parse_ranges",
    "SweepResult",
    "sweep",
    "CaseVerdict",
    "df_verdict",
    "perturbed_start",
    "sweep_chunk",
    "serial_runner",
]


def parse_range(spec: str, params: Parameters | None = None) -> tuple[str, np.ndarray]:
    """``KEY=START:STOP:N`` (linear) or ``KEY=START:STOP:N:log``; values may carry units
    (``margin=18bar:26bar:9``). ``KEY`` may be a system's component parameter
    (``ls_line.nozzle_diameter=0.4mm:1.2mm:9``) when ``params`` has that component.

    Parameters
    ----------
    spec : str
        ``KEY=START:STOP:N`` or ``KEY=START:STOP:N:log``.
    params : Parameters, optional
        The design whose system's component keys may be varied.
    """
    if "=" not in spec:
        raise LspumpError(f"--vary {spec!r}: expected KEY=START:STOP:N")
    key, rng = spec.split("=", 1)
    key = key.strip()
    f = key_info(params, key)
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
    n = integer(n, f"--vary {key}: N", lo=1, hi=10000)
    if n > 1 and a == b:
        raise LspumpError(f"--vary {spec!r}: START equals STOP; use N = 1 or a range")
    if len(parts) == 4:
        if parts[3] != "log":
            raise LspumpError(f"--vary {spec!r}: the 4th field may only be 'log'")
        if a <= 0 or b <= 0:
            raise LspumpError(f"--vary {spec!r}: a log range needs positive ends")
        return key, np.geomspace(a, b, n)
    return key, np.linspace(a, b, n)


def parse_ranges(
    specs: Sequence[str], max_keys: int | None = None, params: Parameters | None = None
) -> dict[str, np.ndarray]:
    """Several ``--vary`` specs as ``{key: values}``; a key given twice is an error.

    Parameters
    ----------
    specs : sequence of str
        ``--vary`` specs (:func:`parse_range`).
    max_keys : int, optional
        Most keys allowed, >= 1.
    params : Parameters, optional
        The design whose system's component keys may be varied.
    """
    grid: dict[str, np.ndarray] = {}
    for spec in specs:
        k, v = parse_range(spec, params)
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
    #: units of component keys (``COMPONENT.KEY``), which only the design's system knows
    component_units: dict = field(default_factory=dict)

    @property
    def units(self) -> dict[str, str]:
        return {
            k: self.component_units[k] if k in self.component_units else key_info(None, k).unit
            for k in self.keys
        }

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame(self.rows)

    def to_dict(self) -> dict:
        """The ``lspump sweep --json`` contract."""
        return {"keys": list(self.keys), "rows": self.rows, **saved_fields(self)}

    def summary(self) -> str:
        n = len(self.rows)
        n_op = sum(r["branch"] is not None for r in self.rows)
        n_st = sum(bool(r["stable"]) for r in self.rows)
        return (
            f"sweep over {', '.join(self.keys)}: {n} designs, {n_op} with an operating "
            f"point, {n_st} stable, {n_op - n_st} unstable"
        )

    def plot(self, color: str = "max_real_eig"):
        """A stability map (two keys) or a root locus (one key).

        Parameters
        ----------
        color : str
            The column coloured (a stability map) [unit of the column]; default the largest real
            part of the eigenvalues [1/s].
        """
        return self.plot_map(color) if len(self.keys) == 2 else self.plot_root_locus()

    def plot_map(self, color: str = "max_real_eig"):
        """2-D stability map: ``color`` over the two swept keys, the boundary in black.

        Parameters
        ----------
        color : str
            The column coloured [unit of the column]; default the largest real part of the
            eigenvalues [1/s].
        """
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


# ---------------------------------------------------------------------- screening DF verdict
@dataclass(frozen=True)
class CaseVerdict:
    """The describing-function verdict of one saturation case, as a screen needs it.

    ``status``: ``"analysed"``, ``"no linear range"`` (the saturated state rests on a stop at
    equilibrium) or ``"failed"``. ``limit_cycle``: a stable intersection (Loeb) exists;
    ``frequency_hz`` [Hz] and ``amplitude`` [m] are those of the largest stable one (the
    prediction :func:`~lspump.stability.verification.verify` checks); ``n_intersections``
    counts every intersection, stable or not; ``filtering_holds`` is the filtering
    hypothesis of :func:`~lspump.stability.describing.filtering_metrics`."""

    case: str
    status: str
    limit_cycle: bool = False
    frequency_hz: float | None = None
    amplitude: float | None = None
    n_intersections: int = 0
    filtering_holds: bool | None = None
    note: str = ""


_W_MIN, _W_MAX = 1e-2, 1e6


@lru_cache(maxsize=1)
def _base_grid() -> np.ndarray:
    return np.geomspace(_W_MIN, _W_MAX, 6000)  # frequency_grid's base grid


def _imag_on_grid(lam: np.ndarray, res: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Im G(jω) of the modal sum Σ r_k / (jω − λ_k) in real arithmetic, mode-major (7x faster
    than the complex expression, same value to rounding)."""
    sig, mu, rr, ri = lam.real, lam.imag, res.real, res.imag
    d = np.subtract.outer(mu, w)  # μ_k − ω
    num = rr[:, None] * d
    num -= (ri * sig)[:, None]
    den = d * d
    den += (sig * sig)[:, None]
    num /= den
    return num.sum(axis=0)


def _real_at(lam: np.ndarray, res: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Re G(jω) of the modal sum at the points ``w`` (real arithmetic)."""
    sig, mu, rr, ri = lam.real, lam.imag, res.real, res.imag
    d = np.subtract.outer(mu, w)  # μ_k − ω
    num = -(rr * sig)[:, None] - ri[:, None] * d
    return (num / (d * d + (sig * sig)[:, None])).sum(axis=0)


_UNIT801 = np.linspace(0.0, 1.0, 801)


def _crossing_grid(poles: np.ndarray, zeros: np.ndarray) -> np.ndarray:
    """The grid of :func:`~lspump.stability.loop.frequency_grid` (the same points to
    rounding), each refinement built once per conjugate pair."""
    parts = [_base_grid()]
    seen = set()
    for r in np.concatenate([poles, zeros]):
        wi, si = abs(r.imag), abs(r.real)
        if wi > _W_MIN and (wi, si) not in seen:
            seen.add((wi, si))
            half = max(20 * si, 1e-3 * wi)
            a, b = max(_W_MIN, wi - half), min(_W_MAX, wi + half)
            parts.append(a + (b - a) * _UNIT801)  # np.linspace(a, b, 801) to rounding
    return np.unique(np.concatenate(parts))


def _zeros(As: np.ndarray, Bs: np.ndarray, Cs: np.ndarray) -> np.ndarray:
    """Transmission zeros of the scaled SISO realisation: the finite generalized eigenvalues
    of the Rosenbrock pencil, as :attr:`LoopTransfer.zeros` (the same LAPACK ``dggev``,
    called directly: 8x faster)."""
    from scipy.linalg import lapack

    n = As.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = As
    M[:n, n] = Bs
    M[n, :n] = Cs
    E = np.zeros((n + 1, n + 1))
    E[:n, :n] = np.eye(n)
    ar, ai, be, *_rest, info = lapack.dggev(
        M, E, compute_vl=0, compute_vr=0, overwrite_a=1, overwrite_b=1
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        z = (ar + 1j * ai) / be
    return z[np.isfinite(z) & (np.abs(z) < 1e12)]


def df_verdict(op: OperatingPoint, case: str, J: np.ndarray | None = None) -> CaseVerdict:
    """The describing-function verdict of ``case`` at ``op``: the same intersections, Loeb
    stability and filtering verdict as :func:`~lspump.stability.describing.analyze` with the
    biased saturation of :func:`~lspump.stability.describing.saturation_for`, computed for
    screening (about 0.6 ms instead of 3 ms): the sign changes of Im G(jω) are searched on
    the same frequency grid with G in modal form evaluated in real arithmetic, and the
    encirclement counts (``stable_nyquist``, not part of the verdict) are skipped. Where
    G's modal form is ill-conditioned it calls :func:`analyze` itself. ``J``: the exact
    Jacobian at ``op`` (computed when not given).

    Parameters
    ----------
    op : OperatingPoint
        The equilibrium.
    case : {"actuator", "spool"}
        The saturation case.
    J : ndarray, optional
        The exact Jacobian at ``op``; computed when not given.
    """
    J = op.free_jacobian() if J is None else J
    G = loop_transfer(op, case, A=J)
    try:
        sat = saturation_for(G)
    except LspumpError as e:
        return CaseVerdict(case, "no linear range", note=str(e))
    T = op.free_scale()
    As = G.A * T[None, :] / T[:, None]
    lam, V = np.linalg.eig(As)
    if np.linalg.cond(V) >= 1e8:  # nearly defective: the reference analysis
        try:
            a = analyze(G, sat)
        except LspumpError as e:
            return CaseVerdict(case, "failed", note=str(e)[:200])
        return _verdict_from(a)
    Bs, Cs = G.B[:, 0] / T, G.C[0] * T
    res = (Cs @ V) * np.linalg.solve(V, Bs)
    # LoopTransfer._modal computes exactly this (same formula, same condition test): give it
    # to G so that filtering_metrics' frequency responses do not decompose A' again
    G.__dict__["_modal"] = (lam, res)
    w = _crossing_grid(lam, _zeros(As, Bs, Cs))
    im = _imag_on_grid(lam, res, w)
    ll, rl = lam.tolist(), res.tolist()

    def g(x: float) -> complex:
        s = 1j * x
        return sum(r / (s - q) for r, q in zip(rl, ll))

    found: list[tuple[float, float, bool]] = []  # (omega, amplitude, Loeb-stable)
    br = np.nonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0)[0]
    if br.size:
        # an intersection needs Re G(jω*) = 1/N(A) >= 1/k: brackets whose ends are both far
        # below that (the grid resolves G to a fraction of a percent) cannot hold one
        re_a = _real_at(lam, res, w[br])
        re_b = _real_at(lam, res, w[br + 1])
        br = br[np.maximum(re_a, re_b) > 0.5 / sat.k]
    if br.size:
        a0 = sat.a_min
        A_grid = np.geomspace(a0 * 1e-3, a0 * 1e6, 600)
        N_grid = np.asarray(sat.N(A_grid), dtype=float)
    for i in br:
        wi = brentq(lambda x: g(x).imag, w[i], w[i + 1], xtol=1e-12, rtol=1e-12)
        gr = g(wi).real
        if gr <= 0:
            continue
        n_star = 1.0 / gr
        d = N_grid - n_star
        for j in np.nonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)[0]:
            A = brentq(
                lambda a, n=n_star: _biased_N(a, sat) - n,
                A_grid[j],
                A_grid[j + 1],
                xtol=1e-15,
                rtol=1e-12,
            )
            found.append((float(wi), float(A), _loeb_stable(G, sat, A, wi)))
    stable = [f for f in found if f[2]]
    best = max(stable, key=lambda f: f[1]) if stable else None
    filt = filtering_metrics(G, best[0] if best else None)
    return CaseVerdict(
        case,
        "analysed",
        best is not None,
        best[0] / (2 * math.pi) if best else None,
        best[1] if best else None,
        len(found),
        bool(filt["holds"]),
    )


def _n29(A: float, a: float) -> float:
    """Eq. 29 for one amplitude (slope 1): 2/π [asin(a/A) + (a/A) sqrt(1 − a²/A²)], 1 for
    A <= a (the scalar form of the describing module's vectorised one)."""
    if A <= a:
        return 1.0
    r = min(a / A, 1.0)
    return 2.0 / math.pi * (math.asin(r) + r * math.sqrt(1.0 - r * r))


def _biased_N(A: float, sat) -> float:
    """N(A) of the biased saturation: the mean of Eq. 29 for both limits, times the slope."""
    return sat.k * 0.5 * (_n29(A, sat.hi) + _n29(A, -sat.lo))


def _verdict_from(a) -> CaseVerdict:
    lc = [i for i in a.intersections if i.stable]
    best = max(lc, key=lambda i: i.amplitude) if lc else None
    return CaseVerdict(
        a.case,
        "analysed",
        best is not None,
        best.frequency_hz if best else None,
        best.amplitude if best else None,
        len(a.intersections),
        bool(a.filtering["holds"]),
    )


def perturbed_start(op: OperatingPoint) -> np.ndarray:
    """The operating point perturbed by 1/1000 of each state (of its scale where a state is
    zero): the start of the verification simulations (Ch. 4.2).

    Parameters
    ----------
    op : OperatingPoint
        The equilibrium.
    """
    return op.state + 1e-3 * np.where(op.state != 0, op.state, model.state_scale(op.params))


# ---------------------------------------------------------------------- the sweep itself
def _design_row(
    p: Parameters,
    cases: Sequence[str],
    sim_seconds: float | None = None,
    solver: Solver | None = None,
) -> tuple[dict, np.ndarray | None]:
    row: dict = {}
    try:
        op = trim(p)
    except (NoEquilibriumError, SolverError) as e:
        row.update(
            branch=None, stable=False, max_real_eig=math.nan, unstable_hz=None, note=str(e)[:200]
        )
        return row, None
    ev = op.eigenvalues
    unst = ev[(ev.real > 0) & (ev.imag > 0)]
    row.update(
        branch=op.branch,
        stable=op.stable,
        max_real_eig=float(ev.real.max()),
        unstable_hz=float(unst.imag[np.argmax(unst.real)] / (2 * math.pi)) if unst.size else None,
        margin_pressure=op.margin_pressure,
        note="",
    )
    J = op.free_jacobian() if cases else None
    for case in cases:
        v = df_verdict(op, case, J)
        row[f"{case}_lc_hz"] = v.frequency_hz
        row[f"{case}_lc_amplitude"] = v.amplitude
        row[f"{case}_filtering_holds"] = v.filtering_holds
        if v.status != "analysed":
            row["note"] = (row["note"] + f" {case}: {v.note[:80]}").strip()
    if sim_seconds:
        i6 = model.state_names(p).index("x6")
        try:
            r = simulate(p, t_end=sim_seconds, x0=perturbed_start(op), dt_save=5e-4, solver=solver)
            m = measure(r.t, r.x[:, i6] - op.state[i6], p.y_max)
            row.update(sim_sustained=m.sustained, sim_hz=m.frequency_hz)
        except SolverError as e:
            row.update(sim_sustained=None, sim_hz=None)
            row["note"] = (row["note"] + f" simulation: {str(e)[:80]}").strip()
    return row, ev


def sweep_chunk(
    base: Parameters,
    keys: Sequence[str],
    combos: Sequence[Sequence[float]],
    cases: Sequence[str],
    sim_seconds: float | None,
    solver: Solver | None,
) -> list[tuple[dict, np.ndarray | None]]:
    """Rows (and eigenvalues) of a block of designs: the unit of work a runner distributes
    (a module-level function, so it pickles to worker processes).

    Parameters
    ----------
    base : Parameters
        The design the values are applied to.
    keys : sequence of str
        The swept keys.
    combos : sequence of sequence of float
        One value per key for each design of the block [SI units of each key].
    cases : sequence of str
        The saturation cases analysed.
    sim_seconds : float or None
        Length of each verification simulation [s]; ``None`` for none.
    solver : Solver or None
        Integrator of those simulations.
    """
    out = []
    for values in combos:
        ch = dict(zip(keys, (float(v) for v in values)))
        row, ev = _design_row(base.replace(**ch), cases, sim_seconds, solver)
        out.append(({**ch, **row}, ev))
    return out


def serial_runner(fn: Callable, tasks: Sequence[tuple], progress=None) -> list:
    """The default runner: ``fn(*task)`` for every task in this process, in order;
    ``progress(done_tasks, total_tasks)`` after each.

    Parameters
    ----------
    fn : callable
        The task function.
    tasks : sequence of tuple
        The arguments of each call.
    progress : callable, optional
        ``progress(done_tasks, total_tasks)``.
    """
    out = []
    for i, t in enumerate(tasks):
        out.append(fn(*t))
        if progress is not None:
            progress(i + 1, len(tasks))
    return out


def sweep(
    base: Parameters | ParameterSet,
    grid: Mapping[str, Sequence[float] | np.ndarray],
    *,
    cases: Sequence[str] = ("actuator", "spool"),
    progress: Callable[[float], None] | None = None,
    sim_seconds: float | None = None,
    solver: Solver | None = None,
    runner: Callable | None = None,
    chunk_size: int = 64,
) -> SweepResult:
    """Analyse every combination of ``grid`` (``{key: values}``, SI) on top of ``base``.

    Per design: trim, eigenvalues of the exact Jacobian and the describing-function verdict
    of each case in ``cases`` (:func:`df_verdict`, the verdict of
    :func:`~lspump.stability.describing.analyze`); with ``sim_seconds`` also a nonlinear
    simulation of that length from the operating point perturbed by 1/1000 (columns
    ``sim_sustained``, ``sim_hz``: the actuator's oscillation over the last 30 %), integrated
    by ``solver``.

    The designs are cut into blocks of ``chunk_size``, the unit of work of ``runner``:
    ``runner(fn, tasks, progress)`` returns ``[fn(*task) for task in tasks]`` in order,
    calling ``progress(done, total)`` as blocks finish. The default runs in this process;
    :func:`lspump.campaign.engine.engine_runner` runs the blocks on Dask or a process pool (what
    ``lspump sweep --workers N`` does). Rows are the same however the blocks ran.

    Parameters
    ----------
    base : Parameters or ParameterSet
        The design the grid is applied on top of.
    grid : mapping of str to sequence of float
        ``{key: values}``: every combination of the values is a design (SI values of
        :class:`~lspump.model.parameters.Parameters` fields) [SI].
    cases : sequence of {"actuator", "spool"}
        The saturation cases whose describing-function verdict is computed.
    progress : callable, optional
        ``progress(done, total)`` as blocks finish.
    sim_seconds : float, optional
        Length of the verification simulation of each design [s], > 0; default none.
    solver : Solver, optional
        Integrator of those simulations; default ``Solver()``.
    runner : callable, optional
        ``runner(fn, tasks, progress)`` running the blocks (see above); default in this process.
    chunk_size : int
        Designs per block, >= 1.
    """
    base, _ = as_params(base, "sweep: base")
    if not isinstance(grid, Mapping) or not grid:
        raise LspumpError("a sweep needs at least one parameter to vary ({key: values})")
    for c in cases:
        choice(c, "cases", ("actuator", "spool"))
    if sim_seconds is not None:
        sim_seconds = real(sim_seconds, "sim_seconds", lo=0.0, hi=60.0, lo_open=True, unit="s")
    chunk_size = integer(chunk_size, "chunk_size", lo=1)
    if runner is not None and not callable(runner):
        raise LspumpTypeError("sweep: runner must be callable runner(fn, tasks, progress)")
    solver = as_solver(solver)
    keys = tuple(grid)
    values = {}
    for k in keys:
        if key_info(base, k).check != "number":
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
    combos = [tuple(float(v) for v in c) for c in itertools.product(*(values[k] for k in keys))]
    tasks = [
        (base, keys, combos[i : i + chunk_size], tuple(cases), sim_seconds, solver)
        for i in range(0, len(combos), chunk_size)
    ]

    def on_block(i: int, n: int) -> None:
        if progress is not None:
            progress(min(1.0, i / n))

    blocks = (runner or serial_runner)(sweep_chunk, tasks, on_block)
    rows, eigs = [], []
    for block in blocks:
        for row, ev in block:
            rows.append(row)
            eigs.append(ev)
    units = {k: key_info(base, k).unit for k in keys if "." in k}
    return SweepResult(keys, rows, eigs, units)
