"""Least-squares calibration of model parameters against test-bed runs (beyond the thesis's
trial and error, Ch. 4.1).

The residual is the discharge-pressure error (model - data) of every run on its 1 kHz grid,
optionally thinned. Every fitted key is a :class:`~lspump.parameters.Parameters` field, the margin
droop too (``ls_droop``, ``ls_droop_knee``: part of the model, Ch. 4.1). Parameters are
log-scaled (positive ones) or linearly scaled (``ls_droop``, ``margin``, ``ls_droop_knee``, ...)
so the optimizer works on O(1) variables. Confidence intervals (95 %) come from the
Jacobian at the optimum: cov = s² (JᵀJ)⁻¹ with s² = RSS / (n - k) in the optimizer's scaled
variables (logarithm for positive keys), mapped back to physical units, so an interval of a
positive key stays positive, and clipped to the key's bounds; the correlation matrix is reported
too.

Identifiability is checked before fitting: a key that does not change the residual (``J_m`` or
``V_L`` in the test-bed mode, where the load dynamics are removed) or a set of keys that act
only together (``beta`` with both volumes: Eqs. 4, 8 contain only beta/V_pd and beta/V_c) is an
error naming the keys, not an interval of zero or infinite width.
"""

from __future__ import annotations

import dataclasses
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .._check import integer, real
from ..errors import LspumpError, LspumpTypeError, LspumpWarning
from ..io import atomic_write, check_output_path, dumps_toml, text_writer
from ..model.parameters import Parameters, check_key
from ..model.sets import ParameterSet
from ..results import Result, saved_fields
from ..solve.solver import Solver, as_solver
from ..units import from_si
from .data import TestData, check_against, resample
from .simulation import simulate_test

__all__ = ["CalibrationResult", "calibrate", "CALIBRATION_SOLVER"]

#: Default solver of the fit's simulations (the validation default, 1e-4, is too coarse for
#: finite-difference sensitivities of 1 %).
CALIBRATION_SOLVER = Solver(rtol=1e-6, atol=1e-6)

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
        raise LspumpError(f"bounds for {key}: low {lo:g} must be below high {hi:g}")
    return lo, hi


@dataclass
class CalibrationResult(Result):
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
    overrides: dict = dataclasses.field(default_factory=dict)
    at_bound: dict = dataclasses.field(default_factory=dict)
    notes: list = dataclasses.field(default_factory=list)

    def to_dict(self) -> dict:
        return {
            "estimates": {
                k: {
                    "value": self.values[k],
                    "ci_low": self.ci_low[k],
                    "ci_high": self.ci_high[k],
                    "start": self.start[k],
                    "std": self.std[k],
                    "at_bound": self.at_bound.get(k),
                }
                for k in self.keys
            },
            "correlation": {
                "keys": self.keys,
                "matrix": [[float(x) for x in row] for row in self.correlation],
            },
            "rmse_before_pa": self.rmse_before,
            "rmse_after_pa": self.rmse_after,
            "n_residuals": self.n_residuals,
            "nfev": self.nfev,
            "message": self.message,
            "base": self.base_name,
            "overrides": dict(self.overrides),
            "notes": list(self.notes),
            **saved_fields(self),
        }

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame(
            [
                {
                    "key": k,
                    "start": self.start[k],
                    "value": self.values[k],
                    "ci_low": self.ci_low[k],
                    "ci_high": self.ci_high[k],
                }
                for k in self.keys
            ]
        )

    def summary(self) -> str:
        lines = [
            f"calibration of {', '.join(self.keys)} against {self.n_residuals} residuals: "
            f"RMSE {from_si(self.rmse_before, 'kPa'):.1f} kPa -> {from_si(self.rmse_after, 'kPa'):.1f} kPa"
        ]
        for k in self.keys:
            flag = f"  (at its {self.at_bound[k]} bound)" if self.at_bound.get(k) else ""
            lines.append(
                f"  {k:8s} {self.start[k]:.5g} -> {self.values[k]:.5g}  "
                f"95% CI [{self.ci_low[k]:.5g}, {self.ci_high[k]:.5g}]{flag}"
            )
        return "\n".join(lines)

    def plot(self):
        """The correlation matrix of the estimates."""
        from ..plotting.testbed import plot_correlation

        return plot_correlation(self.keys, self.correlation)

    def toml_text(self, name: str, provenance: Mapping[str, Any] | None = None) -> str:
        """The calibrated set as TOML: ``[meta] base = <original>``, the ``--set`` overrides it
        was calibrated with and the fitted values, with units and sources; ``provenance``
        (:func:`lspump.provenance.provenance`) as comment lines at the top.

        Parameters
        ----------
        name : str
            The ``[meta] name`` of the calibrated set.
        provenance : mapping, optional
            Provenance record written as comment lines (:func:`lspump.provenance.provenance`).
        """
        fields = {f.name: f for f in dataclasses.fields(Parameters)}
        params: dict[str, Any] = {}
        for k, v in self.overrides.items():
            if k in self.keys:
                continue
            unit = fields[k].metadata["unit"] or "-"
            val = getattr(self.params, k)
            params[k] = (
                val
                if k == "load_model"
                else {
                    "value": float(val),
                    "unit": unit,
                    "source": f"--set {k}={v} when calibrating",
                }
            )
        for k in self.keys:
            params[k] = {
                "value": float(self.values[k]),
                "unit": fields[k].metadata["unit"] or "-",
                "source": f"calibrated, 95% CI [{self.ci_low[k]:.6g}, {self.ci_high[k]:.6g}]",
            }
        meta: dict[str, Any] = {
            "name": name,
            "base": self.base_name,
            "title": f"{self.base_name} calibrated by lspump calibrate",
            "source": "lspump.calibration least squares",
            "load_model": "testbed",
            "notes": f"RMSE {self.rmse_before:.6g} Pa -> {self.rmse_after:.6g} Pa",
        }
        head = ""
        if provenance is not None:
            from ..provenance import provenance_comment

            head = provenance_comment(provenance)
        return head + dumps_toml({"meta": meta, "parameters": params})

    def write_toml(
        self, path: str | os.PathLike, provenance: Mapping[str, Any] | None = None
    ) -> Path:
        """Write :meth:`toml_text` atomically; :func:`lspump.model.sets.load_set` reads it.

        Parameters
        ----------
        path : str or path-like
            The TOML file written; its stem is the set's name.
        provenance : mapping, optional
            Provenance record written as comment lines (:func:`lspump.provenance.provenance`).
        """
        path = check_output_path(path, (".toml",), "calibrated set")
        text = self.toml_text(path.stem, provenance)
        return atomic_write(path, text_writer(text))


#: Volumes that enter the test-bed model, each only through beta / V (Eqs. 4, 8)
_VOLUMES = ("V_pd", "V_c")


def _identifiability(J: np.ndarray, keys: list[str]) -> None:
    """Raise naming the keys when a column of the residual's Jacobian (in the optimizer's
    variables) is zero, or when the keys are structurally dependent: the bulk modulus enters
    only as beta/V_pd and beta/V_c, so beta with both volumes has a direction of no effect."""
    norms = np.linalg.norm(J, axis=0)
    top = float(norms.max()) if norms.size else 0.0
    dead = [k for k, n in zip(keys, norms) if not n > 1e-9 * max(top, 1e-300) or n == 0.0]
    if dead:
        raise LspumpError(
            f"calibrate: {', '.join(dead)} {'does' if len(dead) == 1 else 'do'} not change the "
            "discharge pressure of these runs (zero sensitivity; in the test-bed mode the load "
            "dynamics J_m, b_m, V_L, V_m are not part of the model): remove "
            f"{'it' if len(dead) == 1 else 'them'} from --fit"
        )
    if "beta" in keys and all(v in keys for v in _VOLUMES):
        raise LspumpError(
            "calibrate: beta, V_pd and V_c cannot be told apart: the model "
            "contains them only as beta/V_pd and beta/V_c (Eqs. 4, 8), so "
            "scaling all three together changes nothing; fix one of them"
        )


def _weak_directions(J: np.ndarray, keys: list[str], limit: float = 0.05) -> str | None:
    """A note when the column-normalised Jacobian is nearly rank deficient (smallest over
    largest singular value below ``limit``): the keys of the weakest direction."""
    if len(keys) < 2:
        return None
    Jn = J / np.linalg.norm(J, axis=0)[None, :]
    _, sv, vt = np.linalg.svd(Jn, full_matrices=False)
    ratio = float(sv[-1] / sv[0])
    if ratio >= limit:
        return None
    involved = [k for k, c in zip(keys, vt[-1]) if abs(c) > 0.2]
    return (
        f"{', '.join(involved)} are poorly identifiable from these runs together "
        f"(smallest/largest singular value of the sensitivities {ratio:.3g}): their "
        "intervals are wide and strongly correlated"
    )


def calibrate(
    params: Parameters | ParameterSet,
    data: TestData | Sequence[TestData],
    fit: Sequence[str],
    *,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    thin: int = 2,
    max_nfev: int = 30,
    diff_step: float = 1e-2,
    base_name: str | None = None,
    solver: Solver | None = None,
    progress: Callable[[int, float], None] | None = None,
) -> CalibrationResult:
    """Least-squares estimate of the parameters ``fit`` against one or several runs.

    ``fit`` keys are :class:`Parameters` fields (beta, V_pd, V_c, margin, K_SVA, K_SV, K_AG,
    ``ls_droop``, ``ls_droop_knee``, ...). An ``ls_droop`` of 0 in ``params`` starts at 0.01.
    ``thin`` keeps every n-th residual sample (speed); ``max_nfev`` bounds the optimizer's
    evaluations; ``solver`` runs the fit's simulations (default :data:`CALIBRATION_SOLVER`);
    ``progress(nfev, rmse)`` after each model evaluation. Given a :class:`ParameterSet`, its
    overrides are kept in the result (and in :meth:`CalibrationResult.write_toml`).

    Parameters
    ----------
    params : Parameters or ParameterSet
        The starting set (a test-bed set, ``load_model = "testbed"``).
    data : TestData or sequence of TestData
        The measured run(s) fitted together.
    fit : sequence of str
        The parameter keys to estimate (at least one).
    bounds : mapping of str to (float, float), optional
        ``{key: (low, high)}`` bounds of the fitted values [SI]; default each key's physical
        range.
    thin : int
        Keep every ``thin``-th residual sample, >= 1.
    max_nfev : int
        Budget of model evaluations of the optimizer, >= 1.
    diff_step : float
        Relative finite-difference step of the optimizer's Jacobian [-], > 0.
    base_name : str, optional
        Name of the starting set recorded in the result (``[meta] base``); default the set's name.
    solver : Solver, optional
        Integrator of the fit's simulations; default :data:`CALIBRATION_SOLVER`.
    progress : callable, optional
        ``progress(nfev, rmse)`` after each model evaluation (rmse [Pa]).
    """
    from scipy.optimize import least_squares

    overrides: dict = {}
    if isinstance(params, ParameterSet):
        base_name = base_name or params.name
        overrides = dict(params.overrides)
        params = params.params
    elif not isinstance(params, Parameters):
        raise LspumpTypeError(
            f"calibrate: params must be Parameters or a ParameterSet, got {type(params).__name__}"
        )
    base_name = base_name or "table2"
    solver = as_solver(solver, CALIBRATION_SOLVER)
    runs = (
        [data]
        if isinstance(data, TestData)
        else list(data)
        if isinstance(data, (list, tuple))
        else None
    )
    if runs is None or not all(isinstance(r, TestData) for r in runs):
        raise LspumpTypeError("calibrate: data must be TestData or a list of TestData")
    if not runs:
        raise LspumpError("calibrate: no data runs given")
    for r in runs:  # set/mode mismatch, margin
        check_against(params, r, what="calibration")
    if isinstance(fit, str) or not all(isinstance(k, str) for k in fit):
        raise LspumpTypeError(f"calibrate: fit must be a list of parameter keys, got {fit!r}")
    thin = integer(thin, "thin", lo=1)
    max_nfev = integer(max_nfev, "max_nfev", lo=1)
    diff_step = real(diff_step, "diff_step", lo=1e-6, hi=0.5)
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
            raise LspumpError(
                f"start value of {k} ({start[k]:g}) is outside its bounds [{lo:g}, {hi:g}]"
            )
        for v in (lo, hi):  # bounds inside the physical range, checked before any work
            try:
                params.replace(**{k: v})
            except LspumpError as e:
                raise LspumpError(f"calibrate: bound {v:g} of {k}: {e}") from None
    ref = {k: (start[k] if start[k] != 0 else (bnd[k][1] - bnd[k][0])) for k in keys}

    def to_phys(z):
        return {
            k: float(ref[k] * math.exp(z[i]))
            if log[k]
            else float(ref[k] * (1 + z[i]) if ref[k] != 0 else z[i])
            for i, k in enumerate(keys)
        }

    def to_z(v):
        return np.array([math.log(v[k] / ref[k]) if log[k] else v[k] / ref[k] - 1 for k in keys])

    zlo = to_z({k: bnd[k][0] for k in keys})
    zhi = to_z({k: bnd[k][1] for k in keys})
    measured = [resample(r).discharge_pressure[::thin] for r in runs]
    counter = {"n": 0}

    def residual(z):
        vals = to_phys(z)
        try:
            p = params.replace(**vals)
        except LspumpError:
            return np.full(sum(m.size for m in measured), 1e3)
        out = []
        for r, m in zip(runs, measured):
            sim = simulate_test(p, r, solver=solver)
            out.append((sim.discharge_pressure[::thin] - m) / 1e5)
        res = np.concatenate(out)
        counter["n"] += 1
        if progress is not None:
            progress(counter["n"], float(np.sqrt(np.mean(res**2)) * 1e5))
        return res

    z0 = to_z(start)
    r0 = residual(z0)
    rmse_before = float(np.sqrt(np.mean(r0**2)) * 1e5)
    cache: dict[bytes, np.ndarray] = {z0.tobytes(): r0}
    jcache: dict[bytes, np.ndarray] = {}

    def fun(z):
        key = np.asarray(z, float).tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = residual(z)
        return cache[key]

    def jac(z):
        # forward differences with a step of 1 % in the scaled variables (well above the
        # integrator's tolerance noise), stepping inwards at an upper bound
        key = np.asarray(z, float).tobytes()
        if key in jcache:
            return jcache[key]
        f0 = fun(z)
        J = np.empty((f0.size, z.size))
        for i in range(z.size):
            h = diff_step if z[i] + diff_step <= zhi[i] else -diff_step
            zz = np.array(z, float)
            zz[i] += h
            J[:, i] = (residual(zz) - f0) / h
        jcache.clear()
        jcache[key] = J
        return J

    _identifiability(jac(z0), keys)  # before any fitting: a clear error, not a zero interval
    sol = least_squares(
        fun,
        z0,
        jac=jac,
        bounds=(zlo, zhi),
        x_scale=1.0,
        xtol=1e-4,
        ftol=1e-6,
        max_nfev=max_nfev,
        method="trf",
    )
    n, n_fit = sol.fun.size, len(keys)
    rss = float(np.sum(sol.fun**2))
    s2 = rss / max(n - n_fit, 1)
    J = sol.jac
    cov_z = s2 * np.linalg.pinv(J.T @ J)
    sd_z = np.sqrt(np.clip(np.diag(cov_z), 0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov_z / np.outer(sd_z, sd_z)
    corr = np.nan_to_num(corr, nan=0.0)
    from scipy.stats import t as student

    q = float(student.ppf(0.975, max(n - n_fit, 1)))
    values = to_phys(sol.x)
    dphys = np.array([values[kk] if log[kk] else ref[kk] for kk in keys])  # d phys / d z
    lo_z = to_phys(np.maximum(sol.x - q * sd_z, zlo))
    hi_z = to_phys(np.minimum(sol.x + q * sd_z, zhi))
    at_bound = {}
    for i, kk in enumerate(keys):
        if abs(sol.x[i] - zlo[i]) < 1e-9 * max(1.0, abs(zlo[i])):
            at_bound[kk] = "lower"
        elif abs(sol.x[i] - zhi[i]) < 1e-9 * max(1.0, abs(zhi[i])):
            at_bound[kk] = "upper"
    p_fit = params.replace(**values)
    weak = _weak_directions(J, keys)
    if weak:
        warnings.warn(LspumpWarning(f"calibrate: {weak}"), stacklevel=2)
    return CalibrationResult(
        keys=keys,
        start=start,
        values=values,
        ci_low=lo_z,
        ci_high=hi_z,
        std={kk: float(abs(dphys[i]) * sd_z[i]) for i, kk in enumerate(keys)},
        correlation=corr,
        rmse_before=rmse_before,
        rmse_after=float(np.sqrt(np.mean(sol.fun**2)) * 1e5),
        params=p_fit,
        base_name=base_name,
        n_residuals=n,
        nfev=counter["n"],
        message=str(sol.message),
        overrides=overrides,
        at_bound=at_bound,
        notes=[weak] if weak else [],
    )
