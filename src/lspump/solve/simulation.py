"""Simulation of the nonlinear model: one entry point, :func:`simulate`.

The integrator and its options are a :class:`~lspump.solve.solver.Solver` object (default:
native CVODES with stability limit detection where a C compiler exists, else CasADi's CVODES;
``Solver.reference()`` for the independent SciPy path). All share the same equations
(:func:`lspump.model.equations.equations`).

Inputs (FCV area, pump speed, load pressure) may vary in time (:mod:`lspump.model.inputs`). In
the CVODES paths they are sampled at the output points and interpolated linearly in between
inside the right-hand side, so CVODES is never restarted at an output point (exact for a
schedule whose breakpoints lie on the output grid; sampled data at the output rate are
reproduced exactly); the reference path evaluates them continuously.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .._check import integer, positive
from ..errors import LspumpError, LspumpTypeError, SolverError
from ..model import equations as model
from ..model.inputs import Inputs
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..results import Result, from_saved_fields, require_series, series_fields, table_fields
from ..signals import metrics as _metrics
from .solver import Solver, as_solver, warn_fallback

__all__ = ["SimulationResult", "simulate", "MAX_SAMPLES", "check_time_grid"]

#: Most output samples one simulation may store (8 states, inputs and outputs: ~3 GB).
MAX_SAMPLES = 20_000_000

ProgressCallback = Callable[[float, float], None]  # (fraction done, simulated time [s])


def check_time_grid(t_end, dt_save, *, what_t: str = "t_end", what_dt: str = "dt_save") -> int:
    """The number of output steps of a run of ``t_end`` s saved every ``dt_save`` s, or an error
    naming the argument: both positive finite numbers, ``t_end`` a whole number of steps (a
    grid that does not divide would silently change the end time), at most
    :data:`MAX_SAMPLES` samples.

    Parameters
    ----------
    t_end : float
        End time [s], > 0.
    dt_save : float
        Output step [s], > 0, dividing ``t_end``.
    what_t, what_dt : str
        The arguments' names in messages (``"--t-end"``).
    """
    t_end = positive(t_end, what_t, unit="s")
    dt_save = positive(dt_save, what_dt, unit="s")
    if dt_save > t_end:
        raise LspumpError(
            f"{what_dt} = {dt_save:g} s is longer than {what_t} = {t_end:g} s",
            argument=what_dt,
            value=dt_save,
            valid=f"<= {what_t} = {t_end:g} s",
        )
    ratio = t_end / dt_save
    if ratio > MAX_SAMPLES:
        raise LspumpError(
            f"{what_t} = {t_end:g} s saved every {what_dt} = {dt_save:g} s would "
            f"store {ratio:.3g} samples (limit {MAX_SAMPLES:.0e}); use a larger "
            f"{what_dt} or a shorter {what_t}"
        )
    n = int(round(ratio))
    if abs(n * dt_save - t_end) > 1e-9 * t_end:
        raise LspumpError(
            f"{what_t} = {t_end:g} s is not a whole number of {what_dt} = "
            f"{dt_save:g} s steps; the nearest are {n * dt_save:g} s or "
            f"{(n + 1) * dt_save:g} s"
        )
    return n


@dataclass
class SimulationResult(Result):
    """Trajectory of a simulation: states, inputs and output signals on a uniform time grid.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Time [s].
    x : ndarray, shape (n, n_x)
        States (SI), columns ordered as :attr:`state_names`.
    u : ndarray, shape (n, n_u)
        Inputs on the grid, in :attr:`input_names` order (A_o [m²], omega_p [rad/s], p_load
        [Pa], then a system's component inputs).
    solver : dict
        The solver's settings, the integrator that ran (``integrator``), a ``fallback`` reason
        or ``None``, step counts and the wall-clock seconds of the solve alone.
    """

    params: Parameters
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    solver: dict[str, Any]
    parameter_set: str = ""
    _outputs: dict | None = field(default=None, repr=False)

    @property
    def state_names(self) -> tuple[str, ...]:
        return model.state_names(self.params)

    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the columns of :attr:`u` (the system's inputs)."""
        return self.params.system.input_names

    def _unit(self, name: str) -> str:
        return self.params.system.state_units[name]

    @property
    def outputs(self) -> dict[str, np.ndarray]:
        """Swash angle (Eq. 7), margin, pump flow (Eq. 5), FCV flow (Eq. 6), PDFCV flow
        (Eq. 9), flow force (Eq. 13), swivel torque (Eq. 17) along the trajectory."""
        if self._outputs is None:
            self._outputs = model.outputs_numpy(
                self.x, self.u, model.constants(self.params), self.params.model_key
            )
        return self._outputs

    def signal(self, name: str) -> np.ndarray:
        """A state (``"x1"``..) or output (``"swash_angle"``..) or input (``"p_load"``) by name.

        Parameters
        ----------
        name : str
            The signal's name; an unknown name is an error listing the valid ones.
        """
        if name in self.state_names:
            return self.x[:, self.state_names.index(name)]
        if name in model.OUTPUT_NAMES:
            return self.outputs[name]
        if name in self.input_names:
            return self.u[:, self.input_names.index(name)]
        if name == "x3" and self.params.load_model == "testbed":
            return self.u[:, 2]
        valid = list(self.state_names) + list(model.OUTPUT_NAMES) + list(self.input_names)
        raise LspumpError(f"unknown signal {name!r}; valid: {', '.join(valid)}")

    @property
    def final_state(self) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.state_names, self.x[-1])}

    def window(self, t0: float | None = None, t1: float | None = None) -> np.ndarray:
        """Boolean mask of the grid in [t0, t1]; default the second half of the run.

        Parameters
        ----------
        t0, t1 : float, optional
            Window limits [s]; default the middle of the run and its end.
        """
        if t0 is None:
            t0 = self.t[0] + 0.5 * (self.t[-1] - self.t[0])
        if t1 is None:
            t1 = self.t[-1]
        mask = (self.t >= t0 - 1e-12) & (self.t <= t1 + 1e-12)
        if mask.sum() < 2:
            raise LspumpError(
                f"window [{t0}, {t1}] s holds fewer than 2 samples of the run "
                f"[{self.t[0]}, {self.t[-1]}] s"
            )
        return mask

    def metrics(self, signals=None, window: tuple[float | None, float | None] = (None, None)):
        """Per-signal ``min, max, mean, peak_to_peak, dominant_frequency_hz`` over a window.

        Parameters
        ----------
        signals : sequence of str, optional
            Names of states, outputs or inputs (:meth:`signal`); default every state, the swash
            angle and the margin pressure.
        window : (float or None, float or None)
            ``(t0, t1)`` of the window [s] (:meth:`window`); default the second half of the run.
        """
        mask = self.window(*window)
        names = signals or (list(self.state_names) + ["swash_angle", "margin_pressure"])
        return {n: _metrics(self.t[mask], self.signal(n)[mask]) for n in names}

    def to_frame(self):
        """pandas DataFrame with columns named with units: ``t [s]``, ``x1 [Pa]``, ..."""
        import pandas as pd

        cols: dict[str, np.ndarray] = {"t [s]": self.t}
        for i, n in enumerate(self.state_names):
            cols[f"{n} [{self._unit(n)}]"] = self.x[:, i]
        outs = self.outputs
        for n in model.OUTPUT_NAMES:
            if n in outs:  # a system without the thesis's FCV has no fcv_flow
                cols[f"{n} [{model.OUTPUT_UNITS[n]}]"] = outs[n]
        units = self.params.system.input_units
        for i, n in enumerate(self.input_names):
            cols[f"{n} [{units[n]}]"] = self.u[:, i]
        return pd.DataFrame(cols)

    def to_dict(self, series: bool = True) -> dict[str, Any]:
        """The ``lspump simulate --json`` document: metrics over the second half of the run,
        and (``series``) the run itself (``fields``: parameters, ``t``, ``x``, ``u``, solver)
        from which :meth:`from_dict` rebuilds it. ``series=False``: the report alone (the CLI's
        ``--json`` and ``--summary``; the time series is the ``--out`` table's), and the
        parameters and solver (:meth:`from_frame` rebuilds the run from them and the table).

        Parameters
        ----------
        series : bool
            Include the run's time series (what :meth:`from_dict` needs).
        """
        mask = self.window()
        d = {
            "parameter_set": self.parameter_set,
            "t_end": float(self.t[-1]),
            "wall_seconds": self.solver.get("wall_seconds"),
            "final_state": self.final_state,
            "window": [float(self.t[mask][0]), float(self.t[mask][-1])],
            "signals": self.metrics(),
            "solver": dict(self.solver),
        }
        d.update(series_fields(self, series, ("t", "x", "u")))
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "SimulationResult":
        """The run from its :meth:`to_dict` document (one written with ``series=True``)."""
        require_series(
            d,
            "a SimulationResult report (lspump simulate --json or --summary)",
            "write the run with --out FILE.parquet (or SimulationResult.save) to load it back",
        )
        return from_saved_fields(cls, d)

    def table_document(self) -> dict[str, Any]:
        """The Parquet table's document: :meth:`to_dict` without the series (the table
        holds it)."""
        return self.to_dict(series=False)

    @classmethod
    def from_frame(cls, frame, doc: dict[str, Any]) -> "SimulationResult":
        """The run from its :meth:`to_frame` table (``t [s]``, states and inputs with their
        units) and the document of :meth:`table_document`."""
        if "fields" in doc:
            return from_saved_fields(cls, doc)
        fields = table_fields(doc)
        sysm = fields["params"].system
        names = sysm.state_names
        su, iu = sysm.state_units, sysm.input_units
        missing = [
            c
            for c in ["t [s]"]
            + [f"{n} [{su[n]}]" for n in names]
            + [f"{n} [{iu[n]}]" for n in sysm.input_names]
            if c not in frame.columns
        ]
        if missing:
            raise LspumpError(f"SimulationResult table without the column(s) {', '.join(missing)}")
        t = frame["t [s]"].to_numpy(dtype=float)
        x = np.column_stack([frame[f"{n} [{su[n]}]"].to_numpy(float) for n in names])
        u = np.column_stack([frame[f"{n} [{iu[n]}]"].to_numpy(float) for n in sysm.input_names])
        return cls(t=t, x=x, u=u, **fields)

    def provenance(self) -> dict[str, Any]:
        """The provenance record of this run (:func:`lspump.provenance.provenance`): version,
        date, the parameters (with sources when given a ``ParameterSet``) and the solver."""
        from ..provenance import provenance

        rec = provenance(self.params, self.solver)
        if self.parameter_set:
            rec["parameter_set"]["name"] = self.parameter_set
        return rec

    def save(self, path: str | os.PathLike) -> Path:
        """Write CSV or Parquet (by suffix) atomically: no half-written file on failure.
        A Parquet file carries the run's provenance in its schema metadata
        (:func:`lspump.provenance.read_provenance`) and its document, so that
        ``lspump.load(path)`` reads the run back (:meth:`from_frame`).

        Parameters
        ----------
        path : str or path-like
            The file written: ``.csv`` or ``.parquet``.
        """
        from ..io import atomic_write, check_output_path

        path = check_output_path(path, (".csv", ".parquet"), "output file")
        return atomic_write(path, self.writer(path, self.provenance()))

    def writer(
        self, path: str | os.PathLike, provenance: dict[str, Any] | None = None
    ) -> Callable[[str], None]:
        """``writer(tmp)`` writing the trajectory in the format of ``path``'s suffix (Parquet
        with the run's document, and ``provenance`` when given, in its metadata).

        Parameters
        ----------
        path : str or path-like
            The destination: ``.csv`` or ``.parquet``.
        provenance : dict, optional
            Provenance record stored in a Parquet file's metadata.
        """
        df = self.to_frame()
        if Path(path).suffix.lower() == ".csv":
            return lambda tmp: df.to_csv(tmp, index=False)
        from ..provenance import parquet_writer
        from ..results import result_metadata

        return parquet_writer(df, provenance, result_metadata(self))

    def plot(self, directory: str | os.PathLike | None = None) -> dict:
        """Figures in the layout of Figs. 16-20 (two signals per figure), as
        ``{name: matplotlib Figure}``; with ``directory`` also written there as PNG.

        Parameters
        ----------
        directory : str or path-like, optional
            A folder the figures are also written to (PNG).
        """
        from ..plotting.simulation import plot_simulation

        figs = plot_simulation(self)
        if directory is not None:
            from ..plotting.common import save_figures

            save_figures(figs, directory, provenance=self.provenance())
        return figs

    def summary(self) -> str:
        wall = self.solver.get("wall_seconds")
        lines = [
            f"simulation of {self.parameter_set or 'parameters'}: t = {self.t[0]:g} .. "
            f"{self.t[-1]:g} s, {self.solver.get('integrator')} integrator"
            + (f", {wall:.3f} s wall" if wall is not None else "")
        ]
        if self.solver.get("fallback"):
            lines.append(f"  note: {self.solver['fallback']}")
        for n, m in self.metrics().items():
            f = m["dominant_frequency_hz"]
            lines.append(
                f"  {n:16s} mean {m['mean']: .5e}  p2p {m['peak_to_peak']:.4e}  "
                f"f {'-' if f is None else f'{f:.3f} Hz'}"
            )
        return "\n".join(lines)


_INTEGRATORS: dict = {}


def _cvodes(load_model: str, n_out: int, dt: float, solver: Solver, varying: bool = False):
    """CasADi's CVODES interface (the path without a C compiler) over a relative grid dt, ...,
    n_out*dt with parameters ``p``: ``[constants, u]`` (constant inputs) or ``[constants,
    input table]`` (``varying``: the table on the output grid, interpolated linearly inside
    the right-hand side by a CasADi 'linear' interpolant, so CVODES is not restarted at output
    points). Cached per process."""
    import casadi as ca

    key = (
        load_model,
        n_out,
        dt,
        solver.rtol,
        solver.atol,
        solver.max_steps,
        solver.max_order,
        varying,
    )
    if key in _INTEGRATORS:
        return _INTEGRATORS[key]
    m = model.compiled(load_model)
    S = model.state_scale(load_model)
    tout = [dt * k for k in range(1, n_out + 1)]
    dae: dict[str, Any]  # MX expressions (inputs from a table) or SX (constant inputs)
    if varying:
        n_u = m.u.shape[0]
        lut = ca.interpolant("u_of_t", "linear", [[0.0] + tout], n_u, {})
        zm = ca.MX.sym("z", m.n_x)
        tt = ca.MX.sym("t")
        cc = ca.MX.sym("c", m.c.shape[0])
        table = ca.MX.sym("u_table", n_u * (n_out + 1))  # row-major (n_out+1, n_u)
        dae = {
            "t": tt,
            "x": zm,
            "p": ca.vertcat(cc, table),
            "ode": m.f(zm * S, lut(tt, table), cc) / S,
        }
    else:
        zs = ca.SX.sym("z", m.n_x)
        dae = {"x": zs, "p": ca.vertcat(m.c, m.u), "ode": ca.substitute(m.ode, m.x, zs * S) / S}
    # dense sparse-QR on the 6x6/8x8 Newton matrix: ~10 % faster than CasADi's csparse LU here
    opts: dict[str, Any] = {
        "abstol": solver.atol,
        "reltol": solver.rtol,
        "max_num_steps": solver.max_steps,
        "max_order": solver.max_order,
        "newton_scheme": "direct",
        "linear_solver": "qr",
        "show_eval_warnings": False,
        "disable_internal_warnings": True,
    }  # never prints
    F = ca.integrator("lspump_cvodes", "cvodes", dae, 0.0, tout, opts)
    if len(_INTEGRATORS) > 32:
        _INTEGRATORS.clear()
    _INTEGRATORS[key] = F
    return F


def simulate(
    params: Parameters | ParameterSet,
    *,
    t_end: float = 5.0,
    x0=None,
    inputs: Inputs | None = None,
    dt_save: float = 1e-3,
    solver: Solver | None = None,
    progress: ProgressCallback | None = None,
    chunks: int = 20,
    parameter_set: str = "",
) -> SimulationResult:
    """Simulate the nonlinear model (Eqs. 4-22) from ``x0`` over [0, ``t_end``] s.

    Parameters
    ----------
    params : Parameters or ParameterSet
        The parameter set (SI).
    t_end : float
        End time [s], > 0, a whole number of ``dt_save`` steps.
    x0 : array_like, optional
        Initial state (SI). Default Ch. 4.1: all zero except x4 = x_null.
    inputs : Inputs, optional
        Time-varying inputs; default the set's constant A_o and omega_p (and p_load = 0).
    dt_save : float
        Output step [s]; the integrator's own steps are adaptive. The grid is uniform.
    solver : Solver, optional
        Integrator and tolerances (:class:`~lspump.solve.solver.Solver`); default
        ``Solver()``: native CVODES, rtol = atol = 1e-6 on the scaled states.
    progress : callable, optional
        ``progress(fraction, t)`` called after each of ``chunks`` pieces of the run.
    chunks : int
        Number of pieces the CVODES paths integrate in (for progress reporting).
    parameter_set : str
        Name recorded in the result.

    Raises
    ------
    SolverError
        The integrator failed; the message gives the time reached and what to change.
    """
    params, set_name = as_params(params, "simulate: params")
    parameter_set = parameter_set or set_name
    n_steps = check_time_grid(t_end, dt_save)
    solver = as_solver(solver)
    if inputs is None:
        inputs = Inputs.from_params(params)
    elif not isinstance(inputs, Inputs):
        raise LspumpTypeError(
            f"simulate: inputs must be lspump Inputs "
            f"(Inputs.from_params(p, ...)), got {type(inputs).__name__}"
        )
    if progress is not None and not callable(progress):
        raise LspumpTypeError("simulate: progress must be a callable progress(fraction, t)")
    chunks = integer(chunks, "chunks", lo=1)
    x0 = model.initial_state(params) if x0 is None else model.check_state(params, x0, "x0")
    t = np.linspace(0.0, n_steps * dt_save, n_steps + 1)
    S = model.state_scale(params)
    c = model.constants(params)
    U = inputs.at(t)
    integrator, fallback = solver.resolve()
    if integrator == "reference":
        X, info = _reference(params, t, x0, inputs, S, c, solver, progress)
    else:
        X, info, fallback = _cvodes_run(
            params,
            t,
            x0,
            inputs,
            S,
            c,
            solver,
            progress,
            chunks,
            dt_save,
            integrator == "native",
            fallback,
        )
    if fallback:
        warn_fallback(fallback)
    info = {**solver.to_dict(), "requested": solver.integrator, **info, "fallback": fallback}
    return SimulationResult(params, t, X, U, info, str(parameter_set))


def _cvodes_run(params, t, x0, inputs, S, c, solver, progress, chunks, dt, use_native, fallback):
    from . import native

    n_total = t.size - 1
    chunks = max(1, min(chunks, n_total))
    per = int(math.ceil(n_total / chunks))
    varying = not inputs.is_constant
    u0 = inputs.at(float(t[0]))
    lm = params.model_key
    X = np.empty((t.size, x0.size))
    X[0] = x0
    z = x0 / S
    steps = stald = 0
    wall = build = 0.0
    if use_native:
        t0 = time.perf_counter()
        try:
            native.library(lm)
        except (RuntimeError, OSError) as e:
            use_native = False
            fallback = (
                f"native CVODES driver could not be built or loaded ({e}); using "
                "CasADi's CVODES interface (slower, no stability limit detection)"
            )
        build = time.perf_counter() - t0
    k = 0
    while k < n_total:
        m = min(per, n_total - k)
        # inputs at the piece's output points (held beyond the end of a schedule)
        table = inputs.at(t[k] + dt * np.arange(m + 1)) if varying else u0[None, :]
        t0 = time.perf_counter()
        try:
            if use_native:
                Z, st = native.run(
                    lm,
                    z,
                    c,
                    table,
                    m,
                    dt,
                    solver.rtol,
                    solver.atol,
                    solver.max_steps,
                    stald=solver.stald,
                    max_order=solver.max_order,
                )
                stald += st["stald_order_reductions"]
            else:
                F = _cvodes(lm, m, dt, solver, varying)
                Z = np.asarray(F(x0=z, p=np.r_[c, table.ravel()])["xf"]).T
                st = {"nsteps": int(F.stats().get("nsteps", 0))}
        except (RuntimeError, SolverError) as e:
            msg = native.explain(str(e).splitlines()[-1] if str(e) else "error")
            hint = (
                "raise the solver's max_steps (CLI: --max-steps)"
                if "max_steps" in msg
                else "try a smaller rtol/atol (CLI: --rtol/--atol) or the reference integrator"
            )
            raise SolverError(
                f"CVODES ({'native' if use_native else 'CasADi'}) failed between t = "
                f"{t[k]:.6g} s and {t[k + m]:.6g} s: {msg}; {hint}"
            ) from None
        wall += time.perf_counter() - t0
        if not np.all(np.isfinite(Z)):
            raise SolverError(f"CVODES produced NaN/inf after t = {t[k]:.6g} s")
        X[k + 1 : k + 1 + m] = Z * S
        z = Z[-1]
        steps += st["nsteps"]
        k += m
        if progress is not None:
            progress(k / n_total, float(t[k]))
    if use_native:
        info = {
            "integrator": "native",
            "method": "CVODES BDF, stability limit detection, native driver, exact AD Jacobian",
            "stald_order_reductions": stald,
        }
    else:
        info = {"integrator": "casadi", "method": "CVODES BDF via CasADi, exact AD Jacobian"}
    info.update(steps=steps, wall_seconds=wall, build_seconds=build)
    return X, info, fallback


def _reference(params, t, x0, inputs, S, c, solver, progress):
    from scipy.integrate import solve_ivp

    cl = list(c)
    lm = params.model_key
    mc = model.compiled(lm)

    def f(tt, x):
        return model.rhs_float(x, inputs.at(float(tt)), cl, lm)

    def jac(tt, x):
        return np.asarray(mc.jac_x(x, inputs.at(float(tt)), c))

    t0 = time.perf_counter()
    sol = solve_ivp(
        f,
        (t[0], t[-1]),
        x0,
        method="BDF",
        jac=jac,
        t_eval=t,
        rtol=solver.rtol,
        atol=solver.atol * S,
    )
    wall = time.perf_counter() - t0
    if sol.status != 0:
        raise SolverError(f"reference integrator (SciPy BDF) failed: {sol.message}")
    if progress is not None:
        progress(1.0, float(t[-1]))
    info = {
        "integrator": "reference",
        "method": "SciPy solve_ivp BDF, plain-Python RHS",
        "nfev": int(sol.nfev),
        "njev": int(sol.njev),
        "wall_seconds": wall,
    }
    return sol.y.T.copy(), info
