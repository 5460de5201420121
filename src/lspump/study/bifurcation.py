"""A bifurcation diagram with the describing function and long simulations overlaid.

:func:`bifurcation_study` continues equilibria and cycles in one parameter
(:func:`lspump.orbits.continuation`) and, at ``n_overlay`` values across the range, adds

* the DF predictions of both saturation cases (Ch. 5-6): every stable intersection of
  G(jω) with −1/N(A) as x6 = x6_o ± |A_x6| at its frequency, where A_x6 is the x6 swing of the
  quasi-linear mode (:func:`lspump.study.scoreboard.df_mode`; in the actuator case A itself);
* a long simulation of the full model from the equilibrium perturbed along its least stable
  mode (5 % of the state scale): x6 min and max and the dominant frequency over the last
  quarter of the run, the brute-force answer that the exact branches should pass through;
  ``state`` says whether it ``settled``, reached a ``cycle`` (x6 peak-to-peak within 2 % over
  the last two quarters) or is still a ``transient`` (near a bifurcation the decay or growth
  is slow: the simulation has not found the answer yet, the exact branches have).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .._check import integer, real
from ..errors import LspumpError, LspumpTypeError, NoEquilibriumError, SolverError
from ..model import equations as model
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..orbits.continuation import ContinuationResult, continuation
from ..orbits.system import pump_family
from ..results import Result, saved_fields
from ..solve.operating_point import trim
from ..solve.simulation import simulate
from ..solve.solver import Solver
from ..stability.describing import analyze, saturation_for
from ..stability.loop import loop_transfer
from .scoreboard import df_mode

__all__ = [
    "BifurcationStudy",
    "DfPoint",
    "SimulationPoint",
    "bifurcation_study",
    "df_points",
    "simulation_point",
]

_SIM = Solver(rtol=1e-7, atol=1e-7)


@dataclass(frozen=True)
class DfPoint:
    """One stable describing-function intersection at a value of the continued parameter.

    Attributes
    ----------
    value : float
        The continued parameter's value [SI] (NaN when not given).
    case : str
        ``"actuator"`` or ``"spool"``.
    frequency_hz : float
        Predicted frequency [Hz].
    amplitude : float
        Predicted amplitude of the saturated state [m].
    x6_amplitude, x6_min, x6_max : float
        The predicted actuator swing about the equilibrium, and its ends [m].
    """

    value: float
    case: str
    frequency_hz: float
    amplitude: float
    x6_amplitude: float
    x6_min: float
    x6_max: float

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class SimulationPoint:
    """A long simulation at a value of the continued parameter (:func:`simulation_point`).

    Attributes
    ----------
    value : float
        The continued parameter's value [SI] (NaN when not given).
    x6_min, x6_max, peak_to_peak : float
        Actuator position over the last quarter of the run [m].
    frequency_hz : float or None
        Its dominant frequency [Hz]; ``None`` when the run settled.
    t_end : float
        Length of the run [s].
    state : str
        ``"settled"``, ``"cycle"`` or ``"transient"`` (still changing in the last half).
    """

    value: float
    x6_min: float
    x6_max: float
    peak_to_peak: float
    frequency_hz: float | None
    t_end: float
    state: str

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def df_points(p: Parameters, value: float = math.nan) -> list[DfPoint]:
    """Every stable DF intersection of both cases at ``p`` (:class:`DfPoint`, tagged with
    ``value`` [SI], the continued parameter's value).

    Parameters
    ----------
    p : Parameters
        The design.
    value : float
        The continued parameter's value the points are tagged with [SI units of the parameter].
    """
    op = trim(p)
    i6 = model.state_names(p).index("x6")
    out = []
    for case in ("actuator", "spool"):
        G = loop_transfer(op, case)
        try:
            a = analyze(G, saturation_for(G))
        except LspumpError:
            continue  # no linear range for this case (the spool on its stop)
        for i in a.intersections:
            if not i.stable:
                continue
            a6 = float(abs(df_mode(a, i)[i6]))
            out.append(
                DfPoint(
                    value=float(value),
                    case=case,
                    frequency_hz=float(i.frequency_hz),
                    amplitude=float(i.amplitude),
                    x6_amplitude=a6,
                    x6_min=float(op.state[i6] - a6),
                    x6_max=float(op.state[i6] + a6),
                )
            )
    return out


def simulation_point(p: Parameters, t_end: float = 8.0, value: float = math.nan) -> SimulationPoint:
    """The brute-force answer at ``p``: simulate ``t_end`` [s] from the equilibrium perturbed
    along its least stable mode; x6 min, max and the dominant frequency over the last quarter
    (a :class:`SimulationPoint` tagged with ``value`` [SI], the continued parameter's value).

    Parameters
    ----------
    p : Parameters
        The design.
    t_end : float
        Simulated time [s], > 0.
    value : float
        The continued parameter's value the point is tagged with [SI units of the parameter].
    """
    S = model.state_scale(p)
    op = trim(p)
    ev, V = np.linalg.eig(model.jacobian(p, op.state, op.inputs) * S[None, :] / S[:, None])
    v = np.real(V[:, int(np.argmax(ev.real))])
    x0 = op.state + 0.05 * v / max(np.max(np.abs(v)), 1e-300) * S
    res = simulate(p, t_end=t_end, x0=x0, dt_save=2e-4, solver=_SIM, chunks=1)
    m = res.metrics(["x6"], window=(0.75 * t_end, None))["x6"]
    m3 = res.metrics(["x6"], window=(0.5 * t_end, 0.75 * t_end))["x6"]
    settled = m["peak_to_peak"] < 1e-4 * S[model.state_names(p).index("x6")]
    change = abs(m["peak_to_peak"] - m3["peak_to_peak"]) / max(m["peak_to_peak"], 1e-300)
    state = "settled" if settled else "cycle" if change < 0.02 else "transient"
    f = m["dominant_frequency_hz"]
    return SimulationPoint(
        value=float(value),
        x6_min=float(m["min"]),
        x6_max=float(m["max"]),
        peak_to_peak=float(m["peak_to_peak"]),
        frequency_hz=None if settled or f is None else float(f),
        t_end=float(t_end),
        state=state,
    )


@dataclass
class BifurcationStudy(Result):
    """A :class:`~lspump.orbits.continuation.ContinuationResult` with DF predictions and long
    simulations at sampled parameter values."""

    continuation: ContinuationResult
    df: list[DfPoint] = field(default_factory=list)
    simulations: list[SimulationPoint] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {
            **{k: v for k, v in self.continuation.to_dict().items() if k != "fields"},
            "df_predictions": [d.to_dict() for d in self.df],
            "simulations": [s.to_dict() for s in self.simulations],
            **saved_fields(self),
        }

    def summary(self) -> str:
        lines = [self.continuation.summary()]
        key = self.continuation.key
        for s in self.simulations:
            f = s.frequency_hz
            lines.append(
                f"  simulation at {key} = {s.value:.5g}: x6 {s.x6_min:.4g} .. "
                f"{s.x6_max:.4g} m, "
                + ("settles" if f is None else f"{f:.4g} Hz")
                + (" (still in transient)" if s.state == "transient" else "")
            )
        for d in self.df:
            lines.append(
                f"  DF {d.case} at {key} = {d.value:.5g}: {d.frequency_hz:.4g} "
                f"Hz, x6 ± {d.x6_amplitude:.3g} m"
            )
        return "\n".join(lines)

    def to_frame(self):
        import pandas as pd

        rows = [{"kind": "simulation", **s.to_dict()} for s in self.simulations]
        rows += [{"kind": f"DF {d.case}", **d.to_dict()} for d in self.df]
        return pd.concat([self.continuation.to_frame(), pd.DataFrame(rows)], ignore_index=True)

    def plot(self, state: str = "x6"):
        """The bifurcation diagram of ``state`` with the DF predictions and the simulated swings.

        Parameters
        ----------
        state : str
            The state on the vertical axis (``"x1"`` .. ``"x8"``); the DF and simulation overlays
            are drawn for ``"x6"`` only (they are actuator swings).
        """
        from ..plotting.orbits import plot_bifurcation_diagram

        if state != "x6":  # the overlays are x6 swings
            return plot_bifurcation_diagram(self.continuation, state=state)
        overlays = {}
        # the DF's x6 swing often leaves the physical range (0 .. y_max) by orders of
        # magnitude: those points are drawn clipped to the axis the model can reach
        c = self.continuation
        cyc = c.cycles
        ys = (
            list(c.equilibria[state])
            + [y for k in ("min", "max") for y in (cyc[f"{k}_{state}"] if len(cyc) else [])]
            + [y for s in self.simulations for y in (s.x6_min, s.x6_max)]
        )
        lo, hi = (min(ys), max(ys)) if ys else (-np.inf, np.inf)
        pad = 0.15 * (hi - lo) if np.isfinite(hi - lo) and hi > lo else 0.0
        lo, hi = lo - pad, hi + pad
        for case in ("actuator", "spool"):
            pts = [d for d in self.df if d.case == case]
            if pts:
                v = [d.value for d in pts for _ in (0, 1)]
                y = [min(max(e, lo), hi) for d in pts for e in (d.x6_min, d.x6_max)]
                f = [d.frequency_hz for d in pts for _ in (0, 1)]
                n_out = sum(1 for d in pts for e in (d.x6_min, d.x6_max) if not lo <= e <= hi)
                label = f"DF {case} case (stable intersection)"
                if n_out:
                    label += f", {n_out} clipped to the axis"
                overlays[label] = (v, y, f)
        for which, label in (
            ("final", "simulation ({t:g} s, last quarter)"),
            ("transient", "simulation still in transient ({t:g} s)"),
        ):
            sims = [
                s for s in self.simulations if (s.state == "transient") == (which == "transient")
            ]
            if sims:
                v = [s.value for s in sims for _ in (0, 1)]
                y = [e for s in sims for e in (s.x6_min, s.x6_max)]
                f = [
                    np.nan if s.frequency_hz is None else s.frequency_hz
                    for s in sims
                    for _ in (0, 1)
                ]
                overlays[label.format(t=sims[0].t_end)] = (v, y, f)
        return plot_bifurcation_diagram(self.continuation, state=state, overlays=overlays)


def bifurcation_study(
    params: Parameters | ParameterSet,
    key: str,
    start: float,
    stop: float,
    *,
    n_overlay: int = 10,
    t_sim: float = 8.0,
    progress: Callable[[float, str], None] | None = None,
    **continuation_options,
) -> BifurcationStudy:
    """:func:`lspump.orbits.continuation` from ``start`` to ``stop`` [SI] plus the DF and
    ``t_sim``-second simulations at ``n_overlay`` evenly spaced values (module docstring).
    ``continuation_options`` go to :func:`~lspump.orbits.continuation`.

    Parameters
    ----------
    params : Parameters or ParameterSet
        The design continued.
    key : str
        The continuation parameter (a :class:`~lspump.model.parameters.Parameters` field).
    start, stop : float
        Range of ``key`` [SI units of ``key``].
    n_overlay : int
        Values of ``key`` with a DF analysis and a simulation overlaid, >= 0.
    t_sim : float
        Length of each overlay simulation [s], > 0.
    progress : callable, optional
        ``progress(fraction, stage)``.
    **continuation_options
        Keywords of :func:`~lspump.orbits.continuation.continuation`.
    """
    n_overlay = integer(n_overlay, "n_overlay", lo=0, hi=200)
    t_sim = real(t_sim, "t_sim", lo=0.1, hi=100.0, unit="s")
    p, _ = as_params(params, "bifurcation_study: params")
    import inspect

    from .._check import did_you_mean

    allowed = [
        n
        for n, a in inspect.signature(continuation).parameters.items()
        if a.kind == a.KEYWORD_ONLY and n != "progress"
    ]
    for opt in continuation_options:  # Python's TypeError from deep inside before
        if opt not in allowed:
            raise LspumpTypeError(
                f"bifurcation_study: unknown continuation option {opt!r}"
                f"{did_you_mean(opt, allowed)}; options: {', '.join(allowed)}",
                argument=opt,
            )

    def sub(lo, hi):
        return (lambda f, what: progress(lo + (hi - lo) * f, what)) if progress else None

    res = continuation(params, key, start, stop, progress=sub(0.0, 0.7), **continuation_options)
    fam = pump_family(p, key)
    df, sims = [], []
    values = np.linspace(start, stop, n_overlay) if n_overlay > 1 else [start][:n_overlay]
    for k, v in enumerate(values):
        if progress:
            progress(
                0.7 + 0.3 * k / max(len(values), 1),
                f"DF and a {t_sim:g} s simulation at {key} = {v:.4g}",
            )
        pv = fam.parameters(float(v))
        try:
            df += df_points(pv, float(v))
            sims.append(simulation_point(pv, t_sim, float(v)))
        except (NoEquilibriumError, SolverError) as e:
            res.notes.append(f"no overlay at {key} = {v:g}: {str(e)[:120]}")
    if progress:
        progress(1.0, "done")
    return BifurcationStudy(res, df, sims)
