"""What a campaign tells: the probability of hunting with its interval, stability maps and
the stable/hunting boundary, global sensitivity indices, and how the predictions compare.

* :func:`summarize`: designs analysed, unstable (the eigenvalue verdict: an operating point
  with an eigenvalue in the right half plane, or none at all), the fraction with its 95 %
  Wilson score interval (:func:`wilson_interval`), and per level the fractions that predict
  (``df``) or show (``sim``, ``orbit``) a limit cycle.
* :func:`stability_map`: the designs projected on two keys, binned (log bins for log-scaled
  keys): count, fraction unstable and mean stability margin per bin; :func:`boundary`: the
  stable/hunting boundary on it (the 0.5 contour of the fraction unstable; on a two-key grid
  the zero contour of the margin itself).
* :func:`sobol_indices`: first-order and total Sobol indices (SALib, Saltelli's estimator)
  of the stability margin ``max_real`` and, where every design has one, of the cycle
  amplitude (``sim_amplitude``, ``orbit_amplitude_x6``), with 95 % bootstrap intervals; for
  the other random samplers :func:`first_order_indices` (SALib's RBD-FAST).
* :func:`confusion_matrices`: each predictor (eigenvalues, the describing function of each
  case, either case) against each truth (the nonlinear simulation, the exact orbit) over the
  designs that have both.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import LspumpError
from .sampling import salib_problem
from .spec import CampaignSpec

__all__ = [
    "wilson_interval",
    "summarize",
    "summary_columns",
    "stability_map",
    "boundary",
    "sobol_indices",
    "first_order_indices",
    "confusion_matrices",
    "Z95",
]

Z95 = 1.959963984540054


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float] | None:
    """The Wilson score interval of a proportion k/n (default 95 %); ``None`` for n = 0."""
    if n <= 0:
        return None
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def _prop(mask) -> dict:
    m = np.asarray(mask, dtype=bool)
    n, k = int(m.size), int(m.sum())
    ci = wilson_interval(k, n)
    return {"n": n, "count": k, "fraction": k / n if n else None, "ci95": list(ci) if ci else None}


def summary_columns(spec: CampaignSpec) -> list[str]:
    cols = ["valid", "eig_status", "stable", "max_real", "critical_hz"]
    if "df" in spec.levels:
        cols += ["df_done", "df_limit_cycle"] + [f"df_{c}_limit_cycle" for c in spec.cases]
    if "sim" in spec.levels:
        cols += ["sim_done", "sim_status", "sim_hunts"]
    if "orbit" in spec.levels:
        cols += ["orbit_done", "orbit_status", "orbit_converged", "orbit_stable"]
    return cols


def _bool(series) -> np.ndarray:
    return np.asarray(series.fillna(False).astype(bool))


def summarize(df, spec: CampaignSpec) -> dict[str, Any]:
    """The campaign's numbers (the ``summary`` of ``lspump campaign run/report --json``)."""
    n_done = len(df)
    out: dict[str, Any] = {
        "n_designs": spec.n_designs,
        "n_done": n_done,
        "complete": n_done == spec.n_designs,
    }
    if n_done == 0:
        out.update(n_analysed=0, n_unstable=0, fraction_unstable=None, ci95=None)
        return out
    valid = _bool(df["valid"])
    no_eq = valid & np.asarray(df["eig_status"] == "no equilibrium")
    unstable = valid & ~_bool(df["stable"])
    n = int(valid.sum())
    k = int(unstable.sum())
    ci = wilson_interval(k, n)
    mr = np.asarray(df["max_real"], dtype=float)[valid]
    mr = mr[np.isfinite(mr)]
    out.update(
        n_invalid=int((~valid).sum()),
        n_analysed=n,
        n_no_equilibrium=int(no_eq.sum()),
        n_unstable=k,
        fraction_unstable=k / n if n else None,
        ci95=list(ci) if ci else None,
        interval="Wilson score, 95 %",
        max_real_quantiles={q: float(np.quantile(mr, q / 100)) for q in (5, 50, 95)}
        if mr.size
        else None,
    )
    if "df" in spec.levels:
        done = valid & _bool(df["df_done"])
        d = {"any": _prop(_bool(df["df_limit_cycle"])[done])}
        for c in spec.cases:
            d[c] = _prop(_bool(df[f"df_{c}_limit_cycle"])[done])
        out["df_limit_cycle"] = d
    if "sim" in spec.levels:
        ok = (
            valid
            & _bool(df["sim_done"])
            & np.asarray(df["sim_status"].fillna("").str.startswith("ok"))
        )
        out["sim_hunts"] = _prop(_bool(df["sim_hunts"])[ok])
        out["sim_failed"] = int((valid & _bool(df["sim_done"])).sum() - ok.sum())
    if "orbit" in spec.levels:
        tried = valid & _bool(df["orbit_done"]) & np.asarray(df["orbit_status"] != "stable design")
        out["orbit"] = {
            "tried": int(tried.sum()),
            "converged": int((_bool(df["orbit_converged"]) & tried).sum()),
            "stable_cycles": int(
                (_bool(df["orbit_converged"]) & _bool(df["orbit_stable"]) & tried).sum()
            ),
        }
    return out


# ---------------------------------------------------------------------- maps
def _key_scale(spec: CampaignSpec, key: str) -> str:
    for v in spec.vary:
        if v.key == key:
            return v.scale
    return "linear"


def stability_map(df, spec: CampaignSpec, x: str, y: str, bins: int | None = None) -> dict:
    """The designs projected on keys ``x`` and ``y``: bin edges, and per bin (rows: y, columns:
    x) the number of designs, the fraction unstable and the mean ``max_real`` [rad/s]. On a
    grid with both keys varied the bins are the grid's own points."""
    for k in (x, y):
        if k not in spec.keys:
            raise LspumpError(f"map: {k!r} is not a key of this campaign ({', '.join(spec.keys)})")
    if x == y:
        raise LspumpError("map: give two different keys")
    valid = _bool(df["valid"])
    X = np.asarray(df[x], dtype=float)[valid]
    Y = np.asarray(df[y], dtype=float)[valid]
    unstable = ~_bool(df["stable"])[valid]
    mr = np.asarray(df["max_real"], dtype=float)[valid]
    logs = {k: _key_scale(spec, k) == "log" for k in (x, y)}
    edges = {}
    grid = spec.sampler == "grid"
    for k, vals in ((x, X), (y, Y)):
        if grid:
            ax = next(v for v in spec.vary if v.key == k).axis()
            t = np.log(ax) if logs[k] else ax
            if t.size > 1:
                mid = (t[1:] + t[:-1]) / 2
                e = np.r_[t[0] - (mid[0] - t[0]), mid, t[-1] + (t[-1] - mid[-1])]
            else:
                e = np.array([t[0] - 0.5, t[0] + 0.5])
        else:
            nb = bins or int(np.clip(math.sqrt(max(len(X), 1) / 5), 4, 40))
            t = np.log(vals) if logs[k] else vals
            lo, hi = (float(t.min()), float(t.max())) if t.size else (0.0, 1.0)
            if hi == lo:
                hi = lo + 1.0
            e = np.linspace(lo, hi, nb + 1)
        edges[k] = e
    tx = np.log(X) if logs[x] else X
    ty = np.log(Y) if logs[y] else Y
    ix = np.clip(np.searchsorted(edges[x], tx, side="right") - 1, 0, len(edges[x]) - 2)
    iy = np.clip(np.searchsorted(edges[y], ty, side="right") - 1, 0, len(edges[y]) - 2)
    shape = (len(edges[y]) - 1, len(edges[x]) - 1)
    count = np.zeros(shape)
    np.add.at(count, (iy, ix), 1)
    n_un = np.zeros(shape)
    np.add.at(n_un, (iy, ix), unstable.astype(float))
    fin = np.isfinite(mr)
    s_mr = np.zeros(shape)
    n_mr = np.zeros(shape)
    np.add.at(s_mr, (iy[fin], ix[fin]), mr[fin])
    np.add.at(n_mr, (iy[fin], ix[fin]), 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(count > 0, n_un / count, np.nan)
        mean_mr = np.where(n_mr > 0, s_mr / n_mr, np.nan)
    back = {k: (np.exp(edges[k]) if logs[k] else edges[k]) for k in (x, y)}
    return {
        "x": x,
        "y": y,
        "log_x": logs[x],
        "log_y": logs[y],
        "grid": grid,
        "x_edges": back[x],
        "y_edges": back[y],
        "count": count,
        "fraction_unstable": frac,
        "mean_max_real": mean_mr,
        "points": {"x": X, "y": Y, "unstable": unstable},
    }


def boundary(m: dict) -> list[np.ndarray]:
    """The stable/hunting boundary on a :func:`stability_map`: polylines ``(k, 2)`` of
    ``(x, y)`` points [SI]; the zero contour of the margin on a two-key grid, else the 0.5
    contour of the fraction unstable (empty bins left out)."""
    import contourpy

    def centres(e, log):
        t = np.log(e) if log else e
        c = (t[1:] + t[:-1]) / 2
        return c

    cx, cy = centres(m["x_edges"], m["log_x"]), centres(m["y_edges"], m["log_y"])
    if len(cx) < 2 or len(cy) < 2:
        return []
    if m["grid"] and np.isfinite(m["mean_max_real"]).any():
        z, level = m["mean_max_real"], 0.0
    else:
        z, level = m["fraction_unstable"], 0.5
    zm = np.ma.masked_invalid(z)
    lines = contourpy.contour_generator(x=cx, y=cy, z=zm).lines(level)
    out = []
    for ln in lines:
        ln = np.asarray(ln, dtype=float)
        if ln.shape[0] < 2:
            continue
        xs = np.exp(ln[:, 0]) if m["log_x"] else ln[:, 0]
        ys = np.exp(ln[:, 1]) if m["log_y"] else ln[:, 1]
        out.append(np.column_stack([xs, ys]))
    return out


# ---------------------------------------------------------------------- sensitivity indices
def _outputs(df, spec: CampaignSpec) -> dict[str, np.ndarray]:
    out = {"max_real": np.asarray(df["max_real"], dtype=float)}
    if "sim" in spec.levels and spec.fraction("sim") >= 1:
        amp = np.asarray(df["sim_amplitude"], dtype=float)
        out["sim_amplitude"] = amp
    if "orbit" in spec.levels and spec.fraction("orbit") >= 1:
        st = df["orbit_status"].fillna("")
        amp = np.asarray(df["orbit_amplitude_x6"], dtype=float)
        amp = np.where(
            np.asarray(st == "stable design") | np.asarray(st.str.startswith("no cycle")), 0.0, amp
        )
        out["orbit_amplitude_x6"] = amp
    return out


def sobol_indices(df, spec: CampaignSpec) -> list[dict]:
    """Sobol indices (first order ``S1``, total ``ST``, their 95 % bootstrap half-widths)
    per output; needs the ``saltelli`` sampler and every design done. An output some design
    lacks (no equilibrium, a failed simulation) is reported with its ``error``."""
    if spec.sampler != "saltelli":
        raise LspumpError(
            f'Sobol indices need the Saltelli design (sampler = "saltelli"); '
            f"this campaign's sampler is {spec.sampler!r}"
        )
    if len(df) != spec.n_designs:
        raise LspumpError(
            f"Sobol indices need every design: {len(df)} of {spec.n_designs} are "
            "done (run the campaign again to finish)"
        )
    from SALib.analyze import sobol

    df = df.sort_values("design")
    problem = salib_problem(spec)
    res: list[dict[str, Any]] = []
    for name, Y in _outputs(df, spec).items():
        bad = int((~np.isfinite(Y)).sum())
        if bad:
            res.append(
                {
                    "output": name,
                    "error": f"{bad} design(s) have no {name} (no "
                    "equilibrium or a failed run): the estimator needs every design",
                }
            )
            continue
        if np.ptp(Y) == 0:
            res.append({"output": name, "error": f"{name} is the same for every design"})
            continue
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            S = sobol.analyze(
                problem,
                Y,
                calc_second_order=False,
                num_resamples=200,
                conf_level=0.95,
                seed=spec.seed,
            )
        res.append(
            {
                "output": name,
                "method": "Sobol (Saltelli 2010 / Jansen, SALib)",
                "keys": list(problem["names"]),
                "S1": [float(v) for v in S["S1"]],
                "S1_conf": [float(v) for v in S["S1_conf"]],
                "ST": [float(v) for v in S["ST"]],
                "ST_conf": [float(v) for v in S["ST_conf"]],
            }
        )
    return res


def first_order_indices(df, spec: CampaignSpec) -> list[dict]:
    """First-order indices by RBD-FAST (SALib) from a random design (lhs, sobol, halton,
    montecarlo): which key (or tolerance) drives the margin, without a Saltelli design."""
    if spec.sampler in ("grid", "saltelli"):
        raise LspumpError(
            f"first-order indices by RBD-FAST need a random sample, not {spec.sampler!r}"
        )
    from SALib.analyze import rbd_fast

    df = df.sort_values("design")
    X = np.column_stack([np.asarray(df[k], dtype=float) for k in spec.keys])
    for j, k in enumerate(spec.keys):
        if _key_scale(spec, k) == "log":
            X[:, j] = np.log(X[:, j])
    problem = {
        "num_vars": len(spec.keys),
        "names": list(spec.keys),
        "bounds": [[float(X[:, j].min()), float(X[:, j].max())] for j in range(X.shape[1])],
    }
    res: list[dict[str, Any]] = []
    for name, Y in _outputs(df, spec).items():
        ok = np.isfinite(Y)
        if ok.sum() < 40:
            res.append(
                {
                    "output": name,
                    "error": f"{int(ok.sum())} designs with a {name}: RBD-FAST needs at least 40",
                }
            )
            continue
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            S = rbd_fast.analyze(
                problem, X[ok], Y[ok], M=10, num_resamples=200, conf_level=0.95, seed=spec.seed
            )
        res.append(
            {
                "output": name,
                "method": "RBD-FAST (SALib)",
                "keys": list(spec.keys),
                "n": int(ok.sum()),
                "S1": [float(v) for v in S["S1"]],
                "S1_conf": [float(v) for v in S["S1_conf"]],
                "excluded": int((~ok).sum()),
            }
        )
    return res


# ---------------------------------------------------------------------- confusion matrices
def confusion_matrices(df, spec: CampaignSpec) -> list[dict]:
    """Each predictor against each truth over the designs that have both: counts ``tp``
    (predicted and seen), ``fp``, ``fn``, ``tn``, ``accuracy``, ``true_positive_rate``,
    ``true_negative_rate``. Predictors: ``eigenvalues`` (unstable), ``df_<case>`` and
    ``df_any`` (a stable limit cycle predicted). Truths: ``simulation`` (sustained or growing
    oscillation of the actuator), ``orbit`` (a converged, stable periodic orbit; only designs
    where the orbit level ran, i.e. unstable ones)."""
    valid = _bool(df["valid"])
    preds = {"eigenvalues": (valid, valid & ~_bool(df["stable"]))}
    if "df" in spec.levels:
        done = valid & _bool(df["df_done"])
        for c in spec.cases:
            preds[f"df_{c}"] = (done, _bool(df[f"df_{c}_limit_cycle"]))
        if len(spec.cases) > 1:
            preds["df_any"] = (done, _bool(df["df_limit_cycle"]))
    truths = {}
    if "sim" in spec.levels:
        ok = (
            valid
            & _bool(df["sim_done"])
            & np.asarray(df["sim_status"].fillna("").str.startswith("ok"))
        )
        truths["simulation"] = (ok, _bool(df["sim_hunts"]))
    if "orbit" in spec.levels:
        st = df["orbit_status"].fillna("")
        ok = (
            valid
            & _bool(df["orbit_done"])
            & np.asarray(
                (st == "converged") | (st == "not converged") | st.str.startswith("no cycle")
            )
        )
        truths["orbit"] = (ok, _bool(df["orbit_converged"]) & _bool(df["orbit_stable"]))
    out = []
    for tn_, (tmask, tval) in truths.items():
        for pn, (pmask, pval) in preds.items():
            m = tmask & pmask
            p, t = pval[m], tval[m]
            tp, fp = int((p & t).sum()), int((p & ~t).sum())
            fn, tn = int((~p & t).sum()), int((~p & ~t).sum())
            n = tp + fp + fn + tn
            out.append(
                {
                    "predictor": pn,
                    "truth": tn_,
                    "n": n,
                    "tp": tp,
                    "fp": fp,
                    "fn": fn,
                    "tn": tn,
                    "accuracy": (tp + tn) / n if n else None,
                    "true_positive_rate": tp / (tp + fn) if tp + fn else None,
                    "true_negative_rate": tn / (tn + fp) if tn + fp else None,
                }
            )
    return out
