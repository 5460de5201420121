"""Dynamic efficiency over a work cycle: simulate the cycle, account for its energy
(lspump extension, Ch. 8 item 6)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, cast

from ..errors import LspumpError, LspumpTypeError, NoEquilibriumError
from ..model import equations as model
from ..model.sets import as_params
from ..solve.operating_point import trim
from ..solve.simulation import simulate
from ..solve.solver import Solver, as_solver
from .accounting import EnergyAccount, build_account
from .cycle import WorkCycle, load_cycle

__all__ = ["CycleEfficiency", "cycle_efficiency", "CYCLE_SOLVER"]

#: Default integrator settings of a cycle: the default integrator (native CVODES where a C
#: compiler exists) at rtol = atol = 1e-8 on the scaled states; with the 0.1 ms output step the
#: example cycles' balances close to 3e-10 and 3e-8 of the input energy.
CYCLE_SOLVER = Solver(rtol=1e-8, atol=1e-8)


@dataclass
class CycleEfficiency(EnergyAccount):
    """:class:`~lspump.efficiency.accounting.EnergyAccount` of a work cycle, with the cycle
    (:class:`~lspump.efficiency.cycle.WorkCycle`), its start and the simulated trajectory
    (``sim``, a :class:`~lspump.solve.simulation.SimulationResult`)."""

    cycle: WorkCycle | None = None
    sim: Any = field(default=None, repr=False)
    start_note: str = ""

    def _report(self) -> dict[str, Any]:
        d = super()._report()
        if self.cycle is not None:
            d["cycle"] = {
                "name": self.cycle.name,
                "title": self.cycle.title,
                "file": self.cycle.path,
                "source": self.cycle.source,
                "start": self.cycle.start,
                "start_note": self.start_note,
                "dt_s": self.cycle.dt,
            }
        return d


def cycle_efficiency(
    params,
    cycle: WorkCycle | str,
    *,
    solver: Solver | None = None,
    progress=None,
    refine: bool = True,
) -> CycleEfficiency:
    """Simulate a work cycle and account for its energy.

    Parameters
    ----------
    params : Parameters or ParameterSet or str
        The parameter set (a name loads it; default for ``None``: the cycle's ``params``).
    cycle : WorkCycle or path
        The cycle (:func:`~lspump.efficiency.cycle.load_cycle` reads a path).
    solver : Solver, optional
        Integrator; default :data:`CYCLE_SOLVER`.
    progress : callable, optional
        ``progress(fraction, t)`` during the simulation.
    refine : bool
        Re-integrate the steps that carry the balance residual (end-stop impacts) on a finer
        grid (:func:`~lspump.efficiency.accounting.account`).

    Notes
    -----
    The run starts at the cycle's ``start``: ``"trim"`` (the operating point at the inputs of
    t = 0, :func:`lspump.trim`) or ``"rest"`` (Ch. 4.1). Output is sampled every ``cycle.dt``.
    """
    if isinstance(cycle, (str, bytes)) or hasattr(cycle, "__fspath__"):
        cycle = load_cycle(cycle)
    if not isinstance(cycle, WorkCycle):
        raise LspumpTypeError(
            f"cycle_efficiency: cycle must be a WorkCycle or a .toml path, "
            f"got {type(cycle).__name__}"
        )
    if params is None:
        if not cycle.params:
            raise LspumpError(
                f"{cycle.path or cycle.name}: the cycle names no parameter set "
                "([cycle] params); give one"
            )
        params = cycle.params
    if isinstance(params, str):
        from ..model.sets import load_set

        params = load_set(params)
    p, set_name = as_params(params, "cycle_efficiency: params")
    solver = as_solver(solver, CYCLE_SOLVER)
    inputs = cycle.inputs(p)
    where = cycle.path or f"cycle {cycle.name!r}"
    if "p_load" in p.system.used_inputs and "p_load" not in cycle.schedules:  # set/mode mismatch
        import warnings

        from ..errors import LspumpWarning

        warnings.warn(
            f"{where}: a test-bed set (load_model = 'testbed') with no [inputs.p_load] "
            f"schedule: the load pressure stays at {float(inputs.at(0.0)[2]) / 1e6:.4g} MPa and no "
            "load takes the flow's power (useful output 0 J); the cycle is written for "
            f"{cycle.params or 'a motor-load set'!s}",
            LspumpWarning,
            stacklevel=2,
        )
    if cycle.start == "trim":
        try:
            op = trim(p, inputs.at(0.0))
        except NoEquilibriumError as e:
            raise LspumpError(
                f"{where}: no operating point at the inputs of t = 0 to start "
                f"from ({e}); set [cycle] start = 'rest'"
            ) from None
        x0 = op.state
        note = (
            f"operating point at t = 0 ({op.branch} branch, "
            f"{'stable' if op.stable else 'unstable'})"
        )
    else:
        x0 = model.initial_state(p)
        note = "rest (Ch. 4.1: all zero, x4 = x_null)"
    sim = simulate(
        p,
        t_end=cycle.duration,
        x0=x0,
        inputs=inputs,
        dt_save=cycle.dt,
        solver=solver,
        progress=progress,
        parameter_set=set_name,
    )
    acc = build_account(
        sim,
        phases=[(ph.name, ph.t0, ph.t1) for ph in cycle.phases],
        title=cycle.title or cycle.name,
        refine=refine,
        cls=CycleEfficiency,
        cycle=cycle,
        sim=sim,
        start_note=note,
    )
    return cast(CycleEfficiency, acc)  # an instance of cls
