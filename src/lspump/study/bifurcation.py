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

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import LspumpError, NoEquilibriumError, SolverError
from ..model import equations as model
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..orbits.continuation import ContinuationResult, continuation
from ..orbits.system import pump_family
from ..results import Result
from ..solve.operating_point import trim
from ..solve.simulation import simulate
from ..solve.solver import Solver
from ..stability.describing import analyze, saturation_for
from ..stability.loop import loop_transfer
from .scoreboard import df_mode

__all__ = ["BifurcationStudy", "bifurcation_study", "df_points", "simulation_point"]

_SIM = Solver(rtol=1e-7, atol=1e-7)


def df_points(p: Parameters) -> list[dict]:
    """Every stable DF intersection of both cases at ``p``: ``case, frequency_hz, amplitude``
    (of the saturated state, SI), ``x6_amplitude`` [m], ``x6_min``, ``x6_max`` [m]."""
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
                {
                    "case": case,
                    "frequency_hz": i.frequency_hz,
                    "amplitude": i.amplitude,
                    "x6_amplitude": a6,
                    "x6_min": op.state[i6] - a6,
                    "x6_max": op.state[i6] + a6,
                }
            )
    return out


def simulation_point(p: Parameters, t_end: float = 8.0) -> dict:
    """The brute-force answer at ``p``: simulate ``t_end`` s from the equilibrium perturbed along
    its least stable mode; x6 min, max and the dominant frequency over the last quarter."""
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
    return {
        "x6_min": m["min"],
        "x6_max": m["max"],
        "peak_to_peak": m["peak_to_peak"],
        "frequency_hz": None if settled else m["dominant_frequency_hz"],
        "t_end": t_end,
        "state": state,
    }


@dataclass
class BifurcationStudy(Result):
    """A :class:`~lspump.orbits.continuation.ContinuationResult` with DF predictions and long
    simulations at sampled parameter values."""

    continuation: ContinuationResult
    df: list[dict] = field(default_factory=list)
    simulations: list[dict] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {
            **self.continuation.to_dict(),
            "df_predictions": self.df,
            "simulations": self.simulations,
        }

    def summary(self) -> str:
        lines = [self.continuation.summary()]
        key = self.continuation.key
        for s in self.simulations:
            f = s["frequency_hz"]
            lines.append(
                f"  simulation at {key} = {s['value']:.5g}: x6 {s['x6_min']:.4g} .. "
                f"{s['x6_max']:.4g} m, "
                + ("settles" if f is None else f"{f:.4g} Hz")
                + (" (still in transient)" if s.get("state") == "transient" else "")
            )
        for d in self.df:
            lines.append(
                f"  DF {d['case']} at {key} = {d['value']:.5g}: {d['frequency_hz']:.4g} "
                f"Hz, x6 ± {d['x6_amplitude']:.3g} m"
            )
        return "\n".join(lines)

    def to_frame(self):
        import pandas as pd

        rows = [{"kind": "simulation", **s} for s in self.simulations]
        rows += [{"kind": f"DF {d['case']}", **d} for d in self.df]
        return pd.concat([self.continuation.to_frame(), pd.DataFrame(rows)], ignore_index=True)

    def plot(self, state: str = "x6"):
        from ..plotting.orbits import plot_bifurcation_diagram

        if state != "x6":  # the overlays are x6 swings
            return plot_bifurcation_diagram(self.continuation, state=state)
        overlays = {}
        # the DF's x6 swing often leaves the physical range (0 .. y_max) by orders of
        # magnitude: those points are drawn clipped to the axis the model can reach
        c = self.continuation
        ys = (
            [e["state"][state] for e in c.equilibria]
            + [c_[k][state] for c_ in c.cycles for k in ("min", "max")]
            + [s[f"x6_{k}"] for s in self.simulations for k in ("min", "max")]
        )
        lo, hi = (min(ys), max(ys)) if ys else (-np.inf, np.inf)
        pad = 0.15 * (hi - lo) if np.isfinite(hi - lo) and hi > lo else 0.0
        lo, hi = lo - pad, hi + pad
        for case in ("actuator", "spool"):
            pts = [d for d in self.df if d["case"] == case]
            if pts:
                v = [d["value"] for d in pts for _ in (0, 1)]
                y = [min(max(d[k], lo), hi) for d in pts for k in ("x6_min", "x6_max")]
                f = [d["frequency_hz"] for d in pts for _ in (0, 1)]
                n_out = sum(1 for d in pts for k in ("x6_min", "x6_max") if not lo <= d[k] <= hi)
                label = f"DF {case} case (stable intersection)"
                if n_out:
                    label += f", {n_out} clipped to the axis"
                overlays[label] = (v, y, f)
        for which, label in (
            ("final", "simulation ({t:g} s, last quarter)"),
            ("transient", "simulation still in transient ({t:g} s)"),
        ):
            sims = [
                s
                for s in self.simulations
                if (s.get("state") == "transient") == (which == "transient")
            ]
            if sims:
                v = [s["value"] for s in sims for _ in (0, 1)]
                y = [s[k] for s in sims for k in ("x6_min", "x6_max")]
                f = [
                    np.nan if s["frequency_hz"] is None else s["frequency_hz"]
                    for s in sims
                    for _ in (0, 1)
                ]
                overlays[label.format(t=sims[0]["t_end"])] = (v, y, f)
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
    ``continuation_options`` go to :func:`~lspump.orbits.continuation`."""
    if not (isinstance(n_overlay, int) and 0 <= n_overlay <= 200):
        raise LspumpError(
            f"bifurcation_study: n_overlay must be a whole number in 0..200, got {n_overlay!r}"
        )
    if not (isinstance(t_sim, (int, float)) and math.isfinite(t_sim) and 0.1 <= t_sim <= 100):
        raise LspumpError(f"bifurcation_study: t_sim must be in 0.1..100 s, got {t_sim!r}")
    p, _ = as_params(params, "bifurcation_study: params")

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
            df += [{"value": float(v), **d} for d in df_points(pv)]
            sims.append({"value": float(v), **simulation_point(pv, t_sim)})
        except (NoEquilibriumError, SolverError) as e:
            res.notes.append(f"no overlay at {key} = {v:g}: {str(e)[:120]}")
    if progress:
        progress(1.0, "done")
    return BifurcationStudy(res, df, sims)
