"""``lspump simulate``, ``lspump trim`` and ``lspump linearize``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, List, Optional

import typer

from ..io import Outputs, check_output_dir, check_output_path
from .common import (
    AtolOpt,
    IntegratorOpt,
    JsonOpt,
    MaxStepsOpt,
    ParamsOpt,
    PlotFormatOpt,
    QuietOpt,
    RtolOpt,
    SetOpt,
    SystemOpt,
    cli_provenance,
    emit_json,
    figure_outputs,
    json_writer,
    load_params,
    make_solver,
    progress_bar,
    table_writer,
    user_errors,
)

__all__ = ["simulate_cmd", "trim_cmd", "linearize_cmd"]


def simulate_cmd(
    params: ParamsOpt = "thesis",
    set_: SetOpt = None,
    system: SystemOpt = None,
    t_end: Annotated[float, typer.Option("--t-end", help="end time [s]")] = 5.0,
    dt_save: Annotated[float, typer.Option("--dt", help="output step [s]; divides --t-end")] = 1e-3,
    integrator: IntegratorOpt = "auto",
    rtol: RtolOpt = None,
    atol: AtolOpt = None,
    max_steps: MaxStepsOpt = None,
    input_: Annotated[
        Optional[List[str]],
        typer.Option(
            "--input",
            help="NAME=SPEC time-varying input (A_o, omega_p; p_load in the test-bed "
            "mode): VALUE | step:T:V0:V1 | ramp:T0:T1:V0:V1 | schedule:T0=V0,T1=V1,... | "
            "sine:MEAN:AMPLITUDE:FREQ | FILE.csv[#COLUMN] (docs/cli.md)",
        ),
    ] = None,
    out: Annotated[
        Optional[Path], typer.Option("--out", help="write the trajectory (.parquet or .csv)")
    ] = None,
    plot: Annotated[
        Optional[Path],
        typer.Option(
            "--plot", help="write Figs. 16-20 into this folder (--plot-format: png, svg, pdf)"
        ),
    ] = None,
    plot_format: PlotFormatOpt = None,
    summary: Annotated[
        Optional[Path], typer.Option("--summary", help="write the JSON summary to FILE.json")
    ] = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """Simulate from rest (Ch. 4.1 initial state) and report per-signal metrics."""
    from ..plotting.common import parse_plot_formats
    from ..solve.simulation import check_time_grid, simulate
    from .input_specs import build_inputs, parse_input_specs

    with user_errors():
        formats = parse_plot_formats(plot_format)
        if plot is not None:
            check_output_dir(plot, "--plot")

        def in_plot_dir(path: Path) -> bool:  # the --plot folder may be created by this run
            return plot is not None and path.parent.resolve() == Path(plot).resolve()

        if out is not None:
            check_output_path(out, (".csv", ".parquet"), "--out", create=in_plot_dir(out))
        if summary is not None:
            check_output_path(summary, (".json",), "--summary", create=in_plot_dir(summary))
        check_time_grid(t_end, dt_save, what_t="--t-end", what_dt="--dt")
        specs = parse_input_specs(input_)
        ps = load_params(params, set_, system)
        inputs = build_inputs(ps.params, specs, dt=dt_save, t_end=t_end)
        solver = make_solver(integrator, rtol, atol, max_steps)
        with progress_bar(
            f"simulating {ps.name}", enabled=not (json_out or quiet), amount=t_end, unit="s"
        ) as cb:
            res = simulate(
                ps, t_end=t_end, dt_save=dt_save, solver=solver, progress=cb, inputs=inputs
            )
        doc = res.to_dict(series=False)  # a report: the trajectory is the --out table's
        doc["inputs"] = specs
        prov = cli_provenance(ps, res.solver)
        outputs = Outputs()
        if out is not None:
            outputs.add(out, table_writer(res.to_frame(), out, prov, result=res))
        if plot is not None:
            figure_outputs(outputs, res.plot(), plot, formats, prov)
        if summary is not None:
            outputs.add(summary, json_writer(doc, prov))
        outputs.commit()
        if json_out:
            emit_json(doc, prov)
            return
        typer.echo(res.summary())
        for p in outputs.paths:
            typer.echo(f"wrote {p}")


def trim_cmd(
    params: ParamsOpt = "thesis",
    set_: SetOpt = None,
    system: SystemOpt = None,
    json_out: JsonOpt = False,
):
    """Operating point (Newton, exact Jacobian), its branch, eigenvalues and stability."""
    from ..solve.operating_point import trim

    with user_errors():
        ps = load_params(params, set_, system)
        op = trim(ps)
        if json_out:
            emit_json(op.to_dict(), cli_provenance(ps))
            return
        typer.echo(f"{ps.name}:")
        typer.echo(op.summary())


def linearize_cmd(
    params: ParamsOpt = "thesis",
    set_: SetOpt = None,
    system: SystemOpt = None,
    compare: Annotated[
        bool, typer.Option("--compare-appendix-b", help="table of exact vs App. B printed partials")
    ] = False,
    json_out: JsonOpt = False,
):
    """A, B, C, D at the operating point from the exact Jacobian (Ch. 3.4, App. B)."""
    from ..solve.linearization import jacobian_comparison, linearize

    with user_errors():
        ps = load_params(params, set_, system)
        lin = linearize(ps)
        doc = lin.to_dict()
        table = jacobian_comparison(ps.params, lin.op) if compare else None
        if table is not None:
            doc["appendix_b_comparison"] = table.to_dict("records")
        if json_out:
            emit_json(doc, cli_provenance(ps))
            return
        typer.echo(f"{ps.name}: branch {lin.op.branch}, stable {lin.op.stable}")
        typer.echo(str(lin.to_statespace(scaled=False)))  # SI, as the JSON
        if table is not None:
            typer.echo(table.to_string())
