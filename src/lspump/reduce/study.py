"""Nonlinear reductions against the full model (Ch. 8 item 2: "simulations are essential to
verify that the reduced order model still appropriately matches the full order model";
lspump extension).

For each order (default 6, 4, 2; :func:`lspump.reduce.nonlinear.singular_perturbation`):

* **step response** on the stable design (default ``thesis``): from the operating point of
  the set's FCV area, the area steps by ``step`` (relative, default +20 %) at t = 0; the full
  model (Eqs. 4-22, :func:`lspump.solve.simulation.simulate`) and the reduction are simulated
  over ``t_step`` seconds from the same state. The normalised RMS error of a signal y is
  ``nrms = rms(y_r − y) / (max y − min y)`` (the full response's range), for the discharge
  pressure x1 and the actuator position x6; ``nrms`` is the larger of the two.
* **oscillations** on the hunting scenarios (default ``thesis-scenario2``,
  ``thesis-scenario3``, Ch. 6): from the operating point with the actuator displaced by
  ``kick`` · y_max, ``t_osc`` seconds of both models; over the last ``t_measure`` seconds the
  dominant frequency (FFT, :func:`lspump.signals.dominant_frequency`) and the peak-to-peak of
  x6 are compared: ``frequency_rel = (f_r − f)/f``, ``p2p_rel = (pp_r − pp)/pp``.
  A reduction *keeps the hunting* when its x6 peak-to-peak over the last window is at least
  ``keep_fraction`` (default 0.5) of the full model's and its frequency is within 25 %; it
  *loses* it when its oscillation dies out (peak-to-peak below 1 % of the full model's).

References: Kokotovic, Khalil & O'Reilly, *Singular Perturbation Methods in Control* (1986);
Antoulas, *Approximation of Large-Scale Dynamical Systems* (2005) Ch. 1 (error measures).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._check import is_integer, positive, real
from ..errors import LspumpError, LspumpTypeError
from ..model import equations as model
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params, load_set
from ..results import Result, saved_fields
from ..signals import dominant_frequency
from ..solve.operating_point import trim
from ..solve.simulation import simulate
from ..solve.solver import Solver, as_solver
from .nonlinear import default_slow_states, singular_perturbation

__all__ = [
    "NonlinearReduction",
    "ReductionRow",
    "StepError",
    "ScenarioComparison",
    "compare_reduction",
    "nrms",
    "REDUCTION_SOLVER",
]

#: Solver of the comparisons: rtol = atol = 1e-7 on the scaled states.
REDUCTION_SOLVER = Solver(rtol=1e-7, atol=1e-7)


def nrms(y_ref: np.ndarray, y: np.ndarray) -> float:
    """Normalised RMS error rms(y − y_ref) / (max y_ref − min y_ref) [-] (``inf`` for a
    constant reference with a nonzero error, 0 if both are equal).

    Parameters
    ----------
    y_ref : ndarray
        The reference signal [any unit].
    y : ndarray
        The signal compared, same samples and unit.
    """
    y_ref, y = np.asarray(y_ref, float), np.asarray(y, float)
    err = float(np.sqrt(np.mean((y - y_ref) ** 2)))
    rng = float(np.ptp(y_ref))
    if rng == 0.0:
        return 0.0 if err == 0.0 else math.inf
    return err / rng


def _osc(t, y, t_measure):
    m = t >= t[-1] - t_measure - 1e-12
    return dominant_frequency(t[m], y[m]), float(np.ptp(y[m]))


@dataclass(frozen=True)
class StepError:
    """The step response's normalised RMS errors [-] (:func:`nrms`) of x1, x6 and the
    larger of the two."""

    nrms: float
    nrms_x1: float
    nrms_x6: float

    def to_dict(self) -> dict:
        return {"nrms": self.nrms, "nrms_x1": self.nrms_x1, "nrms_x6": self.nrms_x6}


@dataclass(frozen=True)
class ScenarioComparison:
    """One reduction against the full model on one hunting scenario: dominant frequencies
    [Hz] (``None``: no oscillation), x6 peak-to-peak [m] over the measuring window, their
    relative errors (``None`` without a reference), the ``hunting`` verdict ("kept", "lost",
    "changed") and the reduced run's integrator record ``info``."""

    frequency_hz: float | None
    frequency_full_hz: float | None
    p2p_x6: float
    p2p_x6_full: float
    frequency_rel: float | None
    p2p_rel: float | None
    hunting: str
    info: dict = field(default_factory=dict, compare=False)

    def to_dict(self) -> dict:
        """The CLI layout (without ``info``)."""
        return {
            "frequency_hz": self.frequency_hz,
            "frequency_full_hz": self.frequency_full_hz,
            "p2p_x6": self.p2p_x6,
            "p2p_x6_full": self.p2p_x6_full,
            "frequency_rel": self.frequency_rel,
            "p2p_rel": self.p2p_rel,
            "hunting": self.hunting,
        }


@dataclass(frozen=True)
class ReductionRow:
    """One order's comparison: its slow states, :class:`StepError` and a
    :class:`ScenarioComparison` per scenario."""

    order: int
    slow: tuple[str, ...]
    step: StepError
    scenarios: dict[str, ScenarioComparison]

    def to_dict(self) -> dict:
        return {
            "order": self.order,
            "slow": list(self.slow),
            "step": self.step.to_dict(),
            "scenarios": {k: v.to_dict() for k, v in self.scenarios.items()},
        }


@dataclass
class NonlinearReduction(Result):
    """Reduced nonlinear models simulated against the full model (module docstring).

    ``rows``: one :class:`ReductionRow` per order. ``runs``: the SimulationResults,
    ``{(set, order): result}`` (order 0 = the full model)."""

    step_set: str
    scenarios: tuple
    orders: tuple
    rows: list[ReductionRow]
    settings: dict
    runs: dict = field(default_factory=dict, repr=False)

    def row(self, order: int) -> ReductionRow:
        """The result's row of one reduced order (the reduced model's numbers per scenario).

        Parameters
        ----------
        order : int
            A reduced order present in the result (:attr:`orders`); another is an error listing them.
        """
        for r in self.rows:
            if r.order == order:
                return r
        raise LspumpError(
            f"no reduction of order {order} here (orders {', '.join(map(str, self.orders))})"
        )

    def to_dict(self, series: bool = True) -> dict:
        """The ``error`` part of ``lspump reduce --method singular-perturbation --json``
        per order, with the settings, and the saved ``fields`` :meth:`from_dict` rebuilds
        the comparison from: with ``series`` (default) the simulations too (the plots' data),
        without (the CLI's report) the comparison loads back without its plots.

        Parameters
        ----------
        series : bool
            Include the simulations (the plots' data); ``False`` for the CLI's report.
        """
        return {
            "step_set": self.step_set,
            "scenarios": list(self.scenarios),
            "orders": list(self.orders),
            "settings": self.settings,
            "reductions": [r.to_dict() for r in self.rows],
            **saved_fields(self, skip=() if series else ("runs",)),
        }

    def error(self, order: int) -> dict:
        """``{"nrms": ..., "frequency_rel": {set: ...}, "p2p_rel": {set: ...}, "hunting":
        {set: ...}}`` of one order (the ``error`` object of the CLI's JSON).

        Parameters
        ----------
        order : int
            A reduced order present in the result (:attr:`orders`).
        """
        r = self.row(order)
        return {
            "nrms": r.step.nrms,
            "nrms_x1": r.step.nrms_x1,
            "nrms_x6": r.step.nrms_x6,
            "frequency_rel": {k: v.frequency_rel for k, v in r.scenarios.items()},
            "p2p_rel": {k: v.p2p_rel for k, v in r.scenarios.items()},
            "hunting": {k: v.hunting for k, v in r.scenarios.items()},
        }

    def summary(self) -> str:
        lines = [
            f"nonlinear reductions (singular perturbation) against the full model: step "
            f"response on {self.step_set}, oscillations on {', '.join(self.scenarios)}"
        ]
        for r in self.rows:
            parts = [f"order {r.order} ({', '.join(r.slow)}): step nrms {r.step.nrms:.3g}"]
            for k, v in r.scenarios.items():
                f, ff = v.frequency_hz, v.frequency_full_hz
                parts.append(
                    f"{k}: {'-' if f is None else f'{f:.4g} Hz'} (full "
                    f"{'-' if ff is None else f'{ff:.4g}'} Hz), x6 p2p "
                    f"{1e3 * v.p2p_x6:.3g} mm (full {1e3 * v.p2p_x6_full:.3g}), "
                    f"hunting {v.hunting}"
                )
            lines.append("  " + "; ".join(parts))
        return "\n".join(lines)

    def to_frame(self):
        """One row per order and scenario."""
        import pandas as pd

        rows = []
        for r in self.rows:
            for k, v in r.scenarios.items():
                rows.append(
                    {
                        "order": r.order,
                        "scenario": k,
                        "step nrms": r.step.nrms,
                        "frequency [Hz]": v.frequency_hz,
                        "frequency full [Hz]": v.frequency_full_hz,
                        "frequency_rel": v.frequency_rel,
                        "p2p x6 [m]": v.p2p_x6,
                        "p2p x6 full [m]": v.p2p_x6_full,
                        "p2p_rel": v.p2p_rel,
                        "hunting": v.hunting,
                    }
                )
        return pd.DataFrame(rows)

    def plot(self) -> dict:
        """``{"step": Figure, <scenario>: Figure}``: full against reduced trajectories."""
        from ..plotting.reduce import plot_nonlinear_reduction

        figs = {}
        for key in (self.step_set,) + tuple(self.scenarios):
            full = self.runs.get((key, 0))
            if full is None:
                continue
            red = {f"order {o}": self.runs[(key, o)] for o in self.orders if (key, o) in self.runs}
            name = "step" if key == self.step_set else key
            figs[name] = plot_nonlinear_reduction(
                full, red, title=f"{key}: full model against singular-perturbation reductions"
            )
        return figs


def compare_reduction(
    orders=(6, 4, 2),
    *,
    step_set: Parameters | ParameterSet | str = "thesis",
    scenarios=("thesis-scenario2", "thesis-scenario3"),
    step: float = 0.2,
    t_step: float = 0.5,
    t_osc: float = 3.0,
    t_measure: float = 1.5,
    kick: float = 0.05,
    keep_fraction: float = 0.5,
    dt_save: float = 2e-4,
    solver: Solver | None = None,
    progress=None,
) -> NonlinearReduction:
    """Simulate the singular-perturbation reductions of ``orders`` against the full model.

    Parameters
    ----------
    orders : sequence of int
        Reduction orders (6, 4, 2 for the motor model).
    step_set : set name, Parameters or ParameterSet
        Stable design of the step response.
    scenarios : sequence of set names or ParameterSets
        Hunting designs of the oscillation comparison.
    step : float
        Relative FCV-area step [-].
    t_step, t_osc, t_measure : float
        Step-response length, oscillation run length and measuring window [s].
    kick : float
        Initial actuator displacement from the operating point, in units of y_max [-].
    keep_fraction : float
        Fraction of the full model's x6 peak-to-peak that counts as keeping the hunting.
    dt_save : float
        Output step of both models [s].
    solver : Solver
        Tolerances (rtol, atol on the scaled states) of both; default :data:`REDUCTION_SOLVER`.
    progress : callable, optional
        ``progress(fraction)``.
    """
    solver = as_solver(solver if solver is not None else REDUCTION_SOLVER)
    t_osc = positive(t_osc, "t_osc", unit="s")
    t_measure = real(t_measure, "t_measure", lo=0.0, hi=t_osc, lo_open=True, hi_open=True, unit="s")
    t_step = positive(t_step, "t_step", unit="s")
    step = real(step, "step", lo=-0.9, hi=5.0, lo_open=True, hi_open=True)
    if step == 0:
        raise LspumpError(
            "step (the relative FCV area change) must be nonzero, got 0",
            argument="step",
            value=step,
            valid="in (-0.9, 5), nonzero",
        )
    keep_fraction = real(keep_fraction, "keep_fraction", lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    if progress is not None and not callable(progress):
        raise LspumpTypeError("compare_reduction: progress must be a callable or None")
    if is_integer(orders):
        orders = (int(orders),)
    if not isinstance(orders, (list, tuple)) or not orders:
        raise LspumpError(
            f"compare_reduction: orders must be a non-empty sequence of orders, e.g. (6, 4, 2), "
            f"got {orders!r}"
        )
    if len(set(orders)) != len(orders):
        raise LspumpError(f"compare_reduction: each order once, got {orders!r}")
    if isinstance(scenarios, (str, Parameters, ParameterSet)):
        scenarios = (scenarios,)
    if not isinstance(scenarios, (list, tuple)) or not scenarios:
        raise LspumpError(
            "compare_reduction: scenarios must be a non-empty sequence of parameter sets, e.g. "
            f"('thesis-scenario2', 'thesis-scenario3'), got {scenarios!r}"
        )
    ps = load_set(step_set) if isinstance(step_set, str) else step_set
    p_step, step_name = as_params(ps, "compare_reduction: step_set")
    for o in orders:
        default_slow_states(p_step, o)  # validates the orders
    sc_sets = [load_set(s) if isinstance(s, str) else s for s in scenarios]
    sc_params = [as_params(s, "compare_reduction: scenarios") for s in sc_sets]
    total = (1 + len(orders)) * (1 + len(sc_params))
    done = [0]

    def tick():
        done[0] += 1
        if progress is not None:
            progress(done[0] / total)

    runs: dict = {}
    names = model.state_names(p_step)
    i1, i6 = names.index("x1"), names.index("x6")
    # --- the step response
    op0 = trim(p_step)
    p1 = p_step.replace(A_o=p_step.A_o * (1 + step))
    full = simulate(
        p1, t_end=t_step, x0=op0.state, dt_save=dt_save, solver=solver, parameter_set=step_name
    )
    runs[(step_name, 0)] = full
    tick()
    step_err = {}
    for o in orders:
        red = singular_perturbation(p1, o).simulate(
            t_end=t_step, x0=op0.state, dt_save=dt_save, solver=solver
        )
        runs[(step_name, o)] = red
        e1 = nrms(full.x[:, i1], red.x[:, i1])
        e6 = nrms(full.x[:, i6], red.x[:, i6])
        step_err[o] = StepError(max(e1, e6), e1, e6)
        tick()
    # --- the oscillations
    osc: dict = {o: {} for o in orders}
    sc_names = []
    for params, name in sc_params:
        sc_names.append(name)
        nm = model.state_names(params)
        j6 = nm.index("x6")
        op = trim(params)
        x0 = op.state.copy()
        x0[j6] = min(max(x0[j6] + kick * params.y_max, 0.0), params.y_max)
        f_full = simulate(
            params, t_end=t_osc, x0=x0, dt_save=dt_save, solver=solver, parameter_set=name
        )
        runs[(name, 0)] = f_full
        tick()
        ff, pf = _osc(f_full.t, f_full.x[:, j6], t_measure)
        for o in orders:
            r = singular_perturbation(params, o).simulate(
                t_end=t_osc, x0=x0, dt_save=dt_save, solver=solver
            )
            runs[(name, o)] = r
            fr, pr = _osc(r.t, r.x[:, j6], t_measure)
            if fr is None or pr < 0.01 * pf:
                hunting = "lost"
            elif pr >= keep_fraction * pf and ff is not None and abs(fr - ff) <= 0.25 * ff:
                hunting = "kept"
            else:
                hunting = "changed"
            osc[o][name] = ScenarioComparison(
                fr,
                ff,
                pr,
                pf,
                None if (fr is None or not ff) else (fr - ff) / ff,
                (pr - pf) / pf if pf > 0 else None,
                hunting,
                {
                    k: v
                    for k, v in r.solver.items()
                    if k in ("integrator", "reference_steps", "restarts", "wall_seconds")
                },
            )
            tick()
    rows = [
        ReductionRow(int(o), tuple(default_slow_states(p_step, o)), step_err[o], osc[o])
        for o in orders
    ]
    settings = {
        "step": step,
        "t_step": t_step,
        "t_osc": t_osc,
        "t_measure": t_measure,
        "kick": kick,
        "keep_fraction": keep_fraction,
        "dt_save": dt_save,
        "solver": solver.to_dict(),
    }
    return NonlinearReduction(
        step_name, tuple(sc_names), tuple(int(o) for o in orders), rows, settings, runs
    )
