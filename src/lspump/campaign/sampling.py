"""The designs of a campaign: sample points per chunk, independent of how the work is split.

Design ``i`` of a spec is always the same point, whichever chunk, worker or run computes it:

* ``grid``: the mixed-radix index of ``i`` over the keys' axes (first key slowest, as
  :func:`itertools.product`);
* ``sobol``, ``halton``: row ``i`` of the scrambled sequence of :mod:`scipy.stats.qmc` seeded
  with ``seed`` (``fast_forward`` to the chunk's first row, bit-identical to slicing the whole
  sequence); ``lhs``: row ``i`` of the seeded Latin hypercube of all ``n`` points (generated
  whole, ``n x d`` numbers, cached per process);
* ``saltelli``: row ``i`` of SALib's Saltelli design (``SALib.sample.sobol.sample``, first-order
  and total indices, ``n (d + 2)`` rows; log-scaled keys sampled uniformly in their
  logarithm);
* ``montecarlo``: the nominal values plus draws of the generator
  ``numpy.random.default_rng([seed, i])`` (``standard_normal(d)`` and ``random(d)``, one pair
  per design): ``nominal + sd z`` (normal), ``nominal + half_width (2 u - 1)`` (uniform).

Level subsets: design ``i`` runs level ``L`` with ``fraction < 1`` when a counter-based hash
(splitmix64 of ``seed``, ``L`` and ``i``) mapped to [0, 1) is below the fraction.
"""

from __future__ import annotations

import warnings
from functools import lru_cache

import numpy as np

from .spec import LEVELS, CampaignSpec

__all__ = ["design_values", "unit_samples", "level_mask", "level_totals", "salib_problem"]


def unit_samples(spec: CampaignSpec, start: int, stop: int) -> np.ndarray:
    """Rows ``start..stop-1`` of the sampler's points in the unit cube, ``(m, d)``
    (samplers other than grid, saltelli and montecarlo).

    Parameters
    ----------
    spec : CampaignSpec
        The campaign.
    start, stop : int
        The rows ``start .. stop − 1``, 0 <= start <= stop.
    """
    from scipy.stats import qmc

    d = len(spec.vary)
    m = stop - start
    if spec.sampler == "lhs":
        return _lhs(d, spec.n, spec.seed)[start:stop]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Sobol' balance warning for n not a power of 2
        if spec.sampler == "sobol":
            eng = qmc.Sobol(d, scramble=True, seed=spec.seed)
        elif spec.sampler == "halton":
            eng = qmc.Halton(d, scramble=True, seed=spec.seed)
        else:  # pragma: no cover - guarded by the spec
            raise ValueError(spec.sampler)
        if start:
            eng.fast_forward(start)
        return eng.random(m)


@lru_cache(maxsize=2)
def _lhs(d: int, n: int, seed: int) -> np.ndarray:
    from scipy.stats import qmc

    out = qmc.LatinHypercube(d, seed=seed).random(n)
    out.flags.writeable = False
    return out


_SALTELLI: dict[str, np.ndarray] = {}


def _saltelli(spec: CampaignSpec) -> np.ndarray:
    """The whole Saltelli matrix [SI] of a spec (cached per process, two specs at most)."""
    from SALib.sample import sobol as saltelli

    key = spec.spec_hash
    if key in _SALTELLI:
        return _SALTELLI[key]
    X = saltelli.sample(
        salib_problem(spec), spec.n, calc_second_order=False, scramble=True, seed=spec.seed
    )
    out = np.column_stack(
        [np.exp(X[:, j]) if v.scale == "log" else X[:, j] for j, v in enumerate(spec.vary)]
    )
    out.flags.writeable = False
    if len(_SALTELLI) >= 2:
        _SALTELLI.clear()
    _SALTELLI[key] = out
    return out


def salib_problem(spec: CampaignSpec) -> dict:
    """The SALib problem: log-scaled keys in their natural logarithm.

    Parameters
    ----------
    spec : CampaignSpec
        The campaign.
    """
    bounds = [
        [float(np.log(v.low)), float(np.log(v.high))] if v.scale == "log" else [v.low, v.high]
        for v in spec.vary
    ]
    return {"num_vars": len(spec.vary), "names": [v.key for v in spec.vary], "bounds": bounds}


def design_values(spec: CampaignSpec, start: int, stop: int) -> np.ndarray:
    """The values [SI] of :attr:`CampaignSpec.keys` for designs ``start..stop-1``, ``(m, d)``.

    Parameters
    ----------
    spec : CampaignSpec
        The campaign.
    start, stop : int
        The designs ``start .. stop − 1``, 0 <= start <= stop.
    """
    idx = np.arange(start, stop)
    if spec.sampler == "grid":
        axes = [v.axis() for v in spec.vary]
        sub = np.unravel_index(idx, tuple(len(a) for a in axes))
        return np.column_stack([a[s] for a, s in zip(axes, sub)])
    if spec.sampler == "saltelli":
        return np.array(_saltelli(spec)[start:stop])
    if spec.sampler == "montecarlo":
        tol = spec.tolerance
        out = np.empty((idx.size, len(tol)))
        for r, i in enumerate(idx):
            g = np.random.default_rng([spec.seed, int(i)])
            z = g.standard_normal(len(tol))
            u = g.random(len(tol))
            for j, t in enumerate(tol):
                w = t.absolute_width
                out[r, j] = t.nominal + (w * z[j] if t.dist == "normal" else w * (2 * u[j] - 1))
        return out
    U = unit_samples(spec, start, stop)
    return np.column_stack([v.from_unit(U[:, j]) for j, v in enumerate(spec.vary)])


_M64 = np.uint64(0xFFFFFFFFFFFFFFFF)


def _splitmix(x: np.ndarray) -> np.ndarray:
    with np.errstate(over="ignore"):
        z = x + np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        return z ^ (z >> np.uint64(31))


def level_mask(spec: CampaignSpec, level: str, start: int, stop: int) -> np.ndarray:
    """Which of designs ``start..stop-1`` run ``level`` (all for fraction 1).

    Parameters
    ----------
    spec : CampaignSpec
        The campaign.
    level : {"eig", "df", "orbit", "sim"}
        The analysis level.
    start, stop : int
        The designs ``start .. stop − 1`` (a chunk), 0 <= start <= stop.
    """
    m = stop - start
    if level not in spec.levels:
        return np.zeros(m, bool)
    f = spec.fraction(level)
    if f >= 1.0:
        return np.ones(m, bool)
    key = _splitmix(
        np.array([spec.seed & 0xFFFFFFFFFFFFFFFF], dtype=np.uint64)
        ^ np.uint64(0x5EED0000 + LEVELS.index(level))
    )
    h = _splitmix(key ^ np.arange(start, stop, dtype=np.uint64))
    u = (h >> np.uint64(11)).astype(np.float64) * 2.0**-53
    return u < f


def level_totals(spec: CampaignSpec) -> dict[str, int]:
    """How many designs each level runs on (before the ``orbit`` level's restriction to
    unstable designs), counted in blocks (memory flat in the number of designs).

    Parameters
    ----------
    spec : CampaignSpec
        The campaign.
    """
    out = {}
    for lv in spec.levels:
        tot = 0
        for a in range(0, spec.n_designs, 1_000_000):
            tot += int(level_mask(spec, lv, a, min(a + 1_000_000, spec.n_designs)).sum())
        out[lv] = tot
    return out
