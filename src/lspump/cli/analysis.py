"""``lspump df``, ``lspump study`` and ``lspump sweep``: the stability analysis."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from .._check import choice
from ..io import Outputs, check_output_path, text_writer
from .common import (
    AtolOpt,
    IntegratorOpt,
    JsonOpt,
    ParamsOpt,
    QuietOpt,
    RtolOpt,
    SetOpt,
    SystemOpt,
    cli_provenance,
    emit_json,
    load_params,
    make_solver,
    progress_bar,
    user_errors,
)

__all__ = ["df_cmd", "study_cmd"]

JacobianOpt = Annotated[
    str,
    typer.Option("--jacobian", help="exact | appendix-b (the printed partials, for comparison)"),
]


def df_cmd(
    params: ParamsOpt = "thesis",
    set_: SetOpt = None,
    system: SystemOpt = None,
    case: Annotated[str, typer.Option("--case", help="actuator | spool")] = "actuator",
    routing: Annotated[str, typer.Option("--routing", help="thesis | column")] = "thesis",
    form: Annotated[str, typer.Option("--form", help="biased | symmetric (Eq. 29)")] = "biased",
    jacobian: JacobianOpt = "exact",
    json_out: JsonOpt = False,
):
    """Describing-function analysis: G(s), intersections with 1/N(A), verdicts."""
    from ..solve.linearization import appendix_b_jacobian
    from ..solve.operating_point import trim
    from ..stability.describing import analyze, saturation_for
    from ..stability.loop import loop_transfer

    with user_errors():
        choice(jacobian, "--jacobian", ("exact", "appendix-b"))
        choice(form, "--form", ("biased", "symmetric"))
        ps = load_params(params, set_, system)
        op = trim(ps)
        A = appendix_b_jacobian(ps.params, op) if jacobian == "appendix-b" else None
        G = loop_transfer(op, case, routing=routing, A=A)
        res = analyze(G, saturation_for(G, form=form))
        if json_out:
            emit_json(
                {"parameter_set": ps.name, "jacobian": jacobian, **res.to_dict()},
                cli_provenance(ps),
            )
            return
        typer.echo(f"{ps.name}: operating point branch {op.branch}")
        typer.echo(res.summary())


def study_cmd(
    scenario: Annotated[str, typer.Argument(help="scenario1 | scenario2 | scenario3 (or a set)")],
    set_: SetOpt = None,
    report: Annotated[Optional[Path], typer.Option("--report", help="write FILE.html")] = None,
    t_end: Annotated[float, typer.Option("--t-end", help="NL simulation from rest [s]")] = 6.0,
    jacobian: JacobianOpt = "exact",
    integrator: IntegratorOpt = "auto",
    rtol: RtolOpt = None,
    atol: AtolOpt = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """The Ch. 6 chain for both saturation cases, with verification and a report."""
    from ..model.sets import parse_assignments
    from ..report.study import render
    from ..study.scenarios import run_study

    with user_errors():
        if report is not None:
            check_output_path(report, (".html", ".htm"), "--report")
        solver = make_solver(integrator, rtol, atol)
        overrides = parse_assignments(set_)
        with progress_bar(f"study {scenario}", enabled=not (json_out or quiet)) as cb:
            st = run_study(
                scenario,
                overrides=overrides,
                t_end=t_end,
                jacobian=jacobian,
                solver=solver,
                progress=(lambda f, what: cb(f, description=what)) if cb else None,
            )
        prov = cli_provenance(st.param_set, st.simulation.solver)
        outputs = Outputs()
        if report is not None:
            text = render(st, prov)
            outputs.add(report, text_writer(text))
        outputs.commit()
        if json_out:
            emit_json(st.to_dict(), prov)
            return
        typer.echo(st.summary())
        if report is not None:
            typer.echo(f"wrote {report}")
