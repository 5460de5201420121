"""Simulation of the nonlinear model: one entry point, :func:`simulate`.

Two integrators share the same equations (:func:`lspump.model.equations`):

``method="fast"`` (default)
    CasADi's compiled right-hand side and exact AD Jacobian inside SUNDIALS CVODES (BDF,
    Newton with a dense direct solver), states scaled to O(1) so one absolute tolerance fits
    pressures (MPa) and positions (0.1 mm) alike. The whole time loop runs in C.
``method="reference"``
    SciPy ``solve_ivp`` BDF on the plain-Python right-hand side at tight tolerance (default
    ``rtol = atol = 1e-9`` scaled): an independent integrator and evaluator, used by the tests
    to check the fast path. About 100-1000 times slower.

Inputs (FCV area, pump speed, load pressure) may vary in time (:mod:`lspump.inputs`). In the
fast path they are interpolated linearly between output points (exact for a schedule whose
breakpoints lie on the output grid; sampled data at the output rate are reproduced exactly);
the reference path evaluates them continuously.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import model
from .errors import LspumpError, SolverError
from .inputs import Inputs
from .parameters import Parameters
from .signals import metrics as _metrics

# Typical magnitude of each state (used to scale the integrator's states to O(1)).
STATE_SCALE = {"x1": 1e6, "x2": 1e6, "x3": 1e6, "x4": 1e-4, "x5": 1e-2, "x6": 1e-3,
               "x7": 1e-2, "x8": 1.0}

ProgressCallback = Callable[[float, float], None]  # (fraction done, simulated time [s])


@dataclass
class SimulationResult:
    """Trajectory of a simulation: states, inputs and output signals on a uniform time grid.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Time [s].
    x : ndarray, shape (n, n_x)
        States (SI), columns ordered as :attr:`state_names`.
    u : ndarray, shape (n, 3)
        Inputs (A_o [m²], omega_p [rad/s], p_load [Pa]) on the grid.
    solver : dict
        Method, tolerances, step counts and wall-clock seconds of the solve alone.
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
    def outputs(self) -> dict[str, np.ndarray]:
        """Swash angle (Eq. 7), margin, pump flow (Eq. 5), FCV flow (Eq. 6), PDFCV flow
        (Eq. 9), flow force (Eq. 13), swivel torque (Eq. 17) along the trajectory."""
        if self._outputs is None:
            self._outputs = model.outputs_numpy(self.x, self.u, model.constants(self.params),
                                                self.params.load_model)
        return self._outputs

    def signal(self, name: str) -> np.ndarray:
        """A state (``"x1"``..) or output (``"swash_angle"``..) or input (``"p_load"``) by name."""
        if name in self.state_names:
            return self.x[:, self.state_names.index(name)]
        if name in model.OUTPUT_NAMES:
            return self.outputs[name]
        if name in model.INPUT_NAMES:
            return self.u[:, model.INPUT_NAMES.index(name)]
        if name == "x3" and self.params.load_model == "testbed":
            return self.u[:, 2]
        valid = list(self.state_names) + list(model.OUTPUT_NAMES) + list(model.INPUT_NAMES)
        raise LspumpError(f"unknown signal {name!r}; valid: {', '.join(valid)}")

    @property
    def final_state(self) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.state_names, self.x[-1])}

    def window(self, t0: float | None = None, t1: float | None = None) -> np.ndarray:
        """Boolean mask of the grid in [t0, t1]; default the second half of the run."""
        if t0 is None:
            t0 = self.t[0] + 0.5 * (self.t[-1] - self.t[0])
        if t1 is None:
            t1 = self.t[-1]
        mask = (self.t >= t0 - 1e-12) & (self.t <= t1 + 1e-12)
        if mask.sum() < 2:
            raise LspumpError(f"window [{t0}, {t1}] s holds fewer than 2 samples of the run "
                              f"[{self.t[0]}, {self.t[-1]}] s")
        return mask

    def metrics(self, signals=None, window: tuple[float | None, float | None] = (None, None)):
        """Per-signal ``min, max, mean, peak_to_peak, dominant_frequency_hz`` over a window."""
        mask = self.window(*window)
        names = signals or (list(self.state_names) + ["swash_angle", "margin_pressure"])
        return {n: _metrics(self.t[mask], self.signal(n)[mask]) for n in names}

    def to_frame(self):
        """pandas DataFrame with columns named with units: ``t [s]``, ``x1 [Pa]``, ..."""
        import pandas as pd

        cols: dict[str, np.ndarray] = {"t [s]": self.t}
        for i, n in enumerate(self.state_names):
            cols[f"{n} [{model.STATE_UNITS[n]}]"] = self.x[:, i]
        for n in model.OUTPUT_NAMES:
            cols[f"{n} [{model.OUTPUT_UNITS[n]}]"] = self.outputs[n]
        for i, n in enumerate(model.INPUT_NAMES):
            cols[f"{n} [{model.INPUT_UNITS[n]}]"] = self.u[:, i]
        return pd.DataFrame(cols)

    def save(self, path: str | os.PathLike) -> Path:
        """Write CSV or Parquet (by suffix) atomically: no half-written file on failure."""
        from .io import atomic_write, check_output_path

        path = check_output_path(path, (".csv", ".parquet"), "output file")
        df = self.to_frame()
        if path.suffix.lower() == ".csv":
            return atomic_write(path, lambda tmp: df.to_csv(tmp, index=False))
        return atomic_write(path, lambda tmp: df.to_parquet(tmp, index=False))

    def plot(self, directory: str | os.PathLike | None = None):
        """Figures in the layout of Figs. 16-20 (two signals per figure).

        Returns the list of matplotlib figures; with ``directory`` also writes them as PNG.
        """
        from .plotting import plot_simulation

        return plot_simulation(self, directory)

    def summary(self) -> str:
        lines = [f"simulation of {self.parameter_set or 'parameters'}: t = {self.t[0]:g} .. "
                 f"{self.t[-1]:g} s, {self.solver.get('method')} solver, "
                 f"{self.solver.get('wall_seconds', float('nan')):.3f} s wall"]
        for n, m in self.metrics().items():
            f = m["dominant_frequency_hz"]
            lines.append(f"  {n:16s} mean {m['mean']: .5e}  p2p {m['peak_to_peak']:.4e}  "
                         f"f {'-' if f is None else f'{f:.3f} Hz'}")
        return "\n".join(lines)


def _scale(p: Parameters) -> np.ndarray:
    return np.array([STATE_SCALE[n] for n in model.state_names(p)])


_INTEGRATORS: dict = {}


def _compiler_available() -> bool:
    import shutil

    return shutil.which("gcc") is not None or shutil.which("cc") is not None


def _cvodes(load_model: str, n_out: int, dt: float, rtol: float, atol: float, max_steps: int,
            jit: bool = False):
    """CVODES integrator over a relative grid 0, dt, ..., n_out*dt (cached per process).

    With ``jit`` the right-hand side and its Jacobian are compiled to machine code by the
    system C compiler (about 0.5 s once per grid and tolerance, then ~1.8x faster steps)."""
    import casadi as ca

    key = (load_model, n_out, dt, rtol, atol, max_steps, jit)
    if key in _INTEGRATORS:
        return _INTEGRATORS[key]
    m = model.compiled(load_model)
    names = model.STATE_NAMES_MOTOR if load_model == "motor" else model.STATE_NAMES_TESTBED
    S = np.array([STATE_SCALE[n] for n in names])
    z = ca.SX.sym("z", m.n_x)
    # inputs: piecewise linear in time, continuous across output points (a jump in u would
    # leave CVODES's BDF history inconsistent): u(t) = a_k + t b_k on [t_k, t_k+1], t relative
    # to the chunk start. Constant inputs give the same (a, b) on every interval, so CVODES is
    # not restarted at the output points.
    tt = ca.SX.sym("t")
    uk = ca.SX.sym("uk", 6)  # a_k (3), b_k (3)
    u_t = uk[0:3] + tt * uk[3:6]
    ode = ca.substitute(ca.substitute(m.ode, m.x, z * S), m.u, u_t) / S
    dae = {"t": tt, "x": z, "p": m.c, "u": uk, "ode": ode}
    grid = [dt * k for k in range(1, n_out + 1)]
    # dense sparse-QR on the 6x6/8x8 Newton matrix: ~10 % faster than CasADi's csparse LU here
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": max_steps,
            "newton_scheme": "direct", "linear_solver": "qr", "show_eval_warnings": False}
    if jit:
        opts.update({"jit": True, "compiler": "shell",
                     "jit_options": {"flags": ["-O2"], "verbose": False}})
    F = ca.integrator("lspump_cvodes", "cvodes", dae, 0.0, grid, opts)
    if len(_INTEGRATORS) > 32:
        _INTEGRATORS.clear()
    _INTEGRATORS[key] = F
    return F


def simulate(
    params: Parameters,
    *,
    t_end: float = 5.0,
    x0=None,
    inputs: Inputs | None = None,
    dt_save: float = 1e-3,
    method: str = "fast",
    rtol: float | None = None,
    atol: float | None = None,
    max_steps: int = 10_000_000,
    progress: ProgressCallback | None = None,
    chunks: int = 20,
    jit: bool | None = None,
    parameter_set: str = "",
) -> SimulationResult:
    """Simulate the nonlinear model from ``x0`` over [0, ``t_end``] s.

    Parameters
    ----------
    params : Parameters
        The parameter set (SI).
    t_end : float
        End time [s], > 0.
    x0 : array_like, optional
        Initial state (SI). Default Ch. 4.1: all zero except x4 = x_null.
    inputs : Inputs, optional
        Time-varying inputs; default the set's constant A_o and omega_p (and p_load = 0).
    dt_save : float
        Output step [s]; the integrator's own steps are adaptive. The grid is uniform.
    method : {"fast", "reference"}
        Compiled CVODES path or the SciPy reference path (see module docstring).
    rtol, atol : float, optional
        Tolerances on the *scaled* states (:data:`STATE_SCALE`): default 1e-6 (fast) and
        1e-9 (reference).
    max_steps : int
        Step budget of the fast path; exceeding it is a :class:`SolverError`.
    progress : callable, optional
        ``progress(fraction, t)`` called after each of ``chunks`` pieces of the run.
    jit : bool, optional
        Compile the fast path's right-hand side and Jacobian with the C compiler (~0.5 s once
        per process, ~1.8x faster steps). Default: on for runs of 20 000 output points or
        more when a compiler is found; a failed compile falls back to the interpreted path.
    parameter_set : str
        Name recorded in the result.

    Raises
    ------
    SolverError
        The integrator failed; the message gives the time reached.
    """
    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > 0):
        raise LspumpError(f"t_end must be a positive number of seconds, got {t_end!r}")
    if not (math.isfinite(dt_save) and 0 < dt_save <= t_end):
        raise LspumpError(f"dt_save must be in (0, t_end], got {dt_save!r}")
    if method not in ("fast", "reference"):
        raise LspumpError(f"method must be 'fast' or 'reference', got {method!r}")
    inputs = inputs or Inputs.from_params(params)
    n = params.n_states
    x0 = model.initial_state(params) if x0 is None else np.asarray(x0, dtype=float)
    if x0.shape != (n,) or not np.all(np.isfinite(x0)):
        raise LspumpError(f"x0 must be {n} finite numbers (states {model.state_names(params)})")
    n_steps = int(round(t_end / dt_save))
    t = np.linspace(0.0, n_steps * dt_save, n_steps + 1)
    S = _scale(params)
    c = model.constants(params)
    U = inputs.at(t)
    if method == "fast":
        if jit is None:
            jit = t.size > 20_000 and _compiler_available()
        X, info = _fast(params, t, x0, inputs, S, c, rtol or 1e-6, atol or 1e-6, max_steps,
                        progress, chunks, dt_save, bool(jit))
    else:
        X, info = _reference(params, t, x0, inputs, S, c, rtol or 1e-9, atol or 1e-9, progress)
    return SimulationResult(params, t, X, U, info, parameter_set)


def _fast(params, t, x0, inputs, S, c, rtol, atol, max_steps, progress, chunks, dt, jit):
    n_total = t.size - 1
    chunks = max(1, min(chunks, n_total))
    per = int(math.ceil(n_total / chunks))
    X = np.empty((t.size, x0.size))
    X[0] = x0
    z = x0 / S
    steps = 0
    wall = 0.0
    compile_seconds = 0.0
    k = 0
    while k < n_total:
        m = min(per, n_total - k)
        # jit: one compiled integrator per run (the last chunk runs a full chunk, kept in part)
        n_int = per if jit else m
        t0 = time.perf_counter()
        try:
            F = _cvodes(params.load_model, n_int, dt, rtol, atol, max_steps, jit)
        except RuntimeError:
            jit, n_int = False, m  # no working compiler: interpreted path
            F = _cvodes(params.load_model, n_int, dt, rtol, atol, max_steps, False)
        compile_seconds += time.perf_counter() - t0
        ta = t[k] + dt * np.arange(n_int + 1)
        ua = inputs.at(ta)  # (n_int+1, 3) input at the output points
        slope = np.diff(ua, axis=0) / dt  # (n_int, 3)
        tk = dt * np.arange(n_int)[:, None]
        Um = np.vstack([(ua[:-1] - tk * slope).T, slope.T])
        t0 = time.perf_counter()
        try:
            r = F(x0=z, p=c, u=Um)
        except RuntimeError as e:
            raise SolverError(
                f"fast integrator (CVODES) failed between t = {t[k]:.6g} s and "
                f"{t[k + m]:.6g} s: {str(e).splitlines()[-1] if str(e) else 'error'}; try "
                "method='reference' or a smaller rtol/atol") from None
        wall += time.perf_counter() - t0
        Z = np.asarray(r["xf"]).T[:m]
        if not np.all(np.isfinite(Z)):
            raise SolverError(f"fast integrator produced NaN/inf after t = {t[k]:.6g} s")
        X[k + 1:k + 1 + m] = Z * S
        z = Z[-1]
        steps += int(F.stats().get("nsteps", 0))
        k += m
        if progress is not None:
            progress(k / n_total, float(t[k]))
    info = {"method": "fast", "integrator": "CVODES (BDF) via CasADi, exact AD Jacobian",
            "rtol": rtol, "atol": atol, "steps": steps, "wall_seconds": wall, "jit": jit,
            "build_seconds": compile_seconds}
    return X, info


def _reference(params, t, x0, inputs, S, c, rtol, atol, progress):
    from scipy.integrate import solve_ivp

    cl = list(c)
    lm = params.load_model
    mc = model.compiled(lm)

    def f(tt, x):
        return model.rhs_float(x, inputs.at(float(tt)), cl, lm)

    def jac(tt, x):
        return np.asarray(mc.jac_x(x, inputs.at(float(tt)), c))

    t0 = time.perf_counter()
    sol = solve_ivp(f, (t[0], t[-1]), x0, method="BDF", jac=jac, t_eval=t, rtol=rtol,
                    atol=atol * S)
    wall = time.perf_counter() - t0
    if sol.status != 0:
        raise SolverError(f"reference integrator failed: {sol.message}")
    if progress is not None:
        progress(1.0, float(t[-1]))
    info = {"method": "reference", "integrator": "scipy solve_ivp BDF, plain-Python RHS",
            "rtol": rtol, "atol": atol, "nfev": int(sol.nfev), "njev": int(sol.njev),
            "wall_seconds": wall}
    return sol.y.T.copy(), info
