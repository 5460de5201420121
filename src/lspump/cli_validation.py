"""CLI commands ``lspump validate`` and ``lspump calibrate`` (registered on the main app)."""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from .io import check_output_path


def register(app: typer.Typer) -> None:
    """Add the ``validate`` and ``calibrate`` commands to ``app``."""
    from .cli import emit_json, load_params, progress_bar, user_errors

    @app.command("validate")
    def validate_cmd(
        data: Path = typer.Argument(..., help="CSV or Parquet run (time, load_pressure, "
                                    "discharge_pressure [, flow])"),
        params: str = typer.Option("table2", "--params", help="parameter set name or .toml"),
        set_: Optional[List[str]] = typer.Option(None, "--set", help="override KEY=VALUE"),
        speed: Optional[str] = typer.Option(None, "--speed", help="pump speed, e.g. 500rpm"),
        fcv_area: Optional[str] = typer.Option(None, "--fcv-area", help="FCV area [m^2]"),
        report: Optional[Path] = typer.Option(None, "--report", help="write an HTML report"),
        as_json: bool = typer.Option(False, "--json", help="JSON on stdout"),
    ) -> None:
        """Validate the test-bed model against a run (Ch. 4.1: RMSE per 2 s set, Table 3)."""
        from . import validation as v

        with user_errors():
            if report is not None:
                check_output_path(report, (".html", ".htm"), "--report")
            ps = load_params(params, set_)
            d = v.load_test_data(data, speed=speed, fcv_area=fcv_area)
            with progress_bar("simulating", enabled=not as_json and d.duration > 10) as cb:
                res = v.validate(ps.params, d, parameter_set=ps.name,
                                 progress=(lambda f: cb(f)) if cb else None)
            if report is not None:
                res.to_html(report)
        if as_json:
            emit_json(res.to_dict())
            return
        s = res.summary()
        typer.echo(f"{d.source}: {len(res.rmse_sets)} sets of {res.set_points} points, "
                   f"parameters {ps.name}")
        typer.echo("RMSE [kPa]      mean     max     min")
        for k in ("I", "D"):
            typer.echo(f"  {k}          {s[k]['mean'] / 1e3:7.1f} {s[k]['max'] / 1e3:7.1f} "
                       f"{s[k]['min'] / 1e3:7.1f}")
        if report is not None:
            typer.echo(f"report: {report}")

    @app.command("calibrate")
    def calibrate_cmd(
        data: List[Path] = typer.Argument(..., help="one or more runs (CSV/Parquet)"),
        params: str = typer.Option("table2", "--params", help="parameter set name or .toml"),
        fit: str = typer.Option(..., "--fit", help="comma-separated parameter keys, e.g. beta,ls_droop"),
        set_: Optional[List[str]] = typer.Option(None, "--set", help="override KEY=VALUE"),
        out: Optional[Path] = typer.Option(None, "--out", help="write the calibrated .toml"),
        max_nfev: int = typer.Option(30, "--max-evals", help="model evaluation budget"),
        as_json: bool = typer.Option(False, "--json", help="JSON on stdout"),
    ) -> None:
        """Least-squares calibration of parameters against runs, with 95 % intervals."""
        from . import validation as v
        from .calibration import calibrate

        with user_errors():
            if out is not None:
                check_output_path(out, (".toml",), "--out")
            ps = load_params(params, set_)
            runs = [v.load_test_data(p) for p in data]
            keys = [k.strip() for k in fit.split(",") if k.strip()]
            with progress_bar("calibrating", enabled=not as_json, total=None) as cb:
                res = calibrate(ps, runs, keys, max_nfev=max_nfev,
                                progress=(lambda n, r: cb(description=f"eval {n}: RMSE "
                                                              f"{r / 1e3:.1f} kPa")) if cb else None)
            if out is not None:
                res.write_toml(out)
        if as_json:
            emit_json(res.to_dict())
            return
        typer.echo(res.summary())
        if out is not None:
            typer.echo(f"wrote {out}")
