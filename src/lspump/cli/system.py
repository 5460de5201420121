"""``lspump system show``: what a system file assembles (components, states, inputs, every
parameter with its unit and source)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Annotated, Any

import typer

from .common import JsonOpt, SetOpt, emit_json, load_params, user_errors

__all__ = ["app", "show_cmd", "describe_system"]

app = typer.Typer(
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode=None,
    help="LS systems built from components (system files).",
)


def describe_system(ps) -> dict[str, Any]:
    """The ``lspump system show --json`` document of a loaded system.

    Parameters
    ----------
    ps : ParameterSet
        A set read from a system file (:func:`lspump.model.system_file.load_system`; a plain
        parameter set gives its thesis circuit).

    Returns
    -------
    dict
        ``{name, components: [{name, type}], states: [{name, unit, component}], inputs:
        [{name, unit}], parameters: [{key, value, unit, source}]}``; values in SI; the
        parameters are the pump set's (every field of
        :class:`~lspump.model.parameters.Parameters`) followed by each component's
        ``COMPONENT.KEY``.
    """
    p = ps.params
    sysm = p.system
    doc = {"name": ps.name, **sysm.describe()}
    rows = []
    for f in dataclasses.fields(p):
        if f.name in ("circuit", "load_model"):
            continue
        rows.append(
            {
                "key": f.name,
                "value": getattr(p, f.name),
                "unit": f.metadata["unit"],
                "source": ps.sources.get(f.name, "default"),
            }
        )
    if p.circuit is not None:
        for c in p.circuit.components:
            inst = sysm.component(c.name)
            if inst.legacy:
                continue
            for spec in inst.parameters:
                key = f"{c.name}.{spec.key}"
                rows.append(
                    {
                        "key": key,
                        "value": c.value(spec.key),
                        "unit": spec.unit,
                        "source": ps.sources.get(key, "default"),
                    }
                )
    doc["parameters"] = rows
    return doc


@app.command("show")
def show_cmd(
    file: Annotated[Path, typer.Argument(help="system file (.toml with a [system] table)")],
    set_: SetOpt = None,
    json_out: JsonOpt = False,
):
    """Show a system: its components, states, inputs and every parameter (SI) with its source."""
    with user_errors():
        ps = load_params(None, set_, file)
        doc = describe_system(ps)
        if json_out:
            emit_json(doc)
            return
        title = ps.meta.get("title", "")
        typer.echo(
            f"{ps.name}{': ' + title if title else ''}  (pump set {ps.meta.get('pump', '')})"
        )
        typer.echo("components:")
        for c in doc["components"]:
            typer.echo(f"  {c['name']:20s} {c['type']}")
        typer.echo(f"states ({len(doc['states'])}):")
        for s in doc["states"]:
            typer.echo(f"  {s['name']:20s} {s['unit']:8s} {s['component']}")
        typer.echo("inputs:")
        for i in doc["inputs"]:
            typer.echo(f"  {i['name']:20s} {i['unit']}")
        typer.echo("parameters:")
        for r in doc["parameters"]:
            v = r["value"]
            vs = f"{v:.6g}" if isinstance(v, float) else str(v)
            typer.echo(f"  {r['key']:28s} {vs:>14s} {r['unit'] or '-':10s} {r['source']}")
