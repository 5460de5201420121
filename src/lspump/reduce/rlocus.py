"""Root loci over design parameters with the critical mode tracked continuously (Ch. 8 item 5:
"root locus analysis with varying certain system parameters such as spool valve diameter,
spring rates, flow control valve area, and leakage"; lspump extension).

For each value of the varied key the operating point is trimmed and the eigenvalues and right
eigenvectors of the exact Jacobian (the state matrix A_sys of Eqs. 23-24, state-scaled) are
computed. Modes are followed from one
value to the next by *eigenvector matching*: the assignment (Hungarian method) that maximises
the sum of |v_i^H w_j| (unit eigenvectors), with the eigenvalue distance as a tie-breaker, not
by sorting eigenvalues. A step whose best match is poorer than 0.9 is halved (up to 12 times)
so that a close approach of two modes is resolved. The *critical mode* is the mode with the
largest real part at the first value that crosses the imaginary axis along the locus (else the
one with the largest real part at the end); each sign change of its real part is refined by
Brent's method on the tracked mode (continued from the nearest grid value), and reported as a
crossing: parameter value, frequency, direction; the crossings of the other tracked modes are
reported too (``critical`` tells which).

References: Kundur, *Power System Stability and Control* (1994) §12.3 (participation and
mode tracking); Seydel, *Practical Bifurcation and Stability Analysis* (2010) Ch. 5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._check import integer, is_real, real
from ..errors import LspumpError, LspumpTypeError
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..results import Result
from ..solve.keys import key_info
from ..solve.operating_point import trim

__all__ = ["RootLocus", "Locus", "Crossing", "root_locus", "track_modes", "mode_match"]


def _eig(params: Parameters, x_guess=None):
    """Scaled eigenvalues, unit right eigenvectors and the operating point (``None`` when no
    equilibrium exists)."""
    try:
        op = trim(params) if x_guess is None else trim(params, x0=x_guess)
    except LspumpError:
        try:
            op = trim(params)
        except LspumpError:
            return None
    S = op.free_scale()  # drift states (a cylinder's position) are parameters here
    J = op.free_jacobian() * S[None, :] / S[:, None]
    lam, V = np.linalg.eig(J)
    V = V / np.linalg.norm(V, axis=0, keepdims=True)
    return lam, V, op


def mode_match(lam0, V0, lam1, V1) -> tuple[np.ndarray, float]:
    """``(perm, worst)``: mode j of the new set that continues mode i of the old one
    (``lam1[perm[i]]``), maximising Σ|v_i^H w_j| with the relative eigenvalue distance as a
    tie-breaker; ``worst`` is the smallest |v_i^H w_perm(i)| of the assignment.

    Parameters
    ----------
    lam0 : ndarray
        The old eigenvalues (n,) [rad/s].
    V0 : ndarray
        Their unit eigenvectors (n, n), one per column.
    lam1 : ndarray
        The new eigenvalues (n,) [rad/s].
    V1 : ndarray
        Their unit eigenvectors (n, n).
    """
    from scipy.optimize import linear_sum_assignment

    M = np.abs(V0.conj().T @ V1)
    scale = np.maximum(np.abs(lam0)[:, None], 1.0)
    D = np.abs(lam0[:, None] - lam1[None, :]) / scale
    cost = -M + 1e-3 * np.minimum(D, 10.0)
    r, c = linear_sum_assignment(cost)
    perm = np.empty(lam0.size, int)
    perm[r] = c
    return perm, float(M[r, c].min())


def track_modes(values, eig_at, *, min_match: float = 0.9, max_halvings: int = 12):
    """Eigenvalues along ``values`` in tracked order.

    ``eig_at(v)`` returns ``(lam, V)`` or ``None``. Returns ``(E, ok, matches, extra)``:
    ``E`` (n_values, n) complex with column j one continuous mode (NaN where no equilibrium
    exists; tracking restarts after a gap), ``ok`` a mask, ``matches`` the worst match per
    step, ``extra`` the number of intermediate values inserted.

    Parameters
    ----------
    values : sequence of float
        The parameter values, in order [unit of the parameter].
    eig_at : callable
        ``eig_at(v)`` -> ``(lam, V)`` or ``None`` (no equilibrium).
    min_match : float
        Smallest eigenvector match accepted before the step is halved [-], in (0, 1].
    max_halvings : int
        Halvings of a step at most, >= 0.
    """
    values = np.asarray(values, float)
    first = eig_at(values[0])
    n = None if first is None else first[0].size
    rows: list = []
    ok: list = []
    matches: list = []
    prev = None
    extra = 0
    for k, v in enumerate(values):
        cur = first if k == 0 else eig_at(v)
        if cur is None:
            rows.append(None)
            ok.append(False)
            matches.append(np.nan)
            prev = None
            continue
        lam, V = cur
        n = lam.size
        if prev is None:
            order = np.argsort(-lam.real, kind="stable")
            lam, V = lam[order], V[:, order]
            matches.append(1.0)
        else:
            pv, plam, pV = prev
            # march from pv to v, halving the step while the match is poor
            lam, V, worst, ins = _march(pv, v, plam, pV, eig_at, min_match, max_halvings)
            extra += ins
            matches.append(worst)
        rows.append(lam)
        ok.append(True)
        prev = (v, lam, V)
    E = np.full((values.size, n or 0), np.nan + 0j)
    for k, r in enumerate(rows):
        if r is not None:
            E[k] = r
    return E, np.array(ok), np.array(matches), extra


def _march(v0, v1, lam0, V0, eig_at, min_match, max_halvings):
    """Carry the tracked order from (v0, lam0, V0) to v1."""
    target = v1
    cur_v, cur_lam, cur_V = v0, lam0, V0
    worst = 1.0
    inserted = 0
    h = target - v0
    halvings = 0
    while True:
        nv = cur_v + h
        if (h > 0 and nv > target) or (h < 0 and nv < target):
            nv = target
        res = eig_at(nv)
        if res is None:
            raise LspumpError(f"root locus: no equilibrium at {nv:.6g} between grid values")
        lam, V = res
        perm, w = mode_match(cur_lam, cur_V, lam, V)
        if w < min_match and halvings < max_halvings:
            h *= 0.5
            halvings += 1
            continue
        worst = min(worst, w)
        cur_v, cur_lam, cur_V = nv, lam[perm], V[:, perm]
        if nv == target:
            return cur_lam, cur_V, worst, inserted
        inserted += 1
        if w < min_match:
            # accepted at the halving limit (an exceptional point or a jump): try the rest of
            # the way at once again instead of creeping on in the smallest step
            h, halvings = target - nv, 0
        else:
            h, halvings = 2 * h, max(halvings - 1, 0)


def _pair(z) -> list[float] | None:
    """``[re, im]`` of a finite complex number, ``None`` otherwise (no equilibrium)."""
    return [float(z.real), float(z.imag)] if np.isfinite(z) else None


def _unpair(p) -> complex:
    return complex(np.nan, 0.0) if p is None else complex(float(p[0]), float(p[1]))


@dataclass(frozen=True)
class Crossing:
    """A crossing of the imaginary axis along a locus.

    Attributes
    ----------
    value : float
        The parameter's value at the crossing [SI].
    real, imag : float
        The eigenvalue there [rad/s] (``real`` = 0, ``imag`` >= 0).
    frequency_hz : float
        ``imag`` / 2π [Hz].
    direction : str
        ``"destabilising"`` or ``"stabilising"`` with increasing value.
    continuous : bool
        The eigenvectors are followed across it (match >= ``min_match``).
    kind : str
        ``"hopf"`` (a complex pair crosses continuously), ``"real"`` (a real eigenvalue
        crosses) or ``"jump"`` (the eigenvalues change discontinuously, e.g. where a stop
        engages: not a Hopf point).
    mode : int
        The tracked mode (column of :attr:`Locus.eigenvalues`).
    critical : bool
        It is the critical mode's crossing.
    """

    value: float
    real: float
    imag: float
    frequency_hz: float
    direction: str
    continuous: bool = True
    kind: str = "hopf"
    mode: int = 0
    critical: bool = True

    def to_dict(self) -> dict:
        """The ``crossings`` entry of ``lspump rlocus --json``."""
        return {
            "value": self.value,
            "real": self.real,
            "imag": self.imag,
            "frequency_hz": self.frequency_hz,
            "direction": self.direction,
            "continuous": self.continuous,
            "kind": self.kind,
            "mode": self.mode,
            "critical": self.critical,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "Crossing":
        """The inverse of :meth:`to_dict` (``None`` for a non-finite number: NaN)."""

        def num(k):
            return math.nan if d[k] is None else float(d[k])

        return cls(
            num("value"),
            num("real"),
            num("imag"),
            num("frequency_hz"),
            str(d["direction"]),
            bool(d.get("continuous", True)),
            str(d.get("kind", "hopf")),
            int(d.get("mode", 0)),
            bool(d.get("critical", True)),
        )


@dataclass(frozen=True, eq=False)
class Locus:
    """The root locus over one parameter.

    Attributes
    ----------
    key, unit : str
        The varied parameter and its SI unit.
    values : ndarray, shape (n,)
        Its values [SI].
    eigenvalues : ndarray, shape (n, n_states)
        Complex [rad/s] in tracked order (NaN where no equilibrium exists).
    ok : ndarray of bool, shape (n,)
        An equilibrium was found.
    critical_index : int
        The column of the critical mode.
    crossings : tuple of Crossing
        By increasing value.
    worst_match, inserted : float, int
        Tracking quality: the poorest eigenvector match and the number of inserted steps.
    branches : tuple
        The equilibrium's branch at each value (``None`` without one).
    """

    key: str
    unit: str
    values: np.ndarray
    eigenvalues: np.ndarray
    ok: np.ndarray
    critical_index: int
    crossings: tuple[Crossing, ...] = ()
    worst_match: float = 1.0
    inserted: int = 0
    branches: tuple = ()

    @property
    def critical(self) -> np.ndarray:
        """The critical mode along the locus (n,) [rad/s]."""
        return self.eigenvalues[:, self.critical_index]

    def to_dict(self) -> dict:
        """One ``loci`` entry of ``lspump rlocus --json`` (eigenvalues as ``[re, im]``,
        ``None`` where no equilibrium exists)."""
        return {
            "key": self.key,
            "unit": self.unit,
            "values": [float(v) for v in self.values],
            "eigenvalues": [[_pair(e) for e in row] for row in self.eigenvalues],
            "critical_mode": [_pair(e) for e in self.critical],
            "critical_index": self.critical_index,
            "crossings": [c.to_dict() for c in self.crossings],
            "stable": [
                None if not o else bool(np.all(row.real < 0))
                for o, row in zip(self.ok, self.eigenvalues)
            ],
            "branch": list(self.branches),
            "worst_match": self.worst_match,
            "inserted_steps": self.inserted,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "Locus":
        """The inverse of :meth:`to_dict`."""
        values = np.array([float(v) for v in d["values"]], dtype=float)
        E = np.array([[_unpair(p) for p in row] for row in d["eigenvalues"]], dtype=complex)
        if E.ndim != 2 or E.shape[0] != values.size:
            raise LspumpError(
                f"RootLocus document: the locus of {d.get('key')!r} needs {values.size} rows of "
                f"eigenvalues ([re, im] pairs or null), got shape {E.shape}"
            )
        return cls(
            str(d["key"]),
            str(d["unit"]),
            values,
            E,
            np.array([s is not None for s in d["stable"]], dtype=bool),
            int(d["critical_index"]),
            tuple(Crossing.from_dict(c) for c in d["crossings"]),
            math.nan if d["worst_match"] is None else float(d["worst_match"]),
            int(d["inserted_steps"]),
            tuple(d["branch"]),
        )


@dataclass
class RootLocus(Result):
    """Root loci of one or more one-parameter sweeps (each from the base design).

    ``loci``: one :class:`Locus` per key (values, tracked eigenvalues, the critical mode, its
    :class:`Crossing`\\ s and the tracking quality)."""

    parameter_set: str
    loci: list[Locus] = field(default_factory=list)

    def to_dict(self) -> dict:
        """The ``lspump rlocus --json`` document (docs/future-work.md); :meth:`from_dict`
        rebuilds the loci from it."""
        return {"parameter_set": self.parameter_set, "loci": [loc.to_dict() for loc in self.loci]}

    @classmethod
    def from_dict(cls, d: dict) -> "RootLocus":
        """The loci from their :meth:`to_dict` document."""
        return cls(str(d["parameter_set"]), [Locus.from_dict(loc) for loc in d["loci"]])

    def summary(self) -> str:
        lines = []
        for loc in self.loci:
            c0, c1 = loc.critical[0], loc.critical[-1]
            lines.append(
                f"{loc.key} = {loc.values[0]:.5g} .. {loc.values[-1]:.5g} "
                f"{loc.unit} ({len(loc.values)} values): critical mode "
                f"{c0.real:.4g}{c0.imag:+.4g}j -> {c1.real:.4g}{c1.imag:+.4g}j rad/s; "
                f"worst eigenvector match {loc.worst_match:.3f}"
            )
            if not loc.crossings:
                lines.append("  no crossing of the imaginary axis")
            for c in loc.crossings:
                if c.kind == "jump":
                    lines.append(
                        f"  jump across the imaginary axis at {loc.key} = "
                        f"{c.value:.7g} {loc.unit} ({c.direction} with "
                        f"increasing {loc.key}; eigenvectors not continuous: not a "
                        f"Hopf point)"
                    )
                    continue
                lines.append(
                    f"  crossing at {loc.key} = {c.value:.7g} {loc.unit}, "
                    f"{c.frequency_hz:.4g} Hz, {c.direction} with increasing "
                    f"{loc.key}" + ("" if c.critical else " (another mode)")
                )
        return "\n".join(lines)

    def to_frame(self):
        """One row per key and value: the critical mode and max Re of all modes."""
        import pandas as pd

        rows = []
        for loc in self.loci:
            for v, c, row, o in zip(loc.values, loc.critical, loc.eigenvalues, loc.ok):
                rows.append(
                    {
                        "key": loc.key,
                        "value": float(v),
                        "critical re [rad/s]": float(c.real) if o else None,
                        "critical im [rad/s]": float(c.imag) if o else None,
                        "max re [rad/s]": float(np.max(row.real)) if o else None,
                    }
                )
        return pd.DataFrame(rows)

    def plot(self):
        """The loci, one panel per key (a matplotlib Figure)."""
        from ..plotting.reduce import plot_root_locus

        return plot_root_locus(self)


def _real(x) -> bool:
    """A finite real number (not a bool, not a string)."""
    return is_real(x) and math.isfinite(float(x))


def _count(k, what: str) -> int:
    """A number of values: an integer 2..2000."""
    return integer(k, what, lo=2, hi=2000)


def _parse_value(params: Parameters, key: str, v):
    f = key_info(params, key)  # a Parameters field or COMPONENT.KEY of the system
    if f.check != "number":
        raise LspumpError(f"root locus: {key} is not a numeric parameter")
    return f


def root_locus(
    p: Parameters | ParameterSet, vary, *, n: int = 41, progress=None, min_match: float = 0.9
) -> RootLocus:
    """Root loci of ``p`` over each varied parameter.

    Parameters
    ----------
    p : Parameters or ParameterSet
    vary : dict or list
        ``{key: (start, stop[, n])}`` (a tuple: a range of ``n`` values) or
        ``{key: [v1, v2, ...]}`` (a list or array: the values themselves), SI; a list of
        ``(key, start, stop[, n])`` tuples is accepted too. Each key once; each is swept alone
        from ``p``.
    n : int
        Values per range when not given (2..2000).
    min_match : float
        The eigenvector match (0, 1] below which a step is halved to keep tracking one mode.
    progress : callable, optional
        ``progress(fraction)`` after each value.
    """
    params, name = as_params(p, "root_locus: p")
    n = _count(n, "n")
    if progress is not None and not callable(progress):
        raise LspumpTypeError(
            f"root_locus: progress must be a callable or None, got {type(progress).__name__}"
        )
    min_match = real(min_match, "min_match", lo=0.0, hi=1.0, lo_open=True)
    if isinstance(vary, dict):
        items = list(vary.items())
    elif isinstance(vary, (list, tuple)) and all(
        isinstance(v, (list, tuple)) and len(v) in (3, 4) and isinstance(v[0], str) for v in vary
    ):
        items = [(v[0], tuple(v[1:])) for v in vary]
    else:
        raise LspumpTypeError(
            "root_locus: vary must be {key: (start, stop[, n])} (a range), {key: [v1, v2, ...]} "
            "(a list of values) or a list of (key, start, stop[, n]) tuples"
        )
    if not items:
        raise LspumpError("root_locus: vary at least one parameter")
    keys = [k for k, _ in items]
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        raise LspumpError(f"root_locus: each key once, {', '.join(dup)} is given twice")
    specs = []
    for key, spec in items:
        f = _parse_value(params, key, spec)
        if isinstance(spec, tuple):  # a range (start, stop[, n])
            if len(spec) not in (2, 3) or not all(_real(x) for x in spec[:2]):
                raise LspumpError(
                    f"root locus: {key}: a range is (start, stop[, n]) with numbers in SI, got "
                    f"{spec!r}"
                )
            a_, b_ = float(spec[0]), float(spec[1])
            k = _count(spec[2], f"{key} n") if len(spec) == 3 else n
            if a_ == b_:
                raise LspumpError(f"root locus: {key}: START equals STOP ({a_:g})")
            values = np.linspace(a_, b_, k)
        elif isinstance(spec, (list, np.ndarray)):  # the values themselves
            if not all(_real(x) for x in np.ravel(np.asarray(spec, dtype=object))) or (
                np.ndim(spec) != 1
            ):
                raise LspumpError(
                    f"root locus: {key}: values must be a flat list of numbers in SI, got {spec!r}"
                )
            values = np.asarray(spec, float)
            if not 2 <= values.size <= 2000 or np.unique(values).size != values.size:
                raise LspumpError(
                    f"root locus: {key} needs 2..2000 distinct values, got {values.size}"
                    + ("" if np.unique(values).size == values.size else " with repeats")
                )
        else:
            raise LspumpError(
                f"root locus: {key}: give a range (start, stop[, n]) or a list of values (SI "
                f"numbers), got {spec!r}"
            )
        for v in values:
            try:
                params.replace(**{key: float(v)})
            except LspumpError as e:
                raise LspumpError(f"root locus: {key} = {v:g} is invalid: {e}") from None
        specs.append((key, f.metadata.get("unit", ""), values))
    total = sum(s[2].size for s in specs)
    done = [0]
    loci = []
    for key, unit, values in specs:
        cache: dict = {}

        def eig_at(v, key=key, cache=cache):
            kv = float(v)
            if kv not in cache:
                res = _eig(params.replace(**{key: kv}))
                cache[kv] = res
            r = cache[kv]
            return None if r is None else (r[0], r[1])

        def grid_eig(v, key=key, cache=cache):
            r = eig_at(v)
            done[0] += 1
            if progress is not None:
                progress(min(done[0] / total, 1.0))
            return r

        E, ok, matches, extra = track_modes(values, grid_eig, min_match=min_match)
        branches = [
            None if cache.get(float(v)) is None else cache[float(v)][2].branch for v in values
        ]
        loci.append(_analyse(key, unit, values, E, ok, matches, extra, eig_at, branches, min_match))
    return RootLocus(name, loci)


def _analyse(key, unit, values, E, ok, matches, extra, eig_at, branches, min_match):
    idx_ok = np.nonzero(ok)[0]
    if idx_ok.size == 0:
        raise LspumpError(f"root locus: no equilibrium anywhere over {key}")
    # critical mode: the first mode whose real part changes sign along the locus, else the
    # one with the largest real part at the end
    crit = None
    best_first = math.inf
    for j in range(E.shape[1]):
        re = E[idx_ok, j].real
        s = np.nonzero(np.sign(re[:-1]) * np.sign(re[1:]) < 0)[0]
        if s.size and s[0] < best_first:
            best_first, crit = s[0], j
    if crit is None:
        crit = int(np.argmax(E[idx_ok[-1]].real))
    # every tracked mode's crossings (one member of a conjugate pair), the critical one first
    crossings = []
    for j in [crit] + [m for m in range(E.shape[1]) if m != crit]:
        for a, b in zip(idx_ok[:-1], idx_ok[1:]):
            if b != a + 1:
                continue
            ra, rb = E[a, j].real, E[b, j].real
            if not np.sign(ra) * np.sign(rb) < 0 or E[a, j].imag < -1e-9 * abs(E[a, j]):
                continue
            value, imag, direction = _refine(
                values[a], values[b], E[a], j, eig_at, min_match, key, ra < rb
            )
            # a crossing the eigenvectors cannot follow (match below min_match across the
            # step, after the halvings) is a jump of the equilibrium's eigenvalues (a stop
            # engaging, a change of branch), not a Hopf point
            continuous = bool(np.isfinite(matches[b]) and matches[b] >= min_match)
            c = Crossing(
                value,
                0.0,
                imag,
                imag / (2 * math.pi),
                direction,
                continuous,
                ("hopf" if imag > 0 else "real") if continuous else "jump",
                int(j),
                bool(j == crit),
            )
            if any(
                abs(c.value - o.value) <= 1e-9 * max(abs(c.value), 1e-300)
                and abs(c.imag - o.imag) <= 1e-6 * max(c.imag, 1.0)
                for o in crossings
            ):
                continue  # the same crossing seen through another member of a pair
            crossings.append(c)
    crossings.sort(key=lambda c: c.value)
    return Locus(
        key,
        unit,
        values,
        E,
        ok,
        int(crit),
        tuple(crossings),
        float(np.nanmin(matches)) if np.isfinite(matches).any() else 1.0,
        int(extra),
        tuple(branches),
    )


def _refine(va, vb, lam_a, j, eig_at, min_match, key, rising) -> tuple[float, float, str]:
    """Brent's method on Re of the tracked mode j between grid values va and vb."""
    from scipy.optimize import brentq

    lam0, V0 = eig_at(va)  # the same (cached) computation as the grid's: order it alike
    order = [int(np.argmin(np.abs(lam0 - x))) for x in lam_a]
    base_lam, base_V = lam0[order], V0[:, order]

    def tracked(v):
        lam, V, _, _ = _march(va, v, base_lam, base_V, eig_at, min_match, 12)
        return lam[j]

    v = brentq(
        lambda x: tracked(x).real, va, vb, xtol=1e-12 * max(abs(va), abs(vb), 1e-300), rtol=1e-12
    )
    lam = tracked(v)
    return (
        float(v),
        float(abs(lam.imag)),
        "destabilising" if (rising == (vb > va)) else "stabilising",
    )
