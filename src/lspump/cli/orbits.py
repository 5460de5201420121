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
    QuietOpt,
    RtolOpt,
    SetOpt,
    emit_json,
    load_params,
    make_solver,
    progress_bar,
    user_errors,
)

SegmentsOpt = Annotated[int, typer.Option("--segments", help="shooting segments (1 = single)")]


def orbit_cmd(
    params: ParamsOpt = "thesis-scenario2",
    set_: SetOpt = None,
    segments: SegmentsOpt = 2,
    rtol: RtolOpt = None,
    atol: AtolOpt = None,
    out: Annotated[Optional[Path], typer.Option(
        "--out", help="write one period as a time series (.csv or .parquet)")] = None,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", help="write the orbit's figures (PNG) into this folder")] = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """The exact periodic orbit (multiple shooting) with its Floquet multipliers."""
    from ..orbits.shooting import ORBIT_SOLVER, find_orbit
    from ..plotting.common import figure_writer

    with user_errors():
        if out is not None:
            check_output_path(out, (".csv", ".parquet"), "--out")
        if plot is not None:
            check_output_dir(plot, "--plot")
        if not 1 <= segments <= 64:
            raise LspumpError(f"--segments must be in 1..64, got {segments}")
        ps = load_params(params, set_)
        solver = make_solver("auto", rtol, atol, default=ORBIT_SOLVER)
        with progress_bar(f"orbit of {ps.name}", enabled=not (json_out or quiet),
                          total=None) as cb:
            if cb:
                cb(description=f"orbit of {ps.name}: simulating to a settled cycle, shooting")
            orb = find_orbit(ps, solver=solver, segments=segments)
        outputs = Outputs()
        if out is not None:
            df = orb.to_frame()
            write = df.to_csv if out.suffix.lower() == ".csv" else df.to_parquet
            outputs.add(out, lambda tmp: write(tmp, index=False))
        if plot is not None:
            for name, fig in orb.plot().items():
                outputs.add(Path(plot) / f"orbit_{name}.png", figure_writer(fig, ".png"))
        outputs.commit()
        if json_out:
            emit_json(orb.to_dict())
            return
        typer.echo(orb.summary())
        for p in outputs.paths:
            typer.echo(f"wrote {p}")


def parse_span(spec: str) -> tuple[str, float, float]:
    """``KEY=START:STOP`` with optional units (``margin=18bar:26bar``)."""
    from ..model.parameters import check_key
    from ..units import parse_quantity

    if "=" not in spec:
        raise LspumpError(f"--vary {spec!r}: expected KEY=START:STOP")
    key, rng = spec.split("=", 1)
    key = key.strip()
    f = check_key(key)
    if f.metadata.get("check") != "number":
        raise LspumpError(f"--vary: {key} is not a numeric parameter")
    parts = rng.split(":")
    if len(parts) != 2:
        raise LspumpError(f"--vary {spec!r}: expected KEY=START:STOP")
    unit = f.metadata["unit"] or None
    a = parse_quantity(parts[0], unit, what=f"--vary {key}")
    b = parse_quantity(parts[1], unit, what=f"--vary {key}")
    if a == b:
        raise LspumpError(f"--vary {spec!r}: START equals STOP")
    return key, a, b


def continuation_cmd(
    vary: Annotated[str, typer.Option("--vary", help="KEY=START:STOP (units allowed)")],
    params: ParamsOpt = "thesis-scenario2",
    set_: SetOpt = None,
    no_cycles: Annotated[bool, typer.Option(
        "--no-cycles", help="equilibria and their bifurcations only")] = False,
    segments: SegmentsOpt = 4,
    max_cycle_points: Annotated[int, typer.Option(
        "--max-cycle-points", help="points per cycle branch")] = 60,
    rtol: RtolOpt = None,
    atol: AtolOpt = None,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", help="bifurcation diagram (.png, .svg or .pdf)")] = None,
    out: Annotated[Optional[Path], typer.Option(
        "--out", help="write the points (.parquet or .csv)")] = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """Continuation of equilibria and cycles in one parameter, bifurcations, bistable ranges."""
    from ..orbits.continuation import continuation
    from ..orbits.shooting import ORBIT_SOLVER
    from ..plotting.common import FIGURE_FORMATS, figure_writer

    with user_errors():
        key, a, b = parse_span(vary)
        if plot is not None:
            check_output_path(plot, FIGURE_FORMATS, "--plot")
        if out is not None:
            check_output_path(out, (".csv", ".parquet"), "--out")
        if not 2 <= segments <= 16:
            raise LspumpError(f"--segments must be in 2..16 for continuation, got {segments}")
        if not 1 <= max_cycle_points <= 2000:
            raise LspumpError(f"--max-cycle-points must be in 1..2000, got {max_cycle_points}")
        ps = load_params(params, set_)
        solver = make_solver("auto", rtol, atol, default=ORBIT_SOLVER)
        with progress_bar(f"continuation in {key}", enabled=not (json_out or quiet)) as cb:
            res = continuation(ps, key, a, b, cycles=not no_cycles, solver=solver,
                               segments=segments, max_cycle_points=max_cycle_points,
                               progress=(lambda f, what: cb(f, description=f"continuation: "
                                                            f"{what}")) if cb else None)
        outputs = Outputs()
        if plot is not None:
            outputs.add(plot, figure_writer(res.plot(), plot.suffix))
        if out is not None:
            df = res.to_frame()
            write = df.to_csv if out.suffix.lower() == ".csv" else df.to_parquet
            outputs.add(out, lambda tmp: write(tmp, index=False))
        outputs.commit()
        if json_out:
            emit_json(res.to_dict())
            return
        typer.echo(res.summary())
        for p in outputs.paths:
            typer.echo(f"wrote {p}")

