"""Simulation of the nonlinear model: one entry point, :func:`simulate`.

Two integrators share the same equations (:func:`lspump.model.equations`):

``method="fast"`` (default)
    SUNDIALS CVODES (BDF, Newton) on the model's compiled right-hand side and exact AD
    Jacobian, states scaled to O(1) so one absolute tolerance fits pressures (MPa) and
    positions (0.1 mm) alike; the whole time loop runs in C. With a C compiler (default) it is
    lspump's native driver with CVODES's stability limit detection (:mod:`lspump.native`);
    without one, CasADi's CVODES interface.
``method="reference"``
    SciPy ``solve_ivp`` BDF on the plain-Python right-hand side at tight tolerance (default
    ``rtol = atol = 1e-9`` scaled): an independent integrator and evaluator, used by the tests
    to check the fast path. About 100-1000 times slower.

Inputs (FCV area, pump speed, load pressure) may vary in time (:mod:`lspump.inputs`). In the
fast path they are sampled at the output points and interpolated linearly in between inside
the right-hand side, so CVODES is never restarted at an output point (exact for a schedule
whose breakpoints lie on the output grid; sampled data at the output rate are reproduced
exactly); the reference path evaluates them continuously.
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


def state_scale(p: Parameters | str) -> np.ndarray:
    """:data:`STATE_SCALE` as a vector in state order, for a parameter set or a load model
    name (``"motor"``/``"testbed"``)."""
    names = model.state_names(p) if isinstance(p, Parameters) else (
        model.STATE_NAMES_MOTOR if p == "motor" else model.STATE_NAMES_TESTBED)
    return np.array([STATE_SCALE[n] for n in names])


_INTEGRATORS: dict = {}


def cache_dir() -> Path:
    """Directory of compiled integrators reused across processes: ``$LSPUMP_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/lspump``, else ``~/.cache/lspump``. Delete it at any time."""
    env = os.environ.get("LSPUMP_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "lspump"


def _cvodes(load_model: str, n_out: int, dt: float, rtol: float, atol: float, max_steps: int,
            varying: bool = False):
    """CasADi's CVODES interface (the path without a C compiler) over a relative grid dt, ...,
    n_out*dt with parameters ``p``: ``[constants, u]`` (constant inputs) or ``[constants,
    input table]`` (``varying``: the table on the output grid, interpolated linearly inside
    the right-hand side by a CasADi 'linear' interpolant, so CVODES is not restarted at output
    points). Cached per process."""
    import casadi as ca

    key = (load_model, n_out, dt, rtol, atol, max_steps, varying)
    if key in _INTEGRATORS:
        return _INTEGRATORS[key]
    m = model.compiled(load_model)
    S = state_scale(load_model)
    tout = [dt * k for k in range(1, n_out + 1)]
    if varying:
        lut = ca.interpolant("u_of_t", "linear", [[0.0] + tout], 3, {})
        z = ca.MX.sym("z", m.n_x)
        tt = ca.MX.sym("t")
        cc = ca.MX.sym("c", m.c.shape[0])
        table = ca.MX.sym("u_table", 3 * (n_out + 1))  # row-major (n_out+1, 3)
        ode = m.f(z * S, lut(tt, table), cc) / S
        dae = {"t": tt, "x": z, "p": ca.vertcat(cc, table), "ode": ode}
    else:
        z = ca.SX.sym("z", m.n_x)
        ode = ca.substitute(m.ode, m.x, z * S) / S
        dae = {"x": z, "p": ca.vertcat(m.c, m.u), "ode": ode}
    # dense sparse-QR on the 6x6/8x8 Newton matrix: ~10 % faster than CasADi's csparse LU here
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": max_steps,
            "newton_scheme": "direct", "linear_solver": "qr", "show_eval_warnings": False,
            "disable_internal_warnings": True}  # library code never prints
    F = ca.integrator("lspump_cvodes", "cvodes", dae, 0.0, tout, opts)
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
        Use the native compiled driver (:mod:`lspump.native`: CVODES with stability limit
        detection, the model compiled to C; ~0.6 s once per machine, cached in
        :func:`cache_dir`). Default: whenever a C compiler is found; ``False`` (or no
        compiler) uses CasADi's CVODES interface, which lacks stability limit detection.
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
    S = state_scale(params)
    c = model.constants(params)
    U = inputs.at(t)
    if method == "fast":
        if jit is None:
            from . import native

            jit = native.available()
        X, info = _fast(params, t, x0, inputs, S, c, rtol or 1e-6, atol or 1e-6, max_steps,
                        progress, chunks, dt_save, bool(jit))
    else:
        X, info = _reference(params, t, x0, inputs, S, c, rtol or 1e-9, atol or 1e-9, progress)
    return SimulationResult(params, t, X, U, info, parameter_set)


def _fast(params, t, x0, inputs, S, c, rtol, atol, max_steps, progress, chunks, dt, jit):
    from . import native

    n_total = t.size - 1
    chunks = max(1, min(chunks, n_total))
    per = int(math.ceil(n_total / chunks))
    varying = not inputs.is_constant
    u0 = inputs.at(float(t[0]))
    lm = params.load_model
    X = np.empty((t.size, x0.size))
    X[0] = x0
    z = x0 / S
    steps = 0
    stald = 0
    wall = 0.0
    build = 0.0
    use_native = bool(jit)
    if use_native:
        t0 = time.perf_counter()
        try:
            native.library(lm)
        except (RuntimeError, OSError):
            use_native = False  # no working compiler: CasADi's interface
        build = time.perf_counter() - t0
    k = 0
    while k < n_total:
        m = min(per, n_total - k)
        # inputs at the piece's output points (held beyond the end of a schedule)
        table = inputs.at(t[k] + dt * np.arange(m + 1)) if varying else u0[None, :]
        t0 = time.perf_counter()
        try:
            if use_native:
                Z, st = native.run(lm, z, c, table, m, dt, rtol, atol, max_steps)
                stald += st["stald_order_reductions"]
            else:
                F = _cvodes(lm, m, dt, rtol, atol, max_steps, varying)
                pvec = np.r_[c, table.ravel()]
                Z = np.asarray(F(x0=z, p=pvec)["xf"]).T
                st = {"nsteps": int(F.stats().get("nsteps", 0))}
        except (RuntimeError, SolverError) as e:
            msg = native.explain(str(e).splitlines()[-1] if str(e) else "error")
            hint = ("raise max_steps" if "max_steps" in msg
                    else "try method='reference' or a smaller rtol/atol")
            raise SolverError(
                f"fast integrator (CVODES) failed between t = {t[k]:.6g} s and "
                f"{t[k + m]:.6g} s: {msg}; {hint}") from None
        wall += time.perf_counter() - t0
        if not np.all(np.isfinite(Z)):
            raise SolverError(f"fast integrator produced NaN/inf after t = {t[k]:.6g} s")
        X[k + 1:k + 1 + m] = Z * S
        z = Z[-1]
        steps += st["nsteps"]
        k += m
        if progress is not None:
            progress(k / n_total, float(t[k]))
    if use_native:
        integrator = ("CVODES (BDF, stability limit detection), native driver, exact AD "
                      "Jacobian")
    else:
        integrator = "CVODES (BDF) via CasADi, exact AD Jacobian"
    info = {"method": "fast", "integrator": integrator, "rtol": rtol, "atol": atol,
            "steps": steps, "wall_seconds": wall, "jit": use_native, "build_seconds": build,
            "stald_order_reductions": stald}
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
