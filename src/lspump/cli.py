"""The ``lspump`` command line (Typer). Command names and JSON keys are a documented contract
(docs/cli.md); errors exit with status 2 and one line on stderr."""

from __future__ import annotations

import json
import math
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import List, Optional

import typer

from .errors import LspumpError
from .io import atomic_write, check_output_path

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Modeling, simulation and stability analysis of load-sensing pumps.")
params_app = typer.Typer(no_args_is_help=True, help="Built-in parameter sets.")
app.add_typer(params_app, name="params")


def fail(msg: str) -> None:
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(2)


@contextmanager
def user_errors():
    """Turn LspumpError (and bad numbers) into one stderr line and exit status 2."""
    try:
        yield
    except typer.Exit:
        raise
    except LspumpError as e:
        fail(str(e))
    except (OSError, KeyError) as e:
        fail(str(e))


@contextmanager
def progress_bar(description: str, enabled: bool = True, total: float | None = 1.0):
    """A rich progress bar on stderr; yields ``cb(fraction=None, t=None, description=None)``
    (``total=None``: an indeterminate bar whose description the callback updates)."""
    if not enabled:
        yield None
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    console = Console(stderr=True)
    with Progress(TextColumn("{task.description}"), BarColumn(),
                  TextColumn("{task.percentage:>3.0f}%"), TimeElapsedColumn(),
                  console=console, transient=True) as prog:
        task = prog.add_task(description, total=total)

        def cb(fraction: float | None = None, t: float | None = None,
               description: str | None = None) -> None:
            prog.update(task, completed=fraction, description=description)

        yield cb


def _json_default(o):
    import numpy as np

    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, complex):
        return [o.real, o.imag]
    raise TypeError(type(o))


def _clean(o):
    """Replace non-finite floats by None so the JSON is valid."""
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    return o


def json_text(obj) -> str:
    """JSON of ``obj`` with NumPy values converted and non-finite floats as null."""
    return json.dumps(_clean(json.loads(json.dumps(obj, default=_json_default))), indent=2)


def emit_json(obj) -> None:
    typer.echo(json_text(obj))


def load_params(name: str, sets: Optional[List[str]]):
    from .parameters import load_set, parse_assignments

    return load_set(name, parse_assignments(sets))


# ---------------------------------------------------------------------- params
@params_app.command("list")
def params_list(json_out: bool = typer.Option(False, "--json", help="JSON output")):
    """List the built-in parameter sets and their sources."""
    from .parameters import list_sets, load_set

    with user_errors():
        rows = []
        for n in list_sets():
            ps = load_set(n)
            rows.append({"name": n, "title": ps.meta.get("title", ""),
                         "source": ps.meta.get("source", ""), "base": ps.meta.get("base")})
        if json_out:
            emit_json(rows)
            return
        for r in rows:
            typer.echo(f"{r['name']:18s} {r['title']}  [{r['source']}]")


@params_app.command("show")
def params_show(name: str = typer.Argument(..., help="set name or a .toml file"),
                set_: Optional[List[str]] = typer.Option(None, "--set", help="KEY=VALUE override"),
                json_out: bool = typer.Option(False, "--json", help="JSON output")):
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
            typer.echo(f"  {r['key']:20s} {vs:>14s} {r['unit']:8s} {r['symbol']:18s} "
                       f"{r['description']}")
        p = ps.params
        typer.echo("derived:")
        for k, u in [("x_null", "m"), ("A_A", "m^2"), ("A_bias", "m^2"), ("A_control", "m^2"),
                     ("C_i", "N m/rad"), ("C_p", "m^3"), ("K_ff", "m")]:
            typer.echo(f"  {k:20s} {getattr(p, k):>14.6g} {u}")


# ---------------------------------------------------------------------- simulate
@app.command()
def simulate(
    params: str = typer.Option("thesis", "--params", help="parameter set name or .toml file"),
    set_: Optional[List[str]] = typer.Option(None, "--set", help="KEY=VALUE override, e.g. margin=21bar"),
    t_end: float = typer.Option(5.0, "--t-end", help="end time [s]"),
    dt_save: float = typer.Option(1e-3, "--dt", help="output step [s]"),
    method: str = typer.Option("fast", "--method", help="fast | reference"),
    out: Optional[Path] = typer.Option(None, "--out", help="write the trajectory (.parquet or .csv)"),
    plot: Optional[Path] = typer.Option(None, "--plot", help="write Figs. 16-20 as PNG into DIR"),
    summary: Optional[Path] = typer.Option(None, "--summary", help="write the JSON summary to FILE"),
    json_out: bool = typer.Option(False, "--json", help="JSON output"),
):
    """Simulate from rest (Ch. 4.1 initial state) and report per-signal metrics."""
    from .simulate import simulate as run

    with user_errors():
        if out is not None:
            check_output_path(out, (".csv", ".parquet"), "--out")
        if summary is not None:
            summary.parent.mkdir(parents=True, exist_ok=True)
            check_output_path(summary, (".json",), "--summary")
        ps = load_params(params, set_)
        with progress_bar(f"simulating {ps.name}", enabled=not json_out) as cb:
            res = run(ps.params, t_end=t_end, dt_save=dt_save, method=method, progress=cb,
                      parameter_set=ps.name)
        if out is not None:
            res.save(out)
        if plot is not None:
            res.plot(plot)
        mask = res.window()
        window = [float(res.t[mask][0]), float(res.t[mask][-1])]
        doc = {
            "parameter_set": ps.name,
            "t_end": float(res.t[-1]),
            "wall_seconds": res.solver["wall_seconds"],
            "final_state": res.final_state,
            "window": window,
            "signals": res.metrics(),
            "solver": res.solver,
        }
        if summary is not None:
            atomic_write(summary, lambda tmp: Path(tmp).write_text(json_text(doc)))
        if json_out:
            emit_json(doc)
            return
        typer.echo(res.summary())
        if out is not None:
            typer.echo(f"wrote {out}")
        if plot is not None:
            typer.echo(f"wrote figures to {plot}/")


# ---------------------------------------------------------------------- trim
@app.command()
def trim(
    params: str = typer.Option("thesis", "--params", help="parameter set name or .toml file"),
    set_: Optional[List[str]] = typer.Option(None, "--set", help="KEY=VALUE override"),
    json_out: bool = typer.Option(False, "--json", help="JSON output"),
):
    """Operating point (Newton, exact Jacobian), its branch, eigenvalues and stability."""
    from .operating_point import trim as solve

    with user_errors():
        ps = load_params(params, set_)
        op = solve(ps.params)
        if json_out:
            emit_json(op.to_json(ps.name))
            return
        typer.echo(f"{ps.name}:")
        typer.echo(op.summary())


def _register_optional() -> None:
    for mod in ("cli_analysis", "cli_validation"):
        try:
            m = __import__(f"lspump.{mod}", fromlist=["register"])
        except ImportError:
            continue
        m.register(app)


_register_optional()


def main() -> None:  # pragma: no cover
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
