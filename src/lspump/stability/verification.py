"""Verification of describing-function predictions by simulation (Ch. 6, Figs. 45-46, 48-49,
51-52).

For each saturation case two simulations are run from the operating point perturbed by 1/1000
of each state (the perturbation of Ch. 4.2):

* the *loop simulation*: G(s) in the positive loop with the nonlinearity,
  ẋ = A' x + B·N(C x) (deviation variables, SciPy BDF with the exact piecewise Jacobian);
* the *nonlinear simulation*: the full model (fast path).

The saturated quantity's frequency (FFT) and amplitude (peak-to-peak / 2) after the transient
are compared with the prediction (the stable limit cycle of largest amplitude; an unstable
limit cycle predicts a threshold, not an oscillation): ``confirmed`` (a sustained oscillation
within ``freq_tol`` of the predicted frequency), ``refuted`` (no sustained oscillation, or
another frequency), ``oscillation without prediction``, or ``no oscillation, no stable limit
cycle predicted``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._check import positive, real
from ..errors import LspumpError, LspumpTypeError, SolverError
from ..model import equations as model
from ..results import Result, saved_fields
from ..signals import dominant_frequency
from ..solve.operating_point import OperatingPoint
from ..solve.simulation import simulate
from ..solve.solver import Solver, as_solver
from .describing import DescribingFunctionAnalysis

__all__ = [
    "Measured",
    "Verification",
    "verify",
    "measure",
    "simulate_loop",
    "LinearComparison",
    "compare_linear_nonlinear",
]


@dataclass(frozen=True)
class Measured:
    """Oscillation measured on the saturated quantity over the last part of a run."""

    sustained: bool
    frequency_hz: float | None
    amplitude: float  # peak-to-peak / 2 [units of the saturated quantity]
    diverged: bool = False

    def to_dict(self) -> dict:
        return {
            "sustained": self.sustained,
            "frequency_hz": self.frequency_hz,
            "amplitude": self.amplitude,
            "diverged": self.diverged,
        }


@dataclass
class Verification(Result):
    """Prediction against loop and nonlinear simulations, with verdicts."""

    analysis: DescribingFunctionAnalysis
    loop: Measured
    nonlinear: Measured
    t_loop: np.ndarray = field(repr=False)
    y_loop: np.ndarray = field(repr=False)
    t_nl: np.ndarray = field(repr=False)
    y_nl: np.ndarray = field(repr=False)
    freq_tol: float = 0.15

    @property
    def prediction(self):
        stable = [i for i in self.analysis.intersections if i.stable]
        return max(stable, key=lambda i: i.amplitude) if stable else None

    def verdict(self, m: Measured) -> str:
        """The verdict on the prediction from a measured response: "confirmed", "refuted", ...

        Parameters
        ----------
        m : Measured
            What one simulation showed (sustained or not, frequency [Hz], diverged).
        """
        pred = self.prediction
        if pred is None:
            if m.diverged:
                return "diverges, no stable limit cycle predicted"
            return (
                "oscillation without prediction"
                if m.sustained
                else "no oscillation, no stable limit cycle predicted"
            )
        if m.diverged:
            return "refuted (diverges)"
        if not m.sustained or m.frequency_hz is None:
            return "refuted"
        err = abs(m.frequency_hz - pred.frequency_hz) / pred.frequency_hz
        return "confirmed" if err <= self.freq_tol else "refuted"

    def rows(self) -> list[dict]:
        pred = self.prediction
        out = []
        for label, m in (
            ("loop (G(s) + nonlinearity)", self.loop),
            ("nonlinear model", self.nonlinear),
        ):
            row = {
                "simulation": label,
                "predicted_hz": pred.frequency_hz if pred else None,
                "measured_hz": m.frequency_hz,
                "predicted_amplitude": pred.amplitude if pred else None,
                "measured_amplitude": m.amplitude,
                "sustained": m.sustained,
                "verdict": self.verdict(m),
            }
            if pred and m.frequency_hz:
                row["frequency_error"] = (m.frequency_hz - pred.frequency_hz) / pred.frequency_hz
                row["amplitude_error"] = (m.amplitude - pred.amplitude) / pred.amplitude
            out.append(row)
        return out

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame(self.rows())

    def to_dict(self) -> dict:
        return {
            "case": self.analysis.case,
            "rows": self.rows(),
            "loop": self.loop.to_dict(),
            "nonlinear": self.nonlinear.to_dict(),
            **saved_fields(self),
        }

    def summary(self) -> str:
        lines = [f"verification of the {self.analysis.case}-case prediction"]
        for r in self.rows():
            mh = r["measured_hz"]
            lines.append(
                f"  {r['simulation']}: measured {'-' if mh is None else f'{mh:.4g} Hz'}"
                f", amplitude {r['measured_amplitude']:.3g}: {r['verdict']}"
            )
        return "\n".join(lines)

    def plot(self):
        """The saturated quantity in both simulations (Figs. 45-46, 48-49, 51-52)."""
        from ..plotting.stability import plot_verification

        return plot_verification(self)


def measure(t: np.ndarray, y: np.ndarray, scale: float, *, tail: float = 0.3) -> Measured:
    """Oscillation of ``y(t)`` over the last ``tail`` fraction of the run.

    Sustained when the last window's peak-to-peak is at least half the previous window's and
    above 1e-9 of ``scale`` (a decaying transient shrinks by far more between windows);
    diverged when it still grows (x1.5) beyond 10 ``scale`` (an unstable mode outside the
    nonlinearity's reach, as in the thesis's Fig. 52).

    Parameters
    ----------
    t : ndarray
        Time [s].
    y : ndarray
        The signal [SI].
    scale : float
        Its typical magnitude [SI], > 0.
    tail : float
        Fraction of the run measured [-], in (0, 1).
    """
    n = y.size
    k = max(8, int(n * tail))
    last, prev = y[-k:], y[-2 * k : -k]
    if not np.all(np.isfinite(y)):
        return Measured(False, None, math.inf, True)
    p_last, p_prev = float(np.ptp(last)), float(np.ptp(prev))
    diverged = p_last > 1.5 * p_prev and p_last > 10 * scale
    sustained = p_last > 1e-9 * scale and p_last >= 0.5 * p_prev and not diverged
    f = dominant_frequency(t[-k:], last) if (sustained or diverged) else None
    return Measured(bool(sustained), f, p_last / 2, bool(diverged))


def simulate_loop(
    analysis: DescribingFunctionAnalysis, x0: np.ndarray, t_end: float, dt: float = 2e-4
):
    """ẋ = A' x + B N(C x) from ``x0`` (deviations) with CVODES (saturation, dead zone) or
    SciPy BDF (any other static nonlinearity), both with the exact piecewise Jacobian.

    Parameters
    ----------
    analysis : DescribingFunctionAnalysis
        The loop and its nonlinearity.
    x0 : ndarray
        Initial deviation of the loop's states [SI].
    t_end : float
        End time [s], > 0.
    dt : float
        Output step [s], > 0.
    """
    from .describing import DeadZone, Saturation

    G, nl = analysis.G, analysis.nonlinearity
    A, b, c = G.A, G.B[:, 0], G.C[0]
    t_eval = np.arange(0.0, t_end + dt / 2, dt)
    S = _scales(G)
    if isinstance(nl, (Saturation, DeadZone)):
        import casadi as ca

        z = ca.SX.sym("z", A.shape[0])
        x = z * S
        y = ca.dot(ca.DM(c), x)
        if isinstance(nl, Saturation):
            w = nl.k * ca.fmin(nl.hi, ca.fmax(nl.lo, y))
        else:
            w = nl.k * (ca.fmax(0, y - nl.delta) + ca.fmin(0, y + nl.delta))
        ode = (ca.mtimes(ca.DM(A), x) + ca.DM(b) * w) / S
        F = ca.integrator(
            "loop",
            "cvodes",
            {"x": z, "ode": ode},
            0.0,
            list(t_eval[1:]),
            {"abstol": 1e-8, "reltol": 1e-8, "max_num_steps": 10**7},
        )
        try:
            Z = np.asarray(F(x0=x0 / S)["xf"]).T * S
        except RuntimeError as e:
            raise SolverError(f"loop simulation failed: {str(e).splitlines()[-1]}") from None
        X = np.vstack([x0[None, :], Z])
        return t_eval, X @ c
    from scipy.integrate import solve_ivp

    def f(_t, x):
        return A @ x + b * float(nl(c @ x))

    def jac(_t, x):
        return A + np.outer(b, c) * float(nl.derivative(c @ x))

    sol = solve_ivp(
        f, (0.0, t_end), x0, method="BDF", jac=jac, t_eval=t_eval, rtol=1e-7, atol=1e-9 * S
    )
    if sol.status != 0:
        raise SolverError(f"loop simulation failed: {sol.message}")
    return sol.t, sol.y.T @ c


def _scales(G):
    """The state scale of G's states (drift states left out) [SI]."""
    return G.op.free_scale()


_DT_NL = 5e-4  # output step of the nonlinear verification run [s]


def verify(
    analysis: DescribingFunctionAnalysis,
    *,
    t_end: float | None = None,
    perturbation: float = 1e-3,
    freq_tol: float = 0.15,
    solver: Solver | None = None,
) -> Verification:
    """Run both simulations and compare with ``analysis``'s prediction.

    ``t_end`` [s] defaults to 40 periods of the predicted frequency (at least 2 s, at most 8 s),
    or 4 s without a prediction; it is rounded up to the 0.5 ms output grid. ``solver`` is used
    for the nonlinear run (the loop simulation is linear plus the saturation and runs on
    CasADi's CVODES at 1e-8).

    Parameters
    ----------
    analysis : DescribingFunctionAnalysis
        The prediction to check (:func:`~lspump.stability.describing.analyze`).
    t_end : float, optional
        Simulated time [s], > 0; default 40 predicted periods (2 s .. 8 s), 4 s without a
        prediction.
    perturbation : float
        Relative initial perturbation of the states from the operating point [-], in (0, 1).
    freq_tol : float
        Relative tolerance on the frequency for "agrees" [-], > 0 (0.15 = 15 %).
    solver : Solver, optional
        Integrator of the nonlinear run; default ``Solver()``.
    """
    if not isinstance(analysis, DescribingFunctionAnalysis):
        raise LspumpTypeError(
            f"verify: analysis must be a DescribingFunctionAnalysis "
            f"(lspump.analyze(G, sat)), got {type(analysis).__name__}"
        )
    solver = as_solver(solver)
    perturbation = real(perturbation, "perturbation", lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    freq_tol = real(freq_tol, "freq_tol", lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    G = analysis.G
    op = G.op
    stable = [i for i in analysis.intersections if i.stable]
    if t_end is None:
        t_end = min(8.0, max(2.0, 40 / stable[0].frequency_hz)) if stable else 4.0
    else:
        t_end = positive(t_end, "t_end", unit="s")
    t_end = math.ceil(t_end / _DT_NL - 1e-9) * _DT_NL
    dx0 = perturbation * op.state
    k = model.state_names(op.params).index(G.state)
    if dx0[k] == 0:
        dx0[k] = perturbation * model.state_scale(op.params)[k]
    span = op.params.y_max if G.case == "actuator" else 2 * op.params.spool_travel
    tl, yl = simulate_loop(analysis, dx0[op.free], t_end)  # the loop has no drift states
    res = simulate(op.params, t_end=t_end, x0=op.state + dx0, dt_save=_DT_NL, solver=solver)
    ynl = res.signal(G.state) - op.state[k]
    return Verification(
        analysis, measure(tl, yl, span), measure(res.t, ynl, span), tl, yl, res.t, ynl, freq_tol
    )


# ---------------------------------------------------------------------- linear vs nonlinear
@dataclass
class LinearComparison(Result):
    """Ch. 4.2 (Figs. 34-37): linear and nonlinear responses to the same small perturbation.

    Per state: the initial slope of both models (the nonlinear right-hand side at the
    perturbed state against J·δ), the normalised RMS difference over the first oscillations
    (RMS of the difference over the peak-to-peak of the nonlinear response in that window),
    and the final-value difference (relative to the same peak-to-peak).
    """

    t: np.ndarray
    x_lin: np.ndarray  # deviations, (n, n_x)
    x_nl: np.ndarray
    names: tuple[str, ...]
    slope_lin: np.ndarray
    slope_nl: np.ndarray
    t_transient: float
    tol_slope: float = 0.05
    tol_transient: float = 0.05
    tol_final: float = 0.01

    def rows(self) -> list[dict]:
        out = []
        win = self.t <= self.t_transient
        for i, n in enumerate(self.names):
            a, b = self.x_lin[:, i], self.x_nl[:, i]
            span = max(float(np.ptp(b[win])), 1e-300)
            sl = abs(self.slope_lin[i] - self.slope_nl[i]) / max(abs(self.slope_nl[i]), 1e-300)
            nrms = float(np.sqrt(np.mean((a[win] - b[win]) ** 2)) / span)
            fin = abs(a[-1] - b[-1]) / span
            ok = sl < self.tol_slope and nrms < self.tol_transient and fin < self.tol_final
            out.append(
                {
                    "state": n,
                    "slope_linear": float(self.slope_lin[i]),
                    "slope_nonlinear": float(self.slope_nl[i]),
                    "slope_rel_diff": float(sl),
                    "transient_nrms": nrms,
                    "final_diff": float(fin),
                    "verdict": "match" if ok else "differs",
                }
            )
        return out

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame(self.rows())

    def to_dict(self) -> dict:
        return {"t_transient": self.t_transient, "rows": self.rows(), **saved_fields(self)}

    def summary(self) -> str:
        rows = self.rows()
        bad = [r["state"] for r in rows if r["verdict"] != "match"]
        worst = max(r["transient_nrms"] for r in rows)
        return (
            f"linear against nonlinear (Ch. 4.2): {len(rows) - len(bad)} of {len(rows)} "
            f"signals match (largest transient NRMS {worst:.2g})"
            + (f"; differ: {', '.join(bad)}" if bad else "")
        )

    def plot(self):
        """Linear and nonlinear response per state (Figs. 34-37)."""
        from ..plotting.stability import plot_linear_comparison

        return plot_linear_comparison(self)


def compare_linear_nonlinear(
    op: OperatingPoint,
    *,
    perturbation: float = 1e-3,
    t_end: float = 2.0,
    dt: float = 1e-4,
    solver: Solver | None = None,
) -> LinearComparison:
    """Perturb ``op`` by ``perturbation`` of each state (zero states by that fraction of their
    typical scale) and simulate the linear and the nonlinear model (Ch. 4.2). The nonlinear run
    uses ``solver`` (default ``Solver(rtol=1e-8, atol=1e-8)``).

    Parameters
    ----------
    op : OperatingPoint
        The equilibrium both models start from (:func:`~lspump.solve.operating_point.trim`).
    perturbation : float
        Relative initial perturbation of every state [-], in (0, 1) (a zero state is
        perturbed by this fraction of its typical scale).
    t_end : float
        Duration of both responses [s], > 0.
    dt : float
        Output step of both responses [s], > 0 (the linear one is propagated exactly by
        expm(J dt)).
    solver : Solver, optional
        Integrator of the nonlinear run; default ``Solver(rtol=1e-8, atol=1e-8)``.
    """
    from scipy.linalg import expm

    if not isinstance(op, OperatingPoint):
        raise LspumpTypeError(
            f"compare_linear_nonlinear: op must be an OperatingPoint, got {type(op).__name__}"
        )
    solver = as_solver(solver, Solver(rtol=1e-8, atol=1e-8))
    p = op.params
    if op.fixed:
        raise LspumpError(
            "compare_linear_nonlinear: the system has drift states ("
            + ", ".join(op.fixed)
            + ") that move at the operating point; the linear model holds them as parameters, "
            "so the two responses are not comparable state by state"
        )
    names = model.state_names(p)
    S = model.state_scale(p)
    d0 = perturbation * np.where(op.state != 0, op.state, S)
    J = op.jacobian()
    n_t = int(round(t_end / dt))
    t = np.linspace(0.0, n_t * dt, n_t + 1)
    Phi = expm(J * dt)
    X = np.empty((t.size, d0.size))
    X[0] = d0
    for k in range(n_t):
        X[k + 1] = Phi @ X[k]
    res = simulate(p, t_end=t[-1], x0=op.state + d0, dt_save=dt, solver=solver)
    Xn = res.x - op.state
    slope_nl = model.rhs(p, op.state + d0, op.inputs) - model.rhs(p, op.state, op.inputs)
    slope_lin = J @ d0
    # swash angle and margin (Figs. 34-37 show them too): linear rows of C, nonlinear outputs
    from ..solve.linearization import linearize

    C_out = linearize(p, op).C[len(names) :]
    out0 = model.outputs_numpy(
        op.state[None, :], op.inputs[None, :], model.constants(p), p.model_key
    )
    extra = ("swash_angle", "margin_pressure")
    X = np.hstack([X, X @ C_out.T])
    Xn = np.hstack([Xn, np.column_stack([res.outputs[k] - out0[k][0] for k in extra])])
    slope_lin = np.concatenate([slope_lin, C_out @ slope_lin])
    slope_nl = np.concatenate([slope_nl, C_out @ slope_nl])
    osc = [e for e in op.eigenvalues if e.imag > 0]
    slow = min(osc, key=lambda e: e.imag) if osc else None
    t_tr = min(t_end, 3 * 2 * math.pi / slow.imag) if slow is not None else t_end
    return LinearComparison(t, X, Xn, names + extra, slope_lin, slope_nl, t_tr)
