"""``lspump orbit`` and ``lspump continuation``: exact periodic orbits and bifurcations."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import LspumpError
from ..io import Outputs, check_output_dir, check_output_path
from .common import (
    AtolOpt,
    JsonOpt,
    ParamsOpt,
    PlotFormatOpt,
    QuietOpt,
    RtolOpt,
    SetOpt,
    check_figure_file,
    cli_provenance,
    emit_json,
    figure_file,
    figure_outputs,
    load_params,
    make_solver,
    parse_span,
    progress_bar,
    table_writer,
    user_errors,
)

SegmentsOpt = Annotated[int, typer.Option("--segments", help="shooting segments (1 = single)")]


def orbit_cmd(
    params: ParamsOpt = "thesis-scenario2",
    set_: SetOpt = None,
    segments: SegmentsOpt = 2,
    rtol: RtolOpt = None,
    atol: AtolOpt = None,
    out: Annotated[
        Optional[Path],
        typer.Option("--out", help="write one period as a time series (.csv or .parquet)"),
    ] = None,
    plot: Annotated[
        Optional[Path],
        typer.Option(
            "--plot",
            help="write the orbit's figures into this folder (--plot-format: png, svg, pdf)",
        ),
    ] = None,
    plot_format: PlotFormatOpt = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """The exact periodic orbit (multiple shooting) with its Floquet multipliers."""
    from ..orbits.shooting import ORBIT_SOLVER, find_orbit
    from ..plotting.common import parse_plot_formats

    with user_errors():
        formats = parse_plot_formats(plot_format)
        if out is not None:
            check_output_path(out, (".csv", ".parquet"), "--out")
        if plot is not None:
            check_output_dir(plot, "--plot")
        if not 1 <= segments <= 64:
            raise LspumpError(f"--segments must be in 1..64, got {segments}")
        ps = load_params(params, set_)
        solver = make_solver("auto", rtol, atol, default=ORBIT_SOLVER)
        with progress_bar(f"orbit of {ps.name}", enabled=not (json_out or quiet), total=None) as cb:
            if cb:
                cb(description=f"orbit of {ps.name}: simulating to a settled cycle, shooting")
            orb = find_orbit(ps, solver=solver, segments=segments)
        prov = cli_provenance(ps, solver)
        outputs = Outputs()
        if out is not None:
            df = orb.to_frame()
            outputs.add(out, table_writer(df, out, prov))
        if plot is not None:
            figure_outputs(outputs, orb.plot(), plot, formats, prov, prefix="orbit_")
        outputs.commit()
        if json_out:
            emit_json(orb.to_dict(), prov)
            return
        typer.echo(orb.summary())
        for p in outputs.paths:
            typer.echo(f"wrote {p}")


def continuation_cmd(
    vary: Annotated[str, typer.Option("--vary", help="KEY=START:STOP (units allowed)")],
    params: ParamsOpt = "thesis-scenario2",
    set_: SetOpt = None,
    no_cycles: Annotated[
        bool, typer.Option("--no-cycles", help="equilibria and their bifurcations only")
    ] = False,
    segments: SegmentsOpt = 4,
    max_cycle_points: Annotated[
        int, typer.Option("--max-cycle-points", help="points per cycle branch")
    ] = 60,
    rtol: RtolOpt = None,
    atol: AtolOpt = None,
    plot: Annotated[
        Optional[Path], typer.Option("--plot", help="bifurcation diagram (.png, .svg or .pdf)")
    ] = None,
    out: Annotated[
        Optional[Path], typer.Option("--out", help="write the points (.parquet or .csv)")
    ] = None,
    overlay: Annotated[
        int,
        typer.Option(
            "--overlay",
            help="DF predictions and long simulations at N values across the range "
            "(on the diagram and in the JSON)",
        ),
    ] = 0,
    t_sim: Annotated[
        float, typer.Option("--t-sim", help="length of each overlay simulation [s]")
    ] = 8.0,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """Continuation of equilibria and cycles in one parameter, bifurcations, bistable ranges."""
    from ..orbits.continuation import continuation
    from ..orbits.shooting import ORBIT_SOLVER
    from ..study.bifurcation import bifurcation_study

    with user_errors():
        key, a, b = parse_span(vary)
        check_figure_file(plot)
        if out is not None:
            check_output_path(out, (".csv", ".parquet"), "--out")
        if not 2 <= segments <= 16:
            raise LspumpError(f"--segments must be in 2..16 for continuation, got {segments}")
        if not 1 <= max_cycle_points <= 2000:
            raise LspumpError(f"--max-cycle-points must be in 1..2000, got {max_cycle_points}")
        if not 0 <= overlay <= 200:
            raise LspumpError(f"--overlay must be in 0..200, got {overlay}")
        if not 0.1 <= t_sim <= 100:
            raise LspumpError(f"--t-sim must be in 0.1..100 s, got {t_sim:g}")
        ps = load_params(params, set_)
        solver = make_solver("auto", rtol, atol, default=ORBIT_SOLVER)
        with progress_bar(f"continuation in {key}", enabled=not (json_out or quiet)) as cb:
            prog = (lambda f, what: cb(f, description=f"continuation: {what}")) if cb else None
            opts = dict(
                cycles=not no_cycles,
                solver=solver,
                segments=segments,
                max_cycle_points=max_cycle_points,
                progress=prog,
            )
            res = (
                bifurcation_study(ps, key, a, b, n_overlay=overlay, t_sim=t_sim, **opts)
                if overlay
                else continuation(ps, key, a, b, **opts)
            )
        prov = cli_provenance(ps, solver)
        outputs = Outputs()
        figure_file(outputs, plot, res.plot, prov)
        if out is not None:
            df = res.to_frame()
            outputs.add(out, table_writer(df, out, prov))
        outputs.commit()
        if json_out:
            emit_json(res.to_dict(), prov)
            return
        typer.echo(res.summary())
        for p in outputs.paths:
            typer.echo(f"wrote {p}")


def scoreboard_cmd(
    random: Annotated[
        int,
        typer.Option(
            "--random", help="random designs around `thesis` besides the named sets and ranges"
        ),
    ] = 80,
    seed: Annotated[int, typer.Option("--seed", help="seed of the random designs")] = 1,
    workers: Annotated[
        Optional[int], typer.Option("--workers", help="local processes (default: one per core)")
    ] = None,
    out: Annotated[
        Optional[Path], typer.Option("--out", help="one row per design (.csv or .parquet)")
    ] = None,
    plot: Annotated[
        Optional[Path],
        typer.Option("--plot", help="DF frequency against the exact orbit's (.png, .svg or .pdf)"),
    ] = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """The describing function scored against exact periodic orbits over many designs."""
    from ..study.scoreboard import default_designs, scoreboard

    with user_errors():
        if out is not None:
            check_output_path(out, (".csv", ".parquet"), "--out")
        check_figure_file(plot)
        if not 0 <= random <= 100_000:
            raise LspumpError(f"--random must be in 0..100000, got {random}")
        if workers is not None and not 1 <= workers <= 256:
            raise LspumpError(f"--workers must be in 1..256, got {workers}")
        designs = default_designs(n_random=random, seed=seed)
        with progress_bar(
            f"scoreboard of {len(designs)} designs",
            enabled=not (json_out or quiet),
            amount=len(designs),
            unit="designs",
        ) as cb:
            sb = scoreboard(designs, workers=workers, progress=(lambda f: cb(f)) if cb else None)
        prov = cli_provenance()
        outputs = Outputs()
        if out is not None:
            df = sb.to_frame()
            outputs.add(out, table_writer(df, out, prov))
        figure_file(outputs, plot, sb.plot, prov)
        outputs.commit()
        if json_out:
            emit_json(sb.to_dict(), prov)
            return
        typer.echo(sb.summary())
        for p in outputs.paths:
            typer.echo(f"wrote {p}")
