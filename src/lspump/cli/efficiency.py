"""``lspump efficiency``: dynamic efficiency of the pump over a work cycle (lspump extension,
Ch. 8 item 6)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import LspumpError
from ..io import Outputs, check_output_dir, check_output_path
from .common import (
    AtolOpt,
    IntegratorOpt,
    JsonOpt,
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

__all__ = ["efficiency_cmd"]


def efficiency_cmd(
    cycle: Annotated[
        Path,
        typer.Option(
            "--cycle",
            help="work cycle (.toml: schedules of load pressure, flow or FCV area, speed; "
            "examples/cycles/)",
        ),
    ],
    params: Annotated[
        Optional[str],
        typer.Option(
            "--params",
            help="parameter set name or .toml file (default: the cycle's [cycle] params)",
        ),
    ] = None,
    set_: SetOpt = None,
    system: SystemOpt = None,
    integrator: IntegratorOpt = "auto",
    rtol: RtolOpt = None,
    atol: AtolOpt = None,
    out: Annotated[
        Optional[Path], typer.Option("--out", help="write the power time series (.csv or .parquet)")
    ] = None,
    plot: Annotated[
        Optional[Path],
        typer.Option(
            "--plot",
            help="write the power, loss and energy figures into this folder "
            "(--plot-format: png, svg, pdf)",
        ),
    ] = None,
    plot_format: PlotFormatOpt = None,
    summary: Annotated[
        Optional[Path], typer.Option("--summary", help="write the JSON document to FILE.json")
    ] = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """Simulate a work cycle and account for its energy: shaft input, output to the load,
    each loss, stored energy, overall and volumetric efficiency, balance error."""
    from ..efficiency.cycle import load_cycle
    from ..efficiency.run import CYCLE_SOLVER, cycle_efficiency
    from ..plotting.common import parse_plot_formats

    with user_errors():
        formats = parse_plot_formats(plot_format)
        if out is not None:
            check_output_path(out, (".csv", ".parquet"), "--out")
        if summary is not None:
            check_output_path(summary, (".json",), "--summary")
        if plot is not None:
            check_output_dir(plot, "--plot")
        wc = load_cycle(cycle)
        name = params or wc.params
        if not name and system is None:
            raise LspumpError(
                f"{cycle}: the cycle names no parameter set ([cycle] params); give --params NAME"
            )
        ps = load_params(name, set_, system)
        solver = make_solver(integrator, rtol, atol, default=CYCLE_SOLVER)
        with progress_bar(f"cycle {wc.name} on {ps.name}", enabled=not (json_out or quiet)) as cb:
            prog = None if cb is None else (lambda f, t: cb(0.9 * f))
            res = cycle_efficiency(ps, wc, solver=solver, progress=prog)
            doc = res.to_dict(series=False)  # a report: the series are the --out table's
            figs = res.plot() if plot is not None else {}
            if cb:
                cb(1.0)
        prov = cli_provenance(
            ps, res.solver, {"source": str(cycle), "kind": "work cycle", "note": wc.name}
        )
        outputs = Outputs()
        if out is not None:
            outputs.add(out, table_writer(res.to_frame(), out, prov, result=res))
        if summary is not None:
            outputs.add(summary, json_writer(doc, prov))
        if plot is not None:
            figure_outputs(outputs, figs, plot, formats, prov, prefix="efficiency_")
        outputs.commit()
        if json_out:
            emit_json(doc, prov)
            return
        typer.echo(res.summary())
        for p in outputs.paths:
            typer.echo(f"wrote {p}")
