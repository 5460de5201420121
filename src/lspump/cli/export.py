"""``lspump export-fmu``: the model as an FMI model-exchange FMU (docs/fmu.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..io import check_output_path
from .common import (
    JsonOpt,
    ParamsOpt,
    SetOpt,
    SystemOpt,
    cli_provenance,
    emit_json,
    load_params,
    user_errors,
)

__all__ = ["export_fmu_cmd"]


def export_fmu_cmd(
    out: Annotated[Path, typer.Option("--out", help="the FMU file to write (.fmu)")],
    params: ParamsOpt = "thesis",
    set_: SetOpt = None,
    system: SystemOpt = None,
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
        from .._check import choice, positive

        choice(fmi_version, "--fmi-version", FMI_VERSIONS)
        choice(start, "--start", ("rest", "equilibrium"))
        positive(stop_time, "--stop-time", unit="s")
        ps = load_params(params, set_, system)
        res = build_fmu(ps, out, fmi_version=fmi_version, start=start, stop_time=stop_time)
        if json_out:
            emit_json(res.to_dict(), cli_provenance(ps))
            return
        typer.echo(res.summary())
        typer.echo(f"wrote {res.path}")
