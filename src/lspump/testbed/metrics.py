"""The validation metrics of Ch. 4.1: Eq. 25 RMSE per 2 s set, the I/D split, Table 3.

The run is cut into sets of 2 s (2001 points at 1 kHz; neighbouring sets share their boundary
sample, a partial tail is dropped), the RMSE of each set is Eq. 25, the first half of the sets is
the increasing part (I), the second half the decreasing part (D), and Table 3 reports mean, max
and min of the set RMSEs for I and D.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from .._check import integer
from ..errors import LspumpError, LspumpTypeError
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..results import Result, from_saved_fields, saved_fields
from ..solve.solver import Solver
from ..units import from_si
from .data import SAMPLE_RATE, TestData, check_against, resample
from .simulation import TestSimulation, simulate_test

__all__ = [
    "SET_POINTS",
    "rmse",
    "segment_bounds",
    "phases",
    "set_rmse",
    "summarize",
    "ValidationResult",
    "ValidationSet",
    "validate",
    "table3",
]

SET_POINTS = 2001


def rmse(w, w_hat) -> float:
    """Eq. 25: sqrt(sum((w - ŵ)²) / n).

    Parameters
    ----------
    w : array_like
        Measured values [SI].
    w_hat : array_like
        Model values on the same samples [SI].
    """
    w = np.asarray(w, float)
    w_hat = np.asarray(w_hat, float)
    if w.shape != w_hat.shape or w.size == 0:
        raise LspumpError("rmse: data and model must be non-empty arrays of the same length")
    return float(np.sqrt(np.sum((w - w_hat) ** 2) / w.size))


def segment_bounds(n: int, set_points: int = SET_POINTS) -> list[tuple[int, int]]:
    """Index ranges [a, b) of consecutive sets of ``set_points`` samples; neighbouring sets share
    their boundary sample (2 s at 1 kHz = 2001 points: t = 0..2, 2..4, ...). A tail shorter than
    a full set is dropped.

    Parameters
    ----------
    n : int
        Samples of the run.
    set_points : int
        Samples per set, >= 2.
    """
    set_points = integer(set_points, "set_points", lo=2)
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
    counts as I.

    Parameters
    ----------
    n_sets : int
        Number of sets, >= 0.
    """
    n_i = (n_sets + 1) // 2
    return ["I"] * n_i + ["D"] * (n_sets - n_i)


def set_rmse(w, w_hat, set_points: int = SET_POINTS) -> np.ndarray:
    """RMSE (Eq. 25) of each set of ``set_points`` samples.

    Parameters
    ----------
    w : array_like
        Measured values [SI].
    w_hat : array_like
        Model values on the same samples [SI].
    set_points : int
        Samples per set, >= 2.
    """
    w = np.asarray(w, float)
    w_hat = np.asarray(w_hat, float)
    return np.array([rmse(w[a:b], w_hat[a:b]) for a, b in segment_bounds(w.size, set_points)])


def summarize(values: Sequence[float] | np.ndarray, ph: Sequence[str]) -> dict:
    """``{"I": {"mean","max","min"}, "D": {...}}`` of set values by phase.

    Parameters
    ----------
    values : sequence of float
        One value per set [any unit].
    ph : sequence of {"I", "D"}
        The phase of each set (:func:`phases`).
    """
    v = np.asarray(values, float)
    out = {}
    for key in ("I", "D"):
        sel = v[np.asarray(ph) == key]
        out[key] = {"mean": float(sel.mean()), "max": float(sel.max()), "min": float(sel.min())}
    return out


@dataclass(frozen=True)
class ValidationSet:
    """One 2 s set of a validation: its 1-based ``index``, ``phase`` ("I" increasing, "D"
    decreasing), time span [s], RMSE of the discharge pressure (Eq. 25) [Pa], the mean measured
    discharge pressure [Pa] and the mean margin of model and data [Pa]."""

    index: int
    phase: str
    t_start: float
    t_end: float
    rmse_pa: float
    mean_discharge_pa: float
    mean_margin_model_pa: float
    mean_margin_data_pa: float

    def to_dict(self) -> dict:
        """The row of :meth:`ValidationResult.to_frame`."""
        return {
            "index": self.index,
            "phase": self.phase,
            "t_start": self.t_start,
            "t_end": self.t_end,
            "rmse_pa": self.rmse_pa,
            "mean_discharge_pa": self.mean_discharge_pa,
            "mean_margin_model_pa": self.mean_margin_model_pa,
            "mean_margin_data_pa": self.mean_margin_data_pa,
        }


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

    def sets(self) -> list[ValidationSet]:
        """The sets of the run, one :class:`ValidationSet` each."""
        bounds = segment_bounds(self.data.n, self.set_points)
        out = []
        for i, ((a, b), r, ph) in enumerate(zip(bounds, self.rmse_sets, self.set_phases)):
            out.append(
                ValidationSet(
                    i + 1,
                    ph,
                    float(self.data.t[a]),
                    float(self.data.t[b - 1]),
                    float(r),
                    float(self.data.discharge_pressure[a:b].mean()),
                    float(self.sim.margin[a:b].mean()),
                    float(
                        np.mean(self.data.discharge_pressure[a:b] - self.data.load_pressure[a:b])
                    ),
                )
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

        cols = [f.name for f in dataclasses.fields(ValidationSet)]
        return pd.DataFrame([s.to_dict() for s in self.sets()], columns=cols)

    def to_dict(self, series: bool = True) -> dict:
        """The ``lspump validate --json`` contract (``series=False``) and, with ``series``
        (default), the saved ``fields`` (run, prediction, set RMSEs, parameters) that
        :meth:`from_dict` rebuilds the validation from.

        Parameters
        ----------
        series : bool
            Include the time series; ``False`` for the report (the CLI's ``--json``).
        """
        d = {
            "source": self.data.source,
            "synthetic": self.data.synthetic,
            "parameter_set": self.parameter_set,
            "set_points": self.set_points,
            "sets": [
                {"index": s.index, "phase": s.phase, "rmse_pa": s.rmse_pa} for s in self.sets()
            ],
            "summary": self.rmse_summary(),
            "rmse_total_pa": self.rmse_total,
            "solver": dict(self.sim.info),
        }
        if self.data.flow is not None:
            d["flow_rmse_m3s"] = rmse(self.data.flow, self.sim.flow)
        if series:
            d.update(saved_fields(self))
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "ValidationResult":
        """The validation from its :meth:`to_dict` document (one written with ``series``;
        the ``lspump validate --json`` report has no time series and does not load back)."""
        if "fields" not in d:
            raise LspumpError(
                "ValidationResult document without its run and prediction (the report of "
                "lspump validate --json): save the result with ValidationResult.to_json() to "
                "load it back"
            )
        return from_saved_fields(cls, d)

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
        (frequency [Hz], data amplitude [Pa], model amplitude [Pa]).

        Parameters
        ----------
        set_index : int
            The set, 1-based (1 .. number of sets).
        """
        from ..signals import spectrum

        bounds = segment_bounds(self.data.n, self.set_points)
        set_index = integer(set_index, "set_index", lo=1, hi=len(bounds))
        a, b = bounds[set_index - 1]
        t = self.data.t[a:b]
        f, ad = spectrum(t, self.data.discharge_pressure[a:b])
        _, am = spectrum(t, self.sim.discharge_pressure[a:b])
        return f, ad, am

    def plot(self, fft_set: int | None = None) -> dict:
        """Figures: discharge pressure (cf. Fig. 21), flow (Fig. 22), RMSE per set (Fig. 29),
        FFT of one set (Figs. 31, 33; default the set with the largest RMSE).

        Parameters
        ----------
        fft_set : int, optional
            The set whose spectrum is drawn, 1-based; default the one with the largest RMSE.
        """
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
    compute the per-set RMSE (Eq. 25) and the I/D split.

    Parameters
    ----------
    params : Parameters or ParameterSet
        A test-bed set (``load_model = "testbed"``).
    data : TestData
        The measured run (:func:`~lspump.testbed.data.load_test_data`).
    set_points : int
        Samples per set of the Eq. 25 RMSE, >= 2 (2001 = 2 s at 1 kHz, as in Table 3).
    parameter_set : str
        Name of the set, recorded in the result.
    solver : Solver, optional
        Integrator; default :data:`~lspump.testbed.simulation.TESTBED_SOLVER`.
    input_filter_hz : float or None
        Cut-off of the zero-phase low-pass on the measured load pressure [Hz], > 0; ``None``
        for the raw signal.
    chunks : int, optional
        Pieces of the run for ``progress``, >= 1; default one per 2 s.
    progress : callable, optional
        ``progress(fraction)`` after each piece.
    resample_rate : float
        Rate of the uniform time base the data are resampled to [Hz], > 0.
    """
    cited = params if isinstance(params, (ParameterSet, Parameters)) else None
    params, set_name = as_params(params, "validate: params")
    if not isinstance(data, TestData):
        raise LspumpTypeError(
            f"validate: data must be TestData (load_test_data(path)), got {type(data).__name__}"
        )
    set_points = integer(set_points, "set_points", lo=2)
    check_against(params, data, what="validation")  # set/mode mismatch, margin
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
    """Table-3-style DataFrame (kPa): one row per run, columns mean/max/min for I and D.

    Parameters
    ----------
    results : sequence of ValidationResult
        One validation per run.
    labels : sequence of str, optional
        Row labels; default the runs' names.
    """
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
