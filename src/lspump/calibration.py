"""Least-squares calibration of model parameters against test-bed runs (beyond the thesis's
trial and error, Ch. 4.1).

The residual is the discharge-pressure error (model - data) of every run on its 1 kHz grid,
optionally thinned. Every fitted key is a :class:`~lspump.parameters.Parameters` field, the margin
droop too (``ls_droop``, ``ls_droop_knee``: part of the model, Ch. 4.1). Parameters are
log-scaled (positive ones) or linearly scaled (``ls_droop``, ``margin``, ``ls_droop_knee``, ...)
so the optimizer works on O(1) variables. Confidence intervals (95 %) come from the
Jacobian at the optimum: cov = s² (JᵀJ)⁻¹ with s² = RSS / (n - k), mapped to physical units by
the delta method; the correlation matrix is reported too (beta and V_pd, for example, only act
through beta/V_pd and are fully correlated when fitted together).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .errors import LspumpError
from .io import atomic_write
from .parameters import Parameters, ParameterSet, check_key
from .validation import TestData, dumps_toml, resample, simulate_test

#: keys fitted on a linear scale, with default bounds start +- 30 % (ls_droop: 0 .. 0.5)
_LINEAR = ("ls_droop", "ls_droop_knee", "margin", "y_p", "x_p")
#: start value of ls_droop when the set has none (0 is a bound and a poor scale reference)
_DROOP_START = 0.01


def _bounds(key: str, v0: float, given: Mapping[str, tuple[float, float]] | None):
    if given and key in given:
        lo, hi = map(float, given[key])
    elif key == "ls_droop":
        lo, hi = 0.0, 0.5
    elif key in _LINEAR:
        lo, hi = v0 - 0.3 * abs(v0), v0 + 0.3 * abs(v0)
    else:
        lo, hi = v0 / 10.0, v0 * 10.0
    if not lo < hi:
        raise LspumpError(f"bounds for {key}: low {lo} must be below high {hi}")
    return lo, hi


@dataclass
class CalibrationResult:
    """Estimates, 95 % intervals, correlation and fit quality."""

    keys: list[str]
    start: dict[str, float]
    values: dict[str, float]
    ci_low: dict[str, float]
    ci_high: dict[str, float]
    std: dict[str, float]
    correlation: np.ndarray
    rmse_before: float
    rmse_after: float
    params: Parameters
    base_name: str
    n_residuals: int
    nfev: int
    message: str

    def to_dict(self) -> dict:
        return {
            "estimates": {k: {"value": self.values[k], "ci_low": self.ci_low[k],
                              "ci_high": self.ci_high[k], "start": self.start[k],
                              "std": self.std[k]} for k in self.keys},
            "correlation": {"keys": self.keys,
                            "matrix": [[float(x) for x in row] for row in self.correlation]},
            "rmse_before_pa": self.rmse_before, "rmse_after_pa": self.rmse_after,
            "n_residuals": self.n_residuals, "nfev": self.nfev, "message": self.message,
            "base": self.base_name,
        }

    def to_json(self, **kw) -> str:
        return json.dumps(self.to_dict(), **kw)

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame([{"key": k, "start": self.start[k], "value": self.values[k],
                              "ci_low": self.ci_low[k], "ci_high": self.ci_high[k]}
                             for k in self.keys])

    def summary(self) -> str:
        lines = [f"calibration of {', '.join(self.keys)} against {self.n_residuals} residuals: "
                 f"RMSE {self.rmse_before / 1e3:.1f} kPa -> {self.rmse_after / 1e3:.1f} kPa"]
        for k in self.keys:
            lines.append(f"  {k:8s} {self.start[k]:.5g} -> {self.values[k]:.5g}  "
                         f"95% CI [{self.ci_low[k]:.5g}, {self.ci_high[k]:.5g}]")
        return "\n".join(lines)

    def plot(self):
        from .plotting import _plt

        plt = _plt()
        fig, ax = plt.subplots(figsize=(4 + 0.4 * len(self.keys), 3.5))
        im = ax.imshow(self.correlation, vmin=-1, vmax=1, cmap="coolwarm")
        ax.set_xticks(range(len(self.keys)), self.keys, rotation=45)
        ax.set_yticks(range(len(self.keys)), self.keys)
        fig.colorbar(im, ax=ax)
        ax.set_title("correlation of estimates", fontsize=9)
        fig.tight_layout()
        return {"correlation": fig}

    def write_toml(self, path: str | os.PathLike) -> Path:
        """Write the calibrated set (``[meta] base = <original>``, fitted values with units)
        atomically; :func:`lspump.parameters.load_set` reads it back."""
        path = Path(path)
        if path.suffix != ".toml":
            raise LspumpError(f"output file {path}: use a .toml suffix")
        fields = {f.name: f for f in dataclasses.fields(Parameters)}
        params: dict[str, Any] = {}
        for k in self.keys:
            params[k] = {"value": float(self.values[k]), "unit": fields[k].metadata["unit"] or "-",
                         "source": f"calibrated, 95% CI [{self.ci_low[k]:.6g}, "
                                   f"{self.ci_high[k]:.6g}]"}
        meta: dict[str, Any] = {"name": path.stem, "base": self.base_name,
                                "title": f"{self.base_name} calibrated by lspump calibrate",
                                "source": "lspump.calibration least squares",
                                "load_model": "testbed",
                                "notes": f"RMSE {self.rmse_before:.6g} Pa -> "
                                         f"{self.rmse_after:.6g} Pa"}
        doc = {"meta": meta, "parameters": params}
        atomic_write(path, lambda tmp: Path(tmp).write_text(dumps_toml(doc)))
        return path


def calibrate(params: Parameters | ParameterSet, data: TestData | Sequence[TestData],
              fit: Sequence[str], *, bounds: Mapping[str, tuple[float, float]] | None = None,
              thin: int = 2, max_nfev: int = 30, diff_step: float = 1e-2,
              base_name: str | None = None, sim_kw: Mapping[str, Any] | None = None,
              progress: Callable[[int, float], None] | None = None) -> CalibrationResult:
    """Least-squares estimate of the parameters ``fit`` against one or several runs.

    ``fit`` keys are :class:`Parameters` fields (beta, V_pd, V_c, margin, K_SVA, K_SV, K_AG,
    ``ls_droop``, ``ls_droop_knee``, ...). An ``ls_droop`` of 0 in ``params`` starts at 0.01.
    ``thin`` keeps every n-th residual sample (speed); ``progress(nfev, rmse)`` after each
    model evaluation.
    """
    from scipy.optimize import least_squares

    if isinstance(params, ParameterSet):
        base_name = base_name or params.name
        params = params.params
    base_name = base_name or "table2"
    runs = [data] if isinstance(data, TestData) else list(data)
    if not runs:
        raise LspumpError("calibrate: no data runs given")
    keys = list(dict.fromkeys(fit))
    if not keys:
        raise LspumpError("calibrate: --fit needs at least one parameter")
    for k in keys:
        check_key(k)
        if k == "load_model":
            raise LspumpError("load_model cannot be fitted")
    if "ls_droop" in keys and params.ls_droop == 0.0:
        params = params.replace(ls_droop=_DROOP_START)
    start = {k: float(getattr(params, k)) for k in keys}
    bnd = {k: _bounds(k, start[k], bounds) for k in keys}
    log = {k: (k not in _LINEAR and bnd[k][0] > 0) for k in keys}
    for k in keys:
        lo, hi = bnd[k]
        if not lo <= start[k] <= hi:
            raise LspumpError(f"start value of {k} ({start[k]:g}) is outside its bounds "
                              f"[{lo:g}, {hi:g}]")
    ref = {k: (start[k] if start[k] != 0 else (bnd[k][1] - bnd[k][0])) for k in keys}

    def to_phys(z):
        return {k: float(ref[k] * math.exp(z[i])) if log[k] else float(ref[k] * (1 + z[i])
                if ref[k] != 0 else z[i]) for i, k in enumerate(keys)}

    def to_z(v):
        return np.array([math.log(v[k] / ref[k]) if log[k] else v[k] / ref[k] - 1 for k in keys])

    zlo = to_z({k: bnd[k][0] for k in keys})
    zhi = to_z({k: bnd[k][1] for k in keys})
    measured = [resample(r).discharge_pressure[::thin] for r in runs]
    skw = {"rtol": 1e-6, "atol": 1e-6, **dict(sim_kw or {})}
    counter = {"n": 0}

    def residual(z):
        vals = to_phys(z)
        try:
            p = params.replace(**vals)
        except LspumpError:
            return np.full(sum(m.size for m in measured), 1e3)
        out = []
        for r, m in zip(runs, measured):
            sim = simulate_test(p, r, **skw)
            out.append((sim.discharge_pressure[::thin] - m) / 1e5)
        res = np.concatenate(out)
        counter["n"] += 1
        if progress is not None:
            progress(counter["n"], float(np.sqrt(np.mean(res ** 2)) * 1e5))
        return res

    z0 = to_z(start)
    r0 = residual(z0)
    rmse_before = float(np.sqrt(np.mean(r0 ** 2)) * 1e5)
    cache: dict[bytes, np.ndarray] = {z0.tobytes(): r0}

    def fun(z):
        key = np.asarray(z, float).tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = residual(z)
        return cache[key]

    def jac(z):
        # forward differences with a step of 1 % in the scaled variables (well above the
        # integrator's tolerance noise), stepping inwards at an upper bound
        f0 = fun(z)
        J = np.empty((f0.size, z.size))
        for i in range(z.size):
            h = diff_step if z[i] + diff_step <= zhi[i] else -diff_step
            zz = np.array(z, float)
            zz[i] += h
            J[:, i] = (residual(zz) - f0) / h
        return J

    sol = least_squares(fun, z0, jac=jac, bounds=(zlo, zhi), x_scale=1.0, xtol=1e-4,
                        ftol=1e-6, max_nfev=max_nfev, method="trf")
    n, k = sol.fun.size, len(keys)
    rss = float(np.sum(sol.fun ** 2))
    s2 = rss / max(n - k, 1)
    J = sol.jac
    try:
        cov_z = s2 * np.linalg.pinv(J.T @ J)
    except np.linalg.LinAlgError:
        cov_z = np.full((k, k), np.nan)
    values = to_phys(sol.x)
    dphys = np.array([values[kk] if log[kk] else ref[kk] for kk in keys])  # d phys / d z
    cov = cov_z * np.outer(dphys, dphys)
    sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    corr = np.nan_to_num(corr, nan=0.0)
    from scipy.stats import t as student

    q = float(student.ppf(0.975, max(n - k, 1)))
    p_fit = params.replace(**values)
    return CalibrationResult(
        keys=keys, start=start, values=values,
        ci_low={kk: values[kk] - q * sd[i] for i, kk in enumerate(keys)},
        ci_high={kk: values[kk] + q * sd[i] for i, kk in enumerate(keys)},
        std={kk: float(sd[i]) for i, kk in enumerate(keys)}, correlation=corr,
        rmse_before=rmse_before, rmse_after=float(np.sqrt(np.mean(sol.fun ** 2)) * 1e5),
        params=p_fit, base_name=base_name, n_residuals=n, nfev=counter["n"],
        message=str(sol.message))
