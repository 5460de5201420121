"""CLI commands of the stability analysis: ``lspump linearize`` and ``lspump df``."""

from __future__ import annotations

from typing import List, Optional

import typer


def register(app: typer.Typer) -> None:
    from .cli import emit_json, load_params, user_errors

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
        json_out: bool = typer.Option(False, "--json", help="JSON output"),
    ):
        """Describing-function analysis: G(s), intersections with 1/N(A), verdicts."""
        from .describing import analyze, saturation_for
        from .loop import loop_transfer
        from .operating_point import trim

        with user_errors():
            ps = load_params(params, set_)
            op = trim(ps.params)
            G = loop_transfer(op, case, routing=routing)
            res = analyze(G, saturation_for(G, form=form))
            if json_out:
                emit_json({"parameter_set": ps.name, **res.to_json()})
                return
            typer.echo(f"{ps.name}: operating point branch {op.branch}")
            typer.echo(res.summary())
