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
import numbers
from dataclasses import dataclass, field

import numpy as np

from ..errors import LspumpError, LspumpTypeError
from ..model import equations as model
from ..model.parameters import Parameters, check_key
from ..model.sets import ParameterSet, as_params
from ..results import Result
from ..solve.operating_point import trim

__all__ = ["RootLocus", "root_locus", "track_modes", "mode_match"]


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
    S = model.state_scale(params)
    J = op.jacobian() * S[None, :] / S[:, None]
    lam, V = np.linalg.eig(J)
    V = V / np.linalg.norm(V, axis=0, keepdims=True)
    return lam, V, op


def mode_match(lam0, V0, lam1, V1) -> tuple[np.ndarray, float]:
    """``(perm, worst)``: mode j of the new set that continues mode i of the old one
    (``lam1[perm[i]]``), maximising Σ|v_i^H w_j| with the relative eigenvalue distance as a
    tie-breaker; ``worst`` is the smallest |v_i^H w_perm(i)| of the assignment."""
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
    step, ``extra`` the number of intermediate values inserted."""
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


@dataclass
class RootLocus(Result):
    """Root loci of one or more one-parameter sweeps (each from the base design).

    ``loci``: one dict per key with ``key``, ``unit``, ``values`` (n,), ``eigenvalues``
    (n, n_states) complex [rad/s] in tracked order, ``ok`` (equilibrium found), ``critical``
    (n,) the critical mode, ``critical_index``, ``crossings`` (list of dicts: ``value``,
    ``frequency_hz``, ``imag``, ``real`` (= 0), ``direction`` "destabilising"/"stabilising"
    with increasing value, ``mode`` (its column), ``critical``, ``kind`` "hopf" (a complex pair crosses
    continuously), "real" (a real eigenvalue crosses) or "jump" (the
    eigenvectors cannot be followed across it: the equilibrium's eigenvalues change
    discontinuously, e.g. where a stop engages), ``continuous``), ``worst_match`` and ``inserted`` (tracking quality), ``branches``."""

    parameter_set: str
    loci: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """The ``lspump rlocus --json`` document (docs/future-work.md)."""
        out = []
        for loc in self.loci:
            ev = loc["eigenvalues"]
            out.append(
                {
                    "key": loc["key"],
                    "unit": loc["unit"],
                    "values": [float(v) for v in loc["values"]],
                    "eigenvalues": [
                        [
                            None if not np.isfinite(e) else [float(e.real), float(e.imag)]
                            for e in row
                        ]
                        for row in ev
                    ],
                    "critical_mode": [
                        None if not np.isfinite(e) else [float(e.real), float(e.imag)]
                        for e in loc["critical"]
                    ],
                    "crossings": loc["crossings"],
                    "stable": [
                        None if not o else bool(np.all(row.real < 0))
                        for o, row in zip(loc["ok"], ev)
                    ],
                    "branch": loc["branches"],
                    "worst_match": loc["worst_match"],
                    "inserted_steps": loc["inserted"],
                }
            )
        return {"parameter_set": self.parameter_set, "loci": out}

    def summary(self) -> str:
        lines = []
        for loc in self.loci:
            c0, c1 = loc["critical"][0], loc["critical"][-1]
            lines.append(
                f"{loc['key']} = {loc['values'][0]:.5g} .. {loc['values'][-1]:.5g} "
                f"{loc['unit']} ({len(loc['values'])} values): critical mode "
                f"{c0.real:.4g}{c0.imag:+.4g}j -> {c1.real:.4g}{c1.imag:+.4g}j rad/s; "
                f"worst eigenvector match {loc['worst_match']:.3f}"
            )
            if not loc["crossings"]:
                lines.append("  no crossing of the imaginary axis")
            for c in loc["crossings"]:
                if c.get("kind") == "jump":
                    lines.append(
                        f"  jump across the imaginary axis at {loc['key']} = "
                        f"{c['value']:.7g} {loc['unit']} ({c['direction']} with "
                        f"increasing {loc['key']}; eigenvectors not continuous: not a "
                        f"Hopf point)"
                    )
                    continue
                lines.append(
                    f"  crossing at {loc['key']} = {c['value']:.7g} {loc['unit']}, "
                    f"{c['frequency_hz']:.4g} Hz, {c['direction']} with increasing "
                    f"{loc['key']}" + ("" if c.get("critical", True) else " (another mode)")
                )
        return "\n".join(lines)

    def to_frame(self):
        """One row per key and value: the critical mode and max Re of all modes."""
        import pandas as pd

        rows = []
        for loc in self.loci:
            for v, c, row, o in zip(loc["values"], loc["critical"], loc["eigenvalues"], loc["ok"]):
                rows.append(
                    {
                        "key": loc["key"],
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
    return isinstance(x, numbers.Real) and not isinstance(x, bool) and math.isfinite(float(x))


def _count(k, what: str) -> int:
    """A number of values: an integer 2..2000."""
    if isinstance(k, bool) or not isinstance(k, numbers.Integral) or not 2 <= int(k) <= 2000:
        raise LspumpError(f"{what}: the number of values must be an integer 2..2000, got {k!r}")
    return int(k)


def _parse_value(key: str, v):
    f = check_key(key)
    if f.metadata.get("check") != "number":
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
    n = _count(n, "root_locus: n")
    if progress is not None and not callable(progress):
        raise LspumpTypeError(
            f"root_locus: progress must be a callable or None, got {type(progress).__name__}"
        )
    if (
        not isinstance(min_match, numbers.Real)
        or isinstance(min_match, bool)
        or not 0.0 < float(min_match) <= 1.0
    ):
        raise LspumpError(
            f"root_locus: min_match (the eigenvector match that counts as the same mode) must "
            f"be a number in (0, 1], got {min_match!r}"
        )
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
        f = _parse_value(key, spec)
        if isinstance(spec, tuple):  # a range (start, stop[, n])
            if len(spec) not in (2, 3) or not all(_real(x) for x in spec[:2]):
                raise LspumpError(
                    f"root locus: {key}: a range is (start, stop[, n]) with numbers in SI, got "
                    f"{spec!r}"
                )
            a_, b_ = float(spec[0]), float(spec[1])
            k = _count(spec[2], f"root locus: {key} n") if len(spec) == 3 else n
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
    critical = E[:, crit]
    # every tracked mode's crossings (one member of a conjugate pair), the critical one first
    crossings = []
    for j in [crit] + [m for m in range(E.shape[1]) if m != crit]:
        for a, b in zip(idx_ok[:-1], idx_ok[1:]):
            if b != a + 1:
                continue
            ra, rb = E[a, j].real, E[b, j].real
            if not np.sign(ra) * np.sign(rb) < 0 or E[a, j].imag < -1e-9 * abs(E[a, j]):
                continue
            c = _refine(values[a], values[b], E[a], j, eig_at, min_match, key, ra < rb)
            # a crossing the eigenvectors cannot follow (match below min_match across the
            # step, after the halvings) is a jump of the equilibrium's eigenvalues (a stop
            # engaging, a change of branch), not a Hopf point
            c["continuous"] = bool(np.isfinite(matches[b]) and matches[b] >= min_match)
            c["kind"] = ("hopf" if c["imag"] > 0 else "real") if c["continuous"] else "jump"
            c["mode"] = int(j)
            c["critical"] = bool(j == crit)
            if any(
                abs(c["value"] - o["value"]) <= 1e-9 * max(abs(c["value"]), 1e-300)
                and abs(c["imag"] - o["imag"]) <= 1e-6 * max(c["imag"], 1.0)
                for o in crossings
            ):
                continue  # the same crossing seen through another member of a pair
            crossings.append(c)
    crossings.sort(key=lambda c: c["value"])
    return {
        "key": key,
        "unit": unit,
        "values": values,
        "eigenvalues": E,
        "ok": ok,
        "critical": critical,
        "critical_index": int(crit),
        "crossings": crossings,
        "worst_match": float(np.nanmin(matches)) if np.isfinite(matches).any() else 1.0,
        "inserted": int(extra),
        "branches": branches,
    }


def _refine(va, vb, lam_a, j, eig_at, min_match, key, rising) -> dict:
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
    return {
        "value": float(v),
        "real": 0.0,
        "imag": float(abs(lam.imag)),
        "frequency_hz": float(abs(lam.imag) / (2 * math.pi)),
        "direction": "destabilising" if (rising == (vb > va)) else "stabilising",
    }
