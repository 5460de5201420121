"""``lspump params list`` and ``lspump params show``: the built-in, cited parameter sets."""

from __future__ import annotations

from typing import Annotated

import typer

from .common import JsonOpt, SetOpt, emit_json, load_params, user_errors

__all__ = ["app", "list_cmd", "show_cmd"]

app = typer.Typer(no_args_is_help=True, help="Built-in parameter sets.")

_DERIVED = [
    ("x_null", "m"),
    ("A_A", "m^2"),
    ("A_bias", "m^2"),
    ("A_control", "m^2"),
    ("C_i", "N m/rad"),
    ("C_p", "m^3"),
    ("K_ff", "m"),
]


@app.command("list")
def list_cmd(json_out: JsonOpt = False):
    """List the built-in parameter sets and their sources."""
    from ..model.sets import list_sets, load_set

    with user_errors():
        rows = []
        for n in list_sets():
            ps = load_set(n)
            rows.append(
                {
                    "name": n,
                    "title": ps.meta.get("title", ""),
                    "source": ps.meta.get("source", ""),
                    "base": ps.meta.get("base"),
                }
            )
        if json_out:
            emit_json(rows)
            return
        for r in rows:
            typer.echo(f"{r['name']:18s} {r['title']}  [{r['source']}]")


@app.command("show")
def show_cmd(
    name: Annotated[str, typer.Argument(help="set name or a .toml file")],
    set_: SetOpt = None,
    json_out: JsonOpt = False,
):
    """Show every value of a set (SI), with unit, thesis symbol and description."""
    with user_errors():
        ps = load_params(name, set_)
        recs = ps.params.to_records()
        if json_out:
            emit_json(recs)
            return
        typer.echo(f"{ps.name}: {ps.meta.get('title', '')}")
        for r in recs:
            v = r["value"]
            vs = f"{v:.6g}" if isinstance(v, float) else str(v)
            typer.echo(
                f"  {r['key']:20s} {vs:>14s} {r['unit']:8s} {r['symbol']:18s} {r['description']}"
            )
        typer.echo("derived:")
        for k, u in _DERIVED:
            typer.echo(f"  {k:20s} {getattr(ps.params, k):>14.6g} {u}")
