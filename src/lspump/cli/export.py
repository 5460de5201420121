"""``lspump export-fmu``: the model as an FMI model-exchange FMU (docs/fmu.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..io import check_output_path
from .common import JsonOpt, ParamsOpt, SetOpt, cli_provenance, emit_json, load_params, user_errors


def export_fmu_cmd(
    out: Annotated[Path, typer.Option("--out", help="the FMU file to write (.fmu)")],
    params: ParamsOpt = "thesis",
    set_: SetOpt = None,
    fmi_version: Annotated[
        str, typer.Option("--fmi-version", help="FMI standard: 2.0 | 3.0")
    ] = "2.0",
    start: Annotated[
        str,
        typer.Option(
            "--start", help="state start values: rest (Ch. 4.1) | equilibrium (the operating point)"
        ),
    ] = "rest",
    stop_time: Annotated[
        float, typer.Option("--stop-time", help="the FMU's default experiment stop time [s]")
    ] = 2.0,
    json_out: JsonOpt = False,
):
    """Build an FMI 2.0/3.0 model-exchange FMU (C code of the model, compiled here; no Python
    inside) for Simulink, Amesim, OpenModelica, Dymola, fmpy."""
    from ..export.fmu import FMI_VERSIONS, build_fmu

    with user_errors():
        check_output_path(out, (".fmu",), "--out")
        from ..errors import LspumpError

        if fmi_version not in FMI_VERSIONS:
            raise LspumpError(
                f"--fmi-version must be one of {', '.join(FMI_VERSIONS)}, got {fmi_version!r}"
            )
        if start not in ("rest", "equilibrium"):
            raise LspumpError(f"--start must be 'rest' or 'equilibrium', got {start!r}")
        if not (stop_time > 0 and stop_time < float("inf")):
            raise LspumpError(
                f"--stop-time must be a positive number of seconds, got {stop_time!r}"
            )
        ps = load_params(params, set_)
        res = build_fmu(ps, out, fmi_version=fmi_version, start=start, stop_time=stop_time)
        if json_out:
            emit_json(res.to_dict(), cli_provenance(ps))
            return
        typer.echo(res.summary())
        typer.echo(f"wrote {res.path}")
