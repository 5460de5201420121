"""What every command shares: option aliases, parameter loading, the solver options, the one
error/warning format, progress reporting and JSON output."""

from __future__ import annotations

import sys
import time
import warnings
from contextlib import contextmanager
from typing import Annotated, List, Optional

import typer

from ..errors import LspumpError, LspumpWarning
from ..io import json_text

__all__ = ["ParamsOpt", "SetOpt", "JsonOpt", "QuietOpt", "RtolOpt", "AtolOpt", "IntegratorOpt",
           "MaxStepsOpt", "fail", "user_errors", "progress_bar", "emit_json", "load_params",
           "make_solver"]

ParamsOpt = Annotated[str, typer.Option("--params", help="parameter set name or .toml file")]
SetOpt = Annotated[Optional[List[str]], typer.Option(
    "--set", help="KEY=VALUE override (SI, or with a unit: margin=21bar)")]
JsonOpt = Annotated[bool, typer.Option("--json", help="JSON on stdout")]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="no progress output")]
RtolOpt = Annotated[Optional[float], typer.Option(
    "--rtol", help="integrator relative tolerance on the scaled states")]
AtolOpt = Annotated[Optional[float], typer.Option(
    "--atol", help="integrator absolute tolerance on the scaled states")]
IntegratorOpt = Annotated[str, typer.Option(
    "--integrator", help="auto | native | casadi | reference")]
MaxStepsOpt = Annotated[Optional[int], typer.Option(
    "--max-steps", help="integrator step budget of one integration")]


def fail(msg: str, code: int = 2) -> None:
    """One line ``error: ...`` on stderr and exit with ``code``."""
    typer.echo(f"error: {' '.join(str(msg).split())}", err=True)
    raise typer.Exit(code)


def _show_warning(message, category, filename, lineno, file=None, line=None):
    text = " ".join(str(message).split())
    if issubclass(category, LspumpWarning):
        typer.echo(f"warning: {text}", err=True)
    else:  # a library's warning: keep it, but on one line too
        typer.echo(f"warning: {category.__name__}: {text}", err=True)


@contextmanager
def user_errors():
    """Turn :class:`~lspump.errors.LspumpError` into one stderr line and exit status 2, and
    print warnings as ``warning: ...`` lines. Anything else is a bug and keeps its traceback."""
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.showwarning = _show_warning
        try:
            yield
        except typer.Exit:
            raise
        except LspumpError as e:
            fail(str(e))
        except BrokenPipeError:  # stdout closed early (| head): not an error
            _quiet_stdout()
            raise typer.Exit(0) from None


def _quiet_stdout() -> None:
    """After a broken pipe: point stdout at /dev/null so later writes and the interpreter's
    final flush do not raise again."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


class _Plain:
    """Progress as a line on stderr every ``every`` seconds (no terminal: logs, CI, pipes)."""

    def __init__(self, description: str, every: float = 5.0):
        self.description, self.every = description, every
        self.t0 = self.last = time.monotonic()

    def __call__(self, fraction=None, t=None, description=None):
        now = time.monotonic()
        if description:
            self.description = description
        if now - self.last < self.every:
            return
        self.last = now
        el = now - self.t0
        if fraction:
            eta = el * (1 - fraction) / max(fraction, 1e-9)
            typer.echo(f"{self.description}: {100 * fraction:.0f}% done, {el:.0f} s elapsed, "
                       f"ETA {eta:.0f} s", err=True)
        else:
            typer.echo(f"{self.description}: {el:.0f} s elapsed", err=True)


@contextmanager
def progress_bar(description: str, enabled: bool = True, total: float | None = 1.0):
    """Progress on stderr: a rich bar on a terminal, a line every few seconds otherwise; yields
    ``cb(fraction=None, t=None, description=None)`` (``total=None``: no known end)."""
    if not enabled:
        yield None
        return
    if not sys.stderr.isatty():
        yield _Plain(description)
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    cols = [TextColumn("{task.description}"), BarColumn()]
    if total is not None:
        cols += [TextColumn("{task.percentage:>3.0f}%"), TimeRemainingColumn()]
    with Progress(*cols, TimeElapsedColumn(), console=Console(stderr=True),
                  transient=True) as prog:
        task = prog.add_task(description, total=total)

        def cb(fraction: float | None = None, t: float | None = None,
               description: str | None = None) -> None:
            prog.update(task, completed=fraction, description=description)

        yield cb


def emit_json(obj) -> None:
    typer.echo(json_text(obj))


def load_params(name: str, sets: Optional[List[str]]):
    """The :class:`~lspump.model.sets.ParameterSet` of ``--params`` with the ``--set``
    overrides."""
    from ..model.sets import load_set, parse_assignments

    return load_set(name, parse_assignments(sets))


def make_solver(integrator: str = "auto", rtol: float | None = None,
                atol: float | None = None, max_steps: int | None = None, default=None):
    """The :class:`~lspump.solve.solver.Solver` of the ``--integrator/--rtol/--atol/
    --max-steps`` options (unset ones keep the command's default)."""
    from ..solve.solver import Solver

    base = default or Solver()
    ch = {"integrator": integrator}
    if integrator == "reference" and default is None:
        base = Solver.reference()
    if rtol is not None:
        ch["rtol"] = rtol
    if atol is not None:
        ch["atol"] = atol
    if max_steps is not None:
        ch["max_steps"] = max_steps
    try:
        return base.replace(**ch)
    except LspumpError as e:
        msg = str(e).replace("solver rtol", "--rtol").replace("solver atol", "--atol") \
            .replace("solver max_steps", "--max-steps").replace("solver integrator",
                                                                 "--integrator")
        raise LspumpError(msg) from None
