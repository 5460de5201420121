"""``lspump simulate``, ``lspump trim`` and ``lspump linearize``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..io import Outputs, check_output_dir, check_output_path, json_text, text_writer
from .common import (
    AtolOpt,
    IntegratorOpt,
    JsonOpt,
    MaxStepsOpt,
    ParamsOpt,
    QuietOpt,
    RtolOpt,
    SetOpt,
    emit_json,
    load_params,
    make_solver,
    progress_bar,
    user_errors,
)


def simulate_cmd(
    params: ParamsOpt = "thesis",
    set_: SetOpt = None,
    t_end: Annotated[float, typer.Option("--t-end", help="end time [s]")] = 5.0,
    dt_save: Annotated[float, typer.Option("--dt", help="output step [s]; divides --t-end")] = 1e-3,
    integrator: IntegratorOpt = "auto",
    rtol: RtolOpt = None,
    atol: AtolOpt = None,
    max_steps: MaxStepsOpt = None,
    out: Annotated[Optional[Path], typer.Option(
        "--out", help="write the trajectory (.parquet or .csv)")] = None,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", help="write Figs. 16-20 as PNG into this folder")] = None,
    summary: Annotated[Optional[Path], typer.Option(
        "--summary", help="write the JSON summary to FILE.json")] = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """Simulate from rest (Ch. 4.1 initial state) and report per-signal metrics."""
    from ..solve.simulation import check_time_grid, simulate

    with user_errors():
        if plot is not None:
            check_output_dir(plot, "--plot")

        def in_plot_dir(path: Path) -> bool:  # the --plot folder may be created by this run
            return plot is not None and path.parent.resolve() == Path(plot).resolve()

        if out is not None:
            check_output_path(out, (".csv", ".parquet"), "--out", create=in_plot_dir(out))
        if summary is not None:
            check_output_path(summary, (".json",), "--summary", create=in_plot_dir(summary))
        check_time_grid(t_end, dt_save, what_t="--t-end", what_dt="--dt")
        ps = load_params(params, set_)
        solver = make_solver(integrator, rtol, atol, max_steps)
        with progress_bar(f"simulating {ps.name}", enabled=not (json_out or quiet)) as cb:
            res = simulate(ps, t_end=t_end, dt_save=dt_save, solver=solver, progress=cb)
        doc = res.to_dict()
        outputs = Outputs()
        if out is not None:
            outputs.add(out, res.writer(out))
        if plot is not None:
            from ..plotting.common import figure_writer

            for name, fig in res.plot().items():
                outputs.add(Path(plot) / f"{name}.png", figure_writer(fig, ".png"))
        if summary is not None:
            text = json_text(doc)
            outputs.add(summary, text_writer(text))
        outputs.commit()
        if json_out:
            emit_json(doc)
            return
        typer.echo(res.summary())
        for p in outputs.paths:
            typer.echo(f"wrote {p}")


def trim_cmd(params: ParamsOpt = "thesis", set_: SetOpt = None, json_out: JsonOpt = False):
    """Operating point (Newton, exact Jacobian), its branch, eigenvalues and stability."""
    from ..solve.operating_point import trim

    with user_errors():
        ps = load_params(params, set_)
        op = trim(ps)
        if json_out:
            emit_json(op.to_dict())
            return
        typer.echo(f"{ps.name}:")
        typer.echo(op.summary())


def linearize_cmd(
    params: ParamsOpt = "thesis",
    set_: SetOpt = None,
    compare: Annotated[bool, typer.Option(
        "--compare-appendix-b", help="table of exact vs App. B printed partials")] = False,
    json_out: JsonOpt = False,
):
    """A, B, C, D at the operating point from the exact Jacobian (Ch. 3.4, App. B)."""
    from ..solve.linearization import jacobian_comparison, linearize

    with user_errors():
        ps = load_params(params, set_)
        lin = linearize(ps)
        doc = lin.to_dict()
        table = jacobian_comparison(ps.params, lin.op) if compare else None
        if table is not None:
            doc["appendix_b_comparison"] = table.to_dict("records")
        if json_out:
            emit_json(doc)
            return
        typer.echo(f"{ps.name}: branch {lin.op.branch}, stable {lin.op.stable}")
        typer.echo(str(lin.to_statespace()))
        if table is not None:
            typer.echo(table.to_string())
