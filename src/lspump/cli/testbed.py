"""``lspump validate`` and ``lspump calibrate``: the test bed of Ch. 4.1."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, List, Optional

import typer

from .._check import integer
from ..errors import LspumpError
from ..io import Outputs, check_output_path, text_writer
from ..units import from_si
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

__all__ = ["validate_cmd", "calibrate_cmd"]


def validate_cmd(
    data: Annotated[
        Path,
        typer.Argument(
            help="CSV or Parquet run (time, load_pressure, discharge_pressure [, flow])"
        ),
    ],
    params: ParamsOpt = "table2",
    set_: SetOpt = None,
    system: SystemOpt = None,
    speed: Annotated[Optional[str], typer.Option("--speed", help="pump speed, e.g. 500rpm")] = None,
    fcv_area: Annotated[
        Optional[str], typer.Option("--fcv-area", help="FCV area, e.g. 6.5mm^2 (bare number: m^2)")
    ] = None,
    report: Annotated[Optional[Path], typer.Option("--report", help="write FILE.html")] = None,
    integrator: IntegratorOpt = "auto",
    rtol: RtolOpt = None,
    atol: AtolOpt = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """Validate the test-bed model against a run (Ch. 4.1: RMSE per 2 s set, Table 3)."""
    from ..report.validation import render_validation
    from ..testbed.data import load_test_data
    from ..testbed.metrics import validate
    from ..testbed.simulation import TESTBED_SOLVER

    with user_errors():
        if report is not None:
            check_output_path(report, (".html", ".htm"), "--report")
        ps = load_params(params, set_, system)
        solver = make_solver(integrator, rtol, atol, default=TESTBED_SOLVER)
        d = load_test_data(data, speed=speed, fcv_area=fcv_area)
        with progress_bar(
            f"simulating {d.source}",
            enabled=not (json_out or quiet),
            amount=d.duration,
            unit="s of data",
        ) as cb:
            res = validate(ps, d, solver=solver, progress=(lambda f: cb(f)) if cb else None)
        prov = cli_provenance(ps, res.sim.info, d)
        outputs = Outputs()
        if report is not None:
            text = render_validation(res, provenance=prov)
            outputs.add(report, text_writer(text))
        outputs.commit()
        if json_out:
            emit_json(res.to_dict(series=False), prov)
            return
        typer.echo(res.summary())
        if report is not None:
            typer.echo(f"report: {report}")


def calibrate_cmd(
    data: Annotated[List[Path], typer.Argument(help="one or more runs (CSV/Parquet)")],
    fit: Annotated[
        str, typer.Option("--fit", help="comma-separated parameter keys, e.g. beta,ls_droop")
    ],
    params: ParamsOpt = "table2",
    set_: SetOpt = None,
    system: SystemOpt = None,
    out: Annotated[
        Optional[Path], typer.Option("--out", help="write the calibrated set (.toml)")
    ] = None,
    max_nfev: Annotated[
        int, typer.Option("--max-evals", help="optimizer evaluation budget (>= 1)")
    ] = 30,
    integrator: IntegratorOpt = "auto",
    rtol: RtolOpt = None,
    atol: AtolOpt = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """Least-squares calibration of parameters against runs, with 95 % intervals."""
    from ..testbed.calibration import CALIBRATION_SOLVER, calibrate
    from ..testbed.data import load_test_data

    with user_errors():
        if out is not None:
            check_output_path(out, (".toml",), "--out")
        integer(max_nfev, "--max-evals", lo=1)
        keys = [k.strip() for k in fit.split(",") if k.strip()]
        if not keys:
            raise LspumpError("--fit needs at least one parameter key, e.g. --fit beta")
        ps = load_params(params, set_, system)
        solver = make_solver(integrator, rtol, atol, default=CALIBRATION_SOLVER)
        runs = [load_test_data(p) for p in data]
        with progress_bar("calibrating", enabled=not (json_out or quiet), total=None) as cb:
            res = calibrate(
                ps,
                runs,
                keys,
                max_nfev=max_nfev,
                solver=solver,
                progress=(
                    lambda n, r: cb(
                        description=f"calibrating: eval {n}, RMSE {from_si(r, 'kPa'):.1f} kPa"
                    )
                )
                if cb
                else None,
            )
        prov = cli_provenance(ps, solver, runs)
        outputs = Outputs()
        if out is not None:
            text = res.toml_text(out.stem, prov)
            outputs.add(out, text_writer(text))
        outputs.commit()
        if json_out:
            emit_json(res.to_dict(), prov)
            return
        typer.echo(res.summary())
        if prov["synthetic_data"]:
            typer.echo(
                "  note: calibrated against SYNTHETIC data (generated by a model, not measured)"
            )
        if out is not None:
            typer.echo(f"wrote {out}")
