"""CLI commands of the stability analysis: ``lspump linearize`` and ``lspump df``."""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer


def register(app: typer.Typer) -> None:
    from .cli import emit_json, load_params, user_errors
    from .errors import LspumpError
    from .io import atomic_write, check_output_path

    @app.command()
    def linearize(
        params: str = typer.Option("thesis", "--params", help="parameter set or .toml file"),
        set_: Optional[List[str]] = typer.Option(None, "--set", help="KEY=VALUE override"),
        compare: bool = typer.Option(False, "--compare-appendix-b",
                                     help="table of exact vs App. B printed partials"),
        json_out: bool = typer.Option(False, "--json", help="JSON output"),
    ):
        """A, B, C, D at the operating point from the exact Jacobian (Ch. 3.4, App. B)."""
        from .linearize import jacobian_comparison
        from .linearize import linearize as lin

        with user_errors():
            ps = load_params(params, set_)
            L = lin(ps.params)
            doc = {"parameter_set": ps.name, **L.to_json()}
            if compare:
                doc["appendix_b_comparison"] = jacobian_comparison(ps.params, L.op).to_dict("records")
            if json_out:
                emit_json(doc)
                return
            typer.echo(f"{ps.name}: branch {L.op.branch}, stable {L.op.stable}")
            typer.echo(L.to_statespace().__str__())
            if compare:
                typer.echo(jacobian_comparison(ps.params, L.op).to_string())

    @app.command()
    def df(
        params: str = typer.Option("thesis", "--params", help="parameter set or .toml file"),
        set_: Optional[List[str]] = typer.Option(None, "--set", help="KEY=VALUE override"),
        case: str = typer.Option("actuator", "--case", help="actuator | spool"),
        routing: str = typer.Option("thesis", "--routing", help="thesis | column"),
        form: str = typer.Option("biased", "--form", help="biased | symmetric (Eq. 29)"),
        jacobian: str = typer.Option("exact", "--jacobian",
                                     help="exact | appendix-b (the printed partials, comparison)"),
        json_out: bool = typer.Option(False, "--json", help="JSON output"),
    ):
        """Describing-function analysis: G(s), intersections with 1/N(A), verdicts."""
        from .describing import analyze, saturation_for
        from .loop import loop_transfer
        from .operating_point import trim

        with user_errors():
            ps = load_params(params, set_)
            op = trim(ps.params)
            A = None
            if jacobian == "appendix-b":
                from .linearize import appendix_b_jacobian

                A = appendix_b_jacobian(ps.params, op)
            elif jacobian != "exact":
                raise LspumpError(f"--jacobian must be 'exact' or 'appendix-b', got {jacobian!r}")
            G = loop_transfer(op, case, routing=routing, A=A)
            res = analyze(G, saturation_for(G, form=form))
            if json_out:
                emit_json({"parameter_set": ps.name, "jacobian": jacobian, **res.to_json()})
                return
            typer.echo(f"{ps.name}: operating point branch {op.branch}")
            typer.echo(res.summary())

    @app.command()
    def study(
        scenario: str = typer.Argument(..., help="scenario1 | scenario2 | scenario3 (or a set)"),
        set_: Optional[List[str]] = typer.Option(None, "--set", help="KEY=VALUE override"),
        report: Optional[Path] = typer.Option(None, "--report", help="write FILE.html"),
        t_end: float = typer.Option(6.0, "--t-end", help="NL simulation from rest [s]"),
        jacobian: str = typer.Option("exact", "--jacobian", help="exact | appendix-b"),
        json_out: bool = typer.Option(False, "--json", help="JSON output"),
    ):
        """The Ch. 6 chain for both saturation cases, with verification and a report."""
        from .cli import progress_bar
        from .parameters import parse_assignments
        from .report import write_report
        from .study import run_study

        with user_errors():
            if report is not None:
                check_output_path(report, (".html", ".htm"), "--report")
            with progress_bar(f"study {scenario}", enabled=not json_out) as cb:
                st = run_study(scenario, overrides=parse_assignments(set_), t_end=t_end,
                               jacobian=jacobian,
                               progress=(lambda f, what: cb(f)) if cb else None)
            if report is not None:
                write_report(st, report)
            if json_out:
                emit_json(st.to_json())
                return
            typer.echo(st.summary())
            if report is not None:
                typer.echo(f"wrote {report}")

    @app.command()
    def sweep(
        params: str = typer.Option("thesis", "--params", help="parameter set or .toml file"),
        set_: Optional[List[str]] = typer.Option(None, "--set", help="KEY=VALUE override"),
        vary: List[str] = typer.Option(..., "--vary", help="KEY=START:STOP:N[:log], 1 or 2 times"),
        out: Optional[Path] = typer.Option(None, "--out", help="write the table (.csv/.parquet)"),
        plot: Optional[Path] = typer.Option(None, "--plot", help="stability map / root locus PNG"),
        json_out: bool = typer.Option(False, "--json", help="JSON output"),
    ):
        """Stability and DF verdicts over a grid of designs (a root locus for one key)."""
        from .cli import progress_bar
        from .sweeps import parse_range
        from .sweeps import sweep as run

        with user_errors():
            if len(vary) > 2:
                raise LspumpError("--vary: at most two keys (a map); run several sweeps instead")
            if out is not None:
                check_output_path(out, (".csv", ".parquet"), "--out")
            if plot is not None:
                check_output_path(plot, (".png",), "--plot")
            ps = load_params(params, set_)
            grid = dict(parse_range(v) for v in vary)
            with progress_bar("sweep", enabled=not json_out) as cb:
                res = run(ps.params, grid, progress=cb)
            df = res.to_frame()
            if out is not None:
                write = df.to_csv if out.suffix.lower() == ".csv" else df.to_parquet
                atomic_write(out, lambda tmp: write(tmp, index=False))
            if plot is not None:
                fig = res.plot_map() if len(res.keys) == 2 else res.plot_root_locus()
                fig.savefig(plot, dpi=110)
            if json_out:
                emit_json(res.to_json())
                return
            typer.echo(df.to_string(index=False, max_rows=60))

