"""The validation metrics of Ch. 4.1: Eq. 25 RMSE per 2 s set, the I/D split, Table 3.

The run is cut into sets of 2 s (2001 points at 1 kHz; neighbouring sets share their boundary
sample, a partial tail is dropped), the RMSE of each set is Eq. 25, the first half of the sets is
the increasing part (I), the second half the decreasing part (D), and Table 3 reports mean, max
and min of the set RMSEs for I and D.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from ..errors import LspumpError, LspumpTypeError
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..results import Result
from ..solve.solver import Solver
from ..units import from_si
from .data import SAMPLE_RATE, TestData, resample
from .simulation import TestSimulation, simulate_test

__all__ = [
    "SET_POINTS",
    "rmse",
    "segment_bounds",
    "phases",
    "set_rmse",
    "summarize",
    "ValidationResult",
    "validate",
    "table3",
]

SET_POINTS = 2001


def rmse(w, w_hat) -> float:
    """Eq. 25: sqrt(sum((w - ŵ)²) / n)."""
    w = np.asarray(w, float)
    w_hat = np.asarray(w_hat, float)
    if w.shape != w_hat.shape or w.size == 0:
        raise LspumpError("rmse: data and model must be non-empty arrays of the same length")
    return float(np.sqrt(np.sum((w - w_hat) ** 2) / w.size))


def segment_bounds(n: int, set_points: int = SET_POINTS) -> list[tuple[int, int]]:
    """Index ranges [a, b) of consecutive sets of ``set_points`` samples; neighbouring sets share
    their boundary sample (2 s at 1 kHz = 2001 points: t = 0..2, 2..4, ...). A tail shorter than
    a full set is dropped."""
    if set_points < 2:
        raise LspumpError(f"set_points must be >= 2, got {set_points}")
    k = (n - 1) // (set_points - 1)
    if k < 2:
        raise LspumpError(
            f"the run has {n} samples: fewer than two sets of {set_points} points "
            "(increasing and decreasing half need one each)"
        )
    step = set_points - 1
    return [(i * step, i * step + set_points) for i in range(k)]


def phases(n_sets: int) -> list[str]:
    """First half of the sets increasing (I), second half decreasing (D); an odd middle set
    counts as I."""
    n_i = (n_sets + 1) // 2
    return ["I"] * n_i + ["D"] * (n_sets - n_i)


def set_rmse(w, w_hat, set_points: int = SET_POINTS) -> np.ndarray:
    """RMSE (Eq. 25) of each set of ``set_points`` samples."""
    w = np.asarray(w, float)
    w_hat = np.asarray(w_hat, float)
    return np.array([rmse(w[a:b], w_hat[a:b]) for a, b in segment_bounds(w.size, set_points)])


def summarize(values: Sequence[float] | np.ndarray, ph: Sequence[str]) -> dict:
    """``{"I": {"mean","max","min"}, "D": {...}}`` of set values by phase."""
    v = np.asarray(values, float)
    out = {}
    for key in ("I", "D"):
        sel = v[np.asarray(ph) == key]
        out[key] = {"mean": float(sel.mean()), "max": float(sel.max()), "min": float(sel.min())}
    return out


@dataclass
class ValidationResult(Result):
    """Comparison of one run with the model (Ch. 4.1)."""

    data: TestData  # resampled, t from 0
    sim: TestSimulation
    set_points: int
    rmse_sets: np.ndarray
    set_phases: list[str]
    parameter_set: str = ""
    #: the parameters it ran with (a ParameterSet also carries the source of every value)
    param_set: ParameterSet | Parameters | None = None

    def sets(self) -> list[dict]:
        bounds = segment_bounds(self.data.n, self.set_points)
        out = []
        for i, ((a, b), r, ph) in enumerate(zip(bounds, self.rmse_sets, self.set_phases)):
            out.append(
                {
                    "index": i + 1,
                    "phase": ph,
                    "t_start": float(self.data.t[a]),
                    "t_end": float(self.data.t[b - 1]),
                    "rmse_pa": float(r),
                    "mean_discharge_pa": float(self.data.discharge_pressure[a:b].mean()),
                    "mean_margin_model_pa": float(self.sim.margin[a:b].mean()),
                    "mean_margin_data_pa": float(
                        np.mean(self.data.discharge_pressure[a:b] - self.data.load_pressure[a:b])
                    ),
                }
            )
        return out

    def rmse_summary(self) -> dict:
        """Table 3 row: ``{"I": {"mean", "max", "min"}, "D": {...}}`` of the set RMSEs [Pa]."""
        return summarize(self.rmse_sets, self.set_phases)

    @property
    def rmse_total(self) -> float:
        a, b = 0, segment_bounds(self.data.n, self.set_points)[-1][1]
        return rmse(self.data.discharge_pressure[a:b], self.sim.discharge_pressure[a:b])

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame(self.sets())

    def to_dict(self) -> dict:
        """The ``lspump validate --json`` contract."""
        d = {
            "source": self.data.source,
            "synthetic": self.data.synthetic,
            "parameter_set": self.parameter_set,
            "set_points": self.set_points,
            "sets": [
                {"index": s["index"], "phase": s["phase"], "rmse_pa": s["rmse_pa"]}
                for s in self.sets()
            ],
            "summary": self.rmse_summary(),
            "rmse_total_pa": self.rmse_total,
            "solver": dict(self.sim.info),
        }
        if self.data.flow is not None:
            d["flow_rmse_m3s"] = rmse(self.data.flow, self.sim.flow)
        return d

    def summary(self) -> str:
        s = self.rmse_summary()
        lines = [
            f"{'SYNTHETIC data ' if self.data.synthetic else ''}{self.data.source}: "
            f"{len(self.rmse_sets)} sets of {self.set_points} points, parameters "
            f"{self.parameter_set or '-'}",
            "RMSE [kPa]      mean     max     min",
        ]
        for k in ("I", "D"):
            lines.append(
                f"  {k}          {from_si(s[k]['mean'], 'kPa'):7.1f} {from_si(s[k]['max'], 'kPa'):7.1f} "
                f"{from_si(s[k]['min'], 'kPa'):7.1f}"
            )
        return "\n".join(lines)

    def fft(self, set_index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Amplitude spectra of data and model for set ``set_index`` (1-based, Figs. 31, 33):
        (frequency [Hz], data amplitude [Pa], model amplitude [Pa])."""
        from ..signals import spectrum

        bounds = segment_bounds(self.data.n, self.set_points)
        if (
            isinstance(set_index, bool)
            or not isinstance(set_index, int)
            or not 1 <= set_index <= len(bounds)
        ):
            raise LspumpError(f"set index {set_index!r} out of range 1..{len(bounds)}")
        a, b = bounds[set_index - 1]
        t = self.data.t[a:b]
        f, ad = spectrum(t, self.data.discharge_pressure[a:b])
        _, am = spectrum(t, self.sim.discharge_pressure[a:b])
        return f, ad, am

    def plot(self, fft_set: int | None = None) -> dict:
        """Figures: discharge pressure (cf. Fig. 21), flow (Fig. 22), RMSE per set (Fig. 29),
        FFT of one set (Figs. 31, 33; default the set with the largest RMSE)."""
        from ..plotting.testbed import plot_validation

        return plot_validation(self, fft_set)


def validate(
    params: Parameters | ParameterSet,
    data: TestData,
    *,
    set_points: int = SET_POINTS,
    parameter_set: str = "",
    solver: Solver | None = None,
    input_filter_hz: float | None = 30.0,
    chunks: int | None = None,
    progress: Callable[[float], None] | None = None,
    resample_rate: float = SAMPLE_RATE,
) -> ValidationResult:
    """Simulate ``data`` with ``params`` (:func:`~lspump.testbed.simulation.simulate_test`) and
    compute the per-set RMSE (Eq. 25) and the I/D split."""
    cited = params if isinstance(params, (ParameterSet, Parameters)) else None
    params, set_name = as_params(params, "validate: params")
    if not isinstance(data, TestData):
        raise LspumpTypeError(
            f"validate: data must be TestData (load_test_data(path)), got {type(data).__name__}"
        )
    if isinstance(set_points, bool) or not isinstance(set_points, int):
        raise LspumpTypeError(f"set_points must be a whole number, got {set_points!r}")
    d = resample(data, resample_rate)
    bounds = segment_bounds(d.n, set_points)
    sim = simulate_test(
        params,
        data,
        solver=solver,
        input_filter_hz=input_filter_hz,
        chunks=chunks,
        progress=progress,
        resample_rate=resample_rate,
    )
    r = np.array([rmse(d.discharge_pressure[a:b], sim.discharge_pressure[a:b]) for a, b in bounds])
    return ValidationResult(
        d, sim, set_points, r, phases(len(bounds)), parameter_set or set_name, cited
    )


def table3(results: Sequence[ValidationResult], labels: Sequence[str] | None = None):
    """Table-3-style DataFrame (kPa): one row per run, columns mean/max/min for I and D."""
    import pandas as pd

    rows = []
    for i, r in enumerate(results):
        s = r.rmse_summary()
        row: dict[str, Any] = {"run": labels[i] if labels else (r.data.source or f"run {i + 1}")}
        if r.data.speed is not None:
            row["speed_rpm"] = float(from_si(r.data.speed, "rpm"))
        for stat in ("mean", "max", "min"):
            for ph in ("I", "D"):
                row[f"{stat}_{ph}_kpa"] = float(from_si(s[ph][stat], "kPa"))
        rows.append(row)
    return pd.DataFrame(rows)
