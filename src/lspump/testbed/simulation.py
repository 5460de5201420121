"""The test-bed simulation of Ch. 4.1: the model without its load dynamics, driven by the
measured load pressure, predicting the discharge pressure and flow on the data's time base."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .._check import real
from ..errors import LspumpError, LspumpTypeError, NoEquilibriumError, SolverError
from ..model import equations as model
from ..model.inputs import Inputs
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..results import (
    Result,
    from_saved_fields,
    require_series,
    series_fields,
    table_fields,
)
from ..signals import zero_phase_lowpass
from ..solve.operating_point import trim
from ..solve.simulation import simulate
from ..solve.solver import Solver, as_solver
from ..units import from_si
from .data import SAMPLE_RATE, TestData, check_series, refuse_system, resample, series_columns

__all__ = ["TestSimulation", "simulate_test", "settings", "TESTBED_SOLVER"]

#: Default solver of test-bed runs: rtol = atol = 1e-4 on the scaled states (per-set RMSE
#: within 0.2 Pa of a 1e-7 solve, docs/validation.md).
TESTBED_SOLVER = Solver(rtol=1e-4, atol=1e-4)


def _lowpass(y: np.ndarray, fc: float | None, rate: float) -> np.ndarray:
    """4th-order Butterworth, zero phase (``None`` or <= 0: unfiltered); see
    :func:`lspump.signals.zero_phase_lowpass`."""
    if fc is None or fc <= 0:
        return y
    if fc >= 0.5 * rate:
        raise LspumpError(f"input_filter_hz must be below the Nyquist frequency {rate / 2:g} Hz")
    return zero_phase_lowpass(y, fc, rate)


@dataclass
class TestSimulation(Result):
    """Model prediction on the data grid (uniform, starts at 0)."""

    t: np.ndarray
    discharge_pressure: np.ndarray
    flow: np.ndarray
    pump_flow: np.ndarray
    load_input: np.ndarray
    states: np.ndarray
    info: dict

    __test__ = False

    @property
    def margin(self) -> np.ndarray:
        return self.discharge_pressure - self.load_input

    def to_frame(self):
        import pandas as pd

        cols = {
            "t [s]": self.t,
            "p_load [Pa]": self.load_input,
            "discharge_pressure [Pa]": self.discharge_pressure,
            "margin_pressure [Pa]": self.margin,
            "fcv_flow [m^3/s]": self.flow,
            "pump_flow [m^3/s]": self.pump_flow,
        }
        for i, n in enumerate(model.STATE_NAMES_TESTBED):
            cols[f"{n} [{model.STATE_UNITS[n]}]"] = self.states[:, i]
        return pd.DataFrame(cols)

    def to_dict(self, series: bool = True) -> dict:
        """End time [s], samples, mean margin [Pa] and the solver record; with ``series``
        (default) the saved ``fields`` (the time series too) that :meth:`from_dict` rebuilds
        the prediction from; without, ``table_fields`` (:meth:`from_frame` reads the series
        from the table).

        Parameters
        ----------
        series : bool
            Include the time series; ``False`` when a table beside the document holds them.
        """
        d = {
            "t_end": float(self.t[-1]),
            "samples": int(self.t.size),
            "mean_margin_pa": float(self.margin.mean()),
            "solver": dict(self.info),
        }
        d.update(series_fields(self, series, _SERIES))
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "TestSimulation":
        """The prediction from its :meth:`to_dict` document (one written with ``series``)."""
        require_series(
            d,
            "TestSimulation document",
            "load it from its Parquet table (written with lspump.results.result_metadata)",
        )
        return from_saved_fields(cls, d)._checked()

    def _checked(self) -> "TestSimulation":
        """The prediction, its series checked after loading."""
        check_series(
            "TestSimulation",
            self.t,
            discharge_pressure=self.discharge_pressure,
            flow=self.flow,
            pump_flow=self.pump_flow,
            load_input=self.load_input,
            states=self.states,
        )
        n_x = len(model.STATE_NAMES_TESTBED)
        if self.states.ndim != 2 or self.states.shape[1] != n_x:
            raise LspumpError(
                f"damaged TestSimulation document: states must have {n_x} columns "
                f"({', '.join(model.STATE_NAMES_TESTBED)}), got shape {self.states.shape}"
            )
        return self

    def table_document(self) -> dict:
        """The Parquet table's document: :meth:`to_dict` without the series."""
        return self.to_dict(series=False)

    @classmethod
    def from_frame(cls, frame, doc: dict) -> "TestSimulation":
        """The prediction from its :meth:`to_frame` table and :meth:`table_document`."""
        if "fields" in doc:
            return from_saved_fields(cls, doc)
        fields = table_fields(doc)
        states = [f"{n} [{model.STATE_UNITS[n]}]" for n in model.STATE_NAMES_TESTBED]
        cols = series_columns(
            frame,
            [
                "t [s]",
                "p_load [Pa]",
                "discharge_pressure [Pa]",
                "fcv_flow [m^3/s]",
                "pump_flow [m^3/s]",
                *states,
            ],
            "TestSimulation",
        )
        return cls(
            t=cols["t [s]"],
            discharge_pressure=cols["discharge_pressure [Pa]"],
            flow=cols["fcv_flow [m^3/s]"],
            pump_flow=cols["pump_flow [m^3/s]"],
            load_input=cols["p_load [Pa]"],
            states=np.column_stack([cols[c] for c in states]),
            **fields,
        )._checked()

    def summary(self) -> str:
        return (
            f"test-bed simulation over {self.t[-1]:g} s ({self.t.size} samples): margin "
            f"{from_si(self.margin.min(), 'MPa'):.3g}..{from_si(self.margin.max(), 'MPa'):.3g} MPa, "
            f"{self.info.get('steps', 0)} CVODES steps"
        )

    def plot(self):
        from ..plotting.testbed import plot_test_simulation

        return plot_test_simulation(self)


#: the fields of a prediction held by its table
_SERIES = ("t", "discharge_pressure", "flow", "pump_flow", "load_input", "states")


def settings(params: Parameters, data: TestData) -> Parameters:
    """``params`` in test-bed mode with the run's pump speed and FCV area (when given).

    Parameters
    ----------
    params : Parameters
        The set.
    data : TestData
        The run (its speed [rad/s] and FCV area [m²], when given).
    """
    refuse_system(params)
    ch: dict[str, Any] = {"load_model": "testbed"}
    if data.speed is not None:
        ch["omega_p"] = data.speed
    if data.fcv_area is not None:
        ch["A_o"] = data.fcv_area
    return params.replace(**ch)


def simulate_test(
    params: Parameters | ParameterSet,
    data: TestData,
    *,
    input_filter_hz: float | None = 30.0,
    solver: Solver | None = None,
    chunks: int | None = None,
    progress: Callable[[float], None] | None = None,
    resample_rate: float = SAMPLE_RATE,
) -> TestSimulation:
    """Drive the test-bed model with the measured load pressure; predict discharge pressure and
    flow on the data's (resampled, uniform) time base.

    The integration is :func:`lspump.solve.simulation.simulate` (the load pressure interpolated
    linearly between the data samples inside the ODE) with ``dt_save`` = one data sample, so
    the output lands on the data grid. The run starts at the equilibrium
    (:func:`lspump.solve.operating_point.trim`) for the first load pressure, as a test bed
    settled before the recording. ``input_filter_hz`` low-passes the measured load pressure
    (4th-order Butterworth, zero phase; ``None`` = raw). ``solver``: default
    :data:`TESTBED_SOLVER`; one automatic retry at 100x tighter tolerance if CVODES gives up.
    ``progress(fraction)`` is called after each of ``chunks`` pieces (default one per 2 s).
    A margin droop is part of the model (``Parameters.ls_droop``), not of this layer.

    Parameters
    ----------
    params : Parameters or ParameterSet
        A test-bed set (``load_model = "testbed"``).
    data : TestData
        The measured run (:func:`~lspump.testbed.data.load_test_data`).
    input_filter_hz : float or None
        Cut-off of the zero-phase low-pass on the measured load pressure [Hz], > 0; ``None``
        for the raw signal.
    solver : Solver, optional
        Integrator; default :data:`TESTBED_SOLVER`.
    chunks : int, optional
        Pieces of the run for ``progress``, >= 1; default one per 2 s.
    progress : callable, optional
        ``progress(fraction)`` after each piece.
    resample_rate : float
        Rate of the uniform time base the data are resampled to [Hz], > 0.
    """
    params, _ = as_params(params, "simulate_test: params")
    if not isinstance(data, TestData):
        raise LspumpTypeError(
            f"simulate_test: data must be TestData (load_test_data(path)), got "
            f"{type(data).__name__}"
        )
    solver = as_solver(solver, TESTBED_SOLVER)
    if input_filter_hz is not None:  # <= 0: unfiltered
        input_filter_hz = real(input_filter_hz, "input_filter_hz", unit="Hz")
    p = settings(params, data)
    d = resample(data, resample_rate)
    p_in = _lowpass(d.load_pressure, input_filter_hz, resample_rate)
    t = d.t
    try:
        x0 = trim(p, u=np.array([p.A_o, p.omega_p, p_in[0]])).state
    except NoEquilibriumError:
        x0 = model.initial_state(p)
    n = t.size - 1
    chunks = max(1, min(chunks or int(math.ceil(t[-1] / 2.0)), n))
    cb = None if progress is None else (lambda frac, _t: progress(frac))
    res, err = None, None
    for s in (
        solver,
        solver.replace(rtol=max(solver.rtol * 1e-2, 1e-14), atol=max(solver.atol * 1e-2, 1e-14)),
    ):
        try:
            res = simulate(
                p,
                t_end=n / resample_rate,
                x0=x0,
                inputs=Inputs.from_params(p, p_load=(t, p_in)),
                dt_save=1.0 / resample_rate,
                solver=s,
                progress=cb,
                chunks=chunks,
            )
            break
        except SolverError as e:
            err = e
    if res is None:
        raise SolverError(f"test-bed simulation of {data.source or 'the run'} failed: {err}")
    X = res.x
    out = res.outputs
    info = {
        k: res.solver.get(k)
        for k in (
            "integrator",
            "requested",
            "rtol",
            "atol",
            "steps",
            "wall_seconds",
            "build_seconds",
            "fallback",
        )
    }
    info.update(input_filter_hz=input_filter_hz, ls_droop=float(p.ls_droop))
    return TestSimulation(
        t=t,
        discharge_pressure=X[:, 0].copy(),
        flow=out["fcv_flow"],
        pump_flow=out["pump_flow"],
        load_input=p_in,
        states=X,
        info=info,
    )
