"""What every command shares: option aliases, parameter loading, the solver options, the one
error/warning format, progress reporting and JSON output."""

from __future__ import annotations

import sys
import time
import warnings
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any, List, Optional

import typer

from ..errors import LspumpError, LspumpWarning
from ..io import check_output_path, json_text

__all__ = [
    "parse_span",
    "parse_grid",
    "component_param",
    "check_figure_file",
    "figure_file",
    "ParamsOpt",
    "SetOpt",
    "SystemOpt",
    "JsonOpt",
    "QuietOpt",
    "RtolOpt",
    "AtolOpt",
    "IntegratorOpt",
    "MaxStepsOpt",
    "PlotFormatOpt",
    "fail",
    "user_errors",
    "progress_bar",
    "emit_json",
    "load_params",
    "params_name",
    "make_solver",
    "cli_provenance",
    "json_writer",
    "table_writer",
    "figure_outputs",
]

ParamsOpt = Annotated[str, typer.Option("--params", help="parameter set name or .toml file")]
SetOpt = Annotated[
    Optional[List[str]],
    typer.Option(
        "--set",
        help="KEY=VALUE override (SI, or with a unit: margin=21bar); a system's component "
        "parameter as COMPONENT.KEY=VALUE (ls_line.nozzle_diameter=0.6mm)",
    ),
]
SystemOpt = Annotated[
    Optional[Path],
    typer.Option(
        "--system",
        help="system file (.toml with a [system] table: the pump set and its components); "
        "instead of --params",
    ),
]
JsonOpt = Annotated[bool, typer.Option("--json", help="JSON on stdout")]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="no progress output")]
RtolOpt = Annotated[
    Optional[float],
    typer.Option("--rtol", help="integrator relative tolerance on the scaled states"),
]
AtolOpt = Annotated[
    Optional[float],
    typer.Option("--atol", help="integrator absolute tolerance on the scaled states"),
]
IntegratorOpt = Annotated[
    str, typer.Option("--integrator", help="auto | native | casadi | reference")
]
MaxStepsOpt = Annotated[
    Optional[int], typer.Option("--max-steps", help="integrator step budget of one integration")
]
PlotFormatOpt = Annotated[
    Optional[str],
    typer.Option(
        "--plot-format",
        help="format of the --plot figures: png | svg | pdf, several separated by "
        "commas, or all (default png)",
    ),
]


def fail(msg: str, code: int = 2) -> None:
    """One line ``error: ...`` on stderr and exit with ``code``.

    Parameters
    ----------
    msg : str
        The message, without ``error:``.
    code : int
        Exit status.
    """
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


#: seconds between two progress lines when stderr is not a terminal
PLAIN_EVERY = 5.0


def _amount(x: float, unit: str) -> str:
    if unit == "s":
        return f"{x:.3g}"
    return f"{x:.0f}" if abs(x - round(x)) < 1e-9 or abs(x) >= 10 else f"{x:.3g}"


class _Plain:
    """Progress as a line on stderr every ``every`` seconds (no terminal: logs, CI, pipes):
    what is done of the total (``amount`` in ``unit``, or percent), the time elapsed and the
    ETA; a closing line when the work took longer than one interval."""

    def __init__(
        self,
        description: str,
        every: float | None = None,
        amount: float | None = None,
        unit: str = "",
        known_end: bool = True,
    ):
        self.label = self.description = description
        self.every = PLAIN_EVERY if every is None else every
        self.amount, self.unit, self.known_end = amount, unit, known_end
        self.t0 = self.last = time.monotonic()
        self.fraction: float | None = None
        self.lines = 0

    def _done(self) -> str:
        f = self.fraction
        if f is None or not self.known_end:
            return ""
        if self.amount is not None:
            u = f" {self.unit}" if self.unit else ""
            return (
                f"{_amount(f * self.amount, self.unit)}/{_amount(self.amount, self.unit)}"
                f"{u} done ({100 * f:.0f}%), "
            )
        return f"{100 * f:.0f}/100% done, "

    def __call__(self, fraction=None, t=None, description=None):
        now = time.monotonic()
        if description:
            self.description = description
        if fraction is not None:
            self.fraction = min(max(float(fraction), 0.0), 1.0)
        if now - self.last < self.every:
            return
        self.last = now
        el = now - self.t0
        f = self.fraction
        if f and self.known_end:
            eta = el * (1 - f) / max(f, 1e-9)
            eta_text = f"ETA {eta:.0f} s"
        else:
            eta_text = "ETA unknown" if self.known_end else "no known end"
        typer.echo(f"{self.description}: {self._done()}{el:.0f} s elapsed, {eta_text}", err=True)
        self.lines += 1

    def close(self) -> None:
        """The closing line (only when progress lines were written)."""
        if self.lines:
            el = time.monotonic() - self.t0
            total = (
                f" ({_amount(self.amount, self.unit)}{' ' + self.unit if self.unit else ''})"
                if self.amount is not None and self.known_end
                else ""
            )
            typer.echo(f"{self.label}: finished{total} in {el:.0f} s", err=True)


@contextmanager
def progress_bar(
    description: str,
    enabled: bool = True,
    total: float | None = 1.0,
    *,
    amount: float | None = None,
    unit: str = "",
):
    """Progress on stderr: a rich bar on a terminal, otherwise a line every
    :data:`PLAIN_EVERY` seconds with what is done of the total and the ETA; yields
    ``cb(fraction=None, t=None, description=None)``, or ``None`` when not ``enabled``
    (``--quiet``, ``--json``). ``total=None``: no known end. ``amount``, ``unit``: the total
    work in its own unit (``5.0, "s"`` simulated; ``400, "designs"``), shown as done/total.

    Parameters
    ----------
    description : str
        The bar's label.
    enabled : bool
        Show progress at all.
    total : float or None
        The end of the fraction reported (``None``: unknown).
    amount : float, optional
        The total work in its own unit (``5.0`` s simulated, ``400`` designs).
    unit : str
        That unit (``"s"``, ``"designs"``).
    """
    if not enabled:
        yield None
        return
    if not sys.stderr.isatty():
        plain = _Plain(description, amount=amount, unit=unit, known_end=total is not None)
        yield plain
        plain.close()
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
    with Progress(*cols, TimeElapsedColumn(), console=Console(stderr=True), transient=True) as prog:
        task = prog.add_task(description, total=total)

        def cb(
            fraction: float | None = None, t: float | None = None, description: str | None = None
        ) -> None:
            prog.update(task, completed=fraction, description=description)

        yield cb


def _click_context():
    """The running command's click context (Typer may vendor its own click), or ``None``."""
    import importlib

    for mod in ("typer._click.globals", "click.globals"):
        try:
            ctx = importlib.import_module(mod).get_current_context(silent=True)
        except ImportError:
            continue
        if ctx is not None:
            return ctx
    return None


def cli_provenance(parameters=None, solver=None, data=None) -> dict:
    """The :func:`lspump.provenance.provenance` record of the running command: lspump version,
    date, the command and its options, parameter set (with sources), solver, input data.

    Parameters
    ----------
    parameters : ParameterSet or Parameters, optional
        The parameter set the command ran with.
    solver : Solver or dict, optional
        Its solver (or a result's ``solver`` record).
    data : TestData, optional
        The input data of a test-bed command.
    """
    from ..provenance import provenance

    ctx = _click_context()
    command = ctx.command_path if ctx is not None else None
    options = dict(ctx.params) if ctx is not None else None
    if command and not command.startswith("lspump"):
        command = "lspump " + command.split(" ", 1)[-1]
    return provenance(parameters, solver, data, command=command, options=options)


def emit_json(obj, provenance: dict | None = None) -> None:
    """``obj`` as JSON on stdout; with ``provenance`` (:func:`cli_provenance`) a dict document
    gets it under the key ``"provenance"``.

    Parameters
    ----------
    obj : object
        The document (see :func:`lspump.io.json_safe`).
    provenance : dict, optional
        Provenance record (:func:`cli_provenance`).
    """
    from ..provenance import with_provenance

    if provenance is not None:
        obj = with_provenance(obj, provenance)
    typer.echo(json_text(obj))


def json_writer(doc, provenance: dict | None = None):
    """A writer for :meth:`lspump.io.Outputs.add`: ``doc`` with its provenance as a JSON file
    (``--summary``).

    Parameters
    ----------
    doc : object
        The JSON document.
    provenance : dict, optional
        Provenance record (:func:`cli_provenance`).
    """
    from ..io import text_writer
    from ..provenance import with_provenance

    prov = provenance if provenance is not None else cli_provenance()
    return text_writer(json_text(with_provenance(doc, prov)) + "\n")


def check_figure_file(path, option: str = "--plot") -> None:
    """Check a single-figure output path (``--plot FILE``: .png, .svg or .pdf) before any
    work starts; ``None`` (no figure asked for) passes.

    Parameters
    ----------
    path : str, path-like or None
        The ``--plot`` file; ``None`` when no figure is asked for.
    option : str
        The option named in messages.
    """
    from ..plotting.common import FIGURE_FORMATS

    if path is not None:
        check_output_path(path, FIGURE_FORMATS, option)


def figure_file(outputs, path, make_figure, provenance: dict | None = None) -> None:
    """Add the Figure ``make_figure()`` to ``outputs`` as ``path`` (format by its suffix), with
    the provenance in its metadata; when ``path`` is ``None`` the figure is not even made.

    Parameters
    ----------
    outputs : Outputs
        The command's output transaction (:class:`lspump.io.Outputs`).
    path : str, path-like or None
        The figure file (.png, .svg or .pdf); ``None``: no figure.
    make_figure : callable
        ``make_figure()`` -> Figure, called only when ``path`` is given.
    provenance : dict, optional
        Provenance record (:func:`cli_provenance`).
    """
    from ..plotting.common import figure_writer

    if path is not None:
        outputs.add(path, figure_writer(make_figure(), path.suffix, provenance))


def figure_outputs(
    outputs, figs: dict, directory, formats, provenance: dict | None = None, prefix: str = ""
) -> None:
    """Add ``{name: Figure}`` to ``outputs`` as ``directory/<prefix><name>.<format>`` for every
    format of ``formats`` (suffixes from :func:`lspump.plotting.common.parse_plot_formats`),
    each file with the provenance in its metadata.

    Parameters
    ----------
    outputs : Outputs
        The command's output transaction (:class:`lspump.io.Outputs`).
    figs : dict of str to Figure
        The figures by name.
    directory : str or path-like
        The folder.
    formats : sequence of str
        File suffixes (:func:`lspump.plotting.common.parse_plot_formats`).
    provenance : dict, optional
        Provenance record (:func:`cli_provenance`).
    prefix : str
        Start of every file name.
    """
    from pathlib import Path

    from ..plotting.common import figure_writer

    for name, fig in figs.items():
        for suf in formats:
            outputs.add(
                Path(directory) / f"{prefix}{name}{suf}", figure_writer(fig, suf, provenance)
            )


def _given_on_command_line(name: str) -> bool:
    """Whether the running command's option ``name`` was given on the command line (not its
    default)."""
    ctx = _click_context()
    if ctx is None:
        return False
    try:
        src = ctx.get_parameter_source(name)
    except (AttributeError, KeyError):
        return False
    return src is not None and getattr(src, "name", "") == "COMMANDLINE"


def _check_exclusive(system) -> None:
    if system is not None and _given_on_command_line("params"):
        raise LspumpError(
            f"--system {system} and --params exclude each other: a system file names its "
            "pump set itself ([system] pump = ...)"
        )


def params_name(name: Optional[str], system) -> Optional[str]:
    """The set reference a command passes on by name (``lspump app``): the ``--system`` file
    when given (checked against ``--params``), else ``--params``.

    Parameters
    ----------
    name : str or None
        ``--params``.
    system : path or None
        ``--system``.
    """
    _check_exclusive(system)
    return str(system) if system is not None else name


def load_params(name: Optional[str], sets: Optional[List[str]], system=None):
    """The :class:`~lspump.model.sets.ParameterSet` of ``--params`` (or ``--system``) with the
    ``--set`` overrides (``COMPONENT.KEY=VALUE`` for a system's components).

    Parameters
    ----------
    name : str or None
        ``--params``: a built-in set or a TOML path (a system file is read as one).
    sets : list of str or None
        ``--set KEY=VALUE`` items.
    system : path, optional
        ``--system``: a system file; exclusive with an explicit ``--params``.
    """
    from ..model.sets import load_set, parse_assignments
    from ..model.system_file import is_system_file, load_system

    overrides = parse_assignments(sets)
    _check_exclusive(system)
    if system is not None:
        return load_system(system, overrides)
    if name is not None and is_system_file(name):
        return load_system(name, overrides)
    if name is None:
        raise LspumpError("give --params NAME or --system FILE.toml")
    return load_set(name, overrides)


def make_solver(
    integrator: str = "auto",
    rtol: float | None = None,
    atol: float | None = None,
    max_steps: int | None = None,
    default=None,
):
    """The :class:`~lspump.solve.solver.Solver` of the ``--integrator/--rtol/--atol/
    --max-steps`` options (unset ones keep the command's default).

    Parameters
    ----------
    integrator : {"auto", "native", "casadi", "reference"}
        ``--integrator``.
    rtol, atol : float, optional
        ``--rtol``, ``--atol``: tolerances on the scaled states [-].
    max_steps : int, optional
        ``--max-steps``.
    default : Solver, optional
        The command's default solver the given options replace fields of.
    """
    from ..solve.solver import Solver

    base = default or Solver()
    ch: dict[str, Any] = {"integrator": integrator}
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
        msg = (
            str(e)
            .replace("solver rtol", "--rtol")
            .replace("solver atol", "--atol")
            .replace("solver max_steps", "--max-steps")
            .replace("solver integrator", "--integrator")
        )
        raise LspumpError(msg) from None


def table_writer(frame, path, provenance: dict | None = None, result=None):
    """A writer for :meth:`lspump.io.Outputs.add`: ``frame`` as CSV or Parquet by the suffix of
    ``path`` (checked beforehand with ``check_output_path(path, (".csv", ".parquet"), ...)``).
    A Parquet file carries the provenance (default: the command's :func:`cli_provenance`) in
    its schema metadata, and with ``result`` (whose :meth:`~lspump.results.Result.to_frame`
    ``frame`` is) the result's document (:func:`lspump.results.result_metadata`), so that
    ``lspump.load(FILE.parquet)`` gives the result back; a CSV file is the plain table.

    Parameters
    ----------
    frame : pandas.DataFrame
        The table.
    path : str or path-like
        ``.csv`` or ``.parquet``.
    provenance : dict, optional
        Provenance record (:func:`cli_provenance`).
    result : Result, optional
        The result whose table ``frame`` is (its document goes into the Parquet metadata).
    """
    from pathlib import Path

    from ..provenance import parquet_writer

    if Path(path).suffix.lower() == ".csv":
        return lambda tmp: frame.to_csv(tmp, index=False)
    extra = None
    if result is not None:
        from ..results import result_metadata

        extra = result_metadata(result)
    return parquet_writer(frame, provenance if provenance is not None else cli_provenance(), extra)


def parse_span(
    spec: str,
    option: str = "--vary",
    count: bool = False,
    ascending: bool = False,
    params=None,
):
    """``KEY=START:STOP`` (``count``: ``KEY=START:STOP:N``, N in 2..2000) of a numeric
    parameter, START and STOP with optional units as in ``--set`` (``d=5mm:9mm:41``):
    ``(key, start, stop)`` or ``(key, start, stop, n)`` in SI. ``ascending``: START must be
    below STOP (a range, not a direction). Errors name ``option``.

    Parameters
    ----------
    spec : str
        ``KEY=START:STOP`` (or ``KEY=START:STOP:N``).
    option : str
        The option named in messages.
    count : bool
        Require the point count ``N``.
    ascending : bool
        Require START < STOP.
    params : Parameters, optional
        The loaded set: a component key ``COMPONENT.KEY`` takes its unit from the system
        (without it the values convert to SI by their own unit, checked when applied).
    """
    from ..model.parameters import check_key
    from ..units import parse_quantity

    form = "KEY=START:STOP:N" if count else "KEY=START:STOP"
    if "=" not in spec:
        raise LspumpError(f"{option} {spec!r}: expected {form}")
    key, rng = spec.split("=", 1)
    key = key.strip()
    if "." in key:  # a component's parameter COMPONENT.KEY: its unit from the system
        ps = component_param(params, key, option) if params is not None else None
        unit = (ps.unit if ps.unit != "-" else None) if ps is not None else None
    else:
        f = check_key(key)
        if f.metadata.get("check") != "number":
            raise LspumpError(f"{option}: {key} is not a numeric parameter")
        unit = f.metadata.get("unit") or None
    parts = rng.split(":")
    if len(parts) != (3 if count else 2):
        raise LspumpError(f"{option} {spec!r}: expected {form}")
    a = parse_quantity(parts[0], unit, what=f"{option} {key} START")
    b = parse_quantity(parts[1], unit, what=f"{option} {key} STOP")
    if a == b:
        raise LspumpError(f"{option} {spec!r}: START equals STOP", argument=option, value=spec)
    if ascending and a > b:
        raise LspumpError(
            f"{option} {spec!r}: START must be below STOP (got {a:g} > {b:g}); "
            f"write {key}={parts[1]}:{parts[0]}{':' + parts[2] if count else ''}",
            argument=option,
            value=spec,
        )
    if not count:
        return key, a, b
    try:
        n = int(parts[2])
    except ValueError:
        raise LspumpError(
            f"{option} {key}: N must be a whole number in 2..2000, got {parts[2]!r}"
        ) from None
    if not 2 <= n <= 2000:
        raise LspumpError(f"{option} {key}: N must be in 2..2000, got {n}")
    return key, a, b, n


def component_param(params, key: str, option: str = "--set"):
    """The :class:`~lspump.model.components.base.ParamSpec` of a system's component key
    ``COMPONENT.KEY``, or an error naming ``option``, the component and the key (with the
    nearest names).

    Parameters
    ----------
    params : Parameters
        The loaded set (a system: ``params.circuit`` is not ``None``).
    key : str
        ``COMPONENT.KEY``.
    option : str
        The option named in messages.
    """
    import difflib

    comp, _, k = key.partition(".")
    circuit = getattr(params, "circuit", None)
    if circuit is None:
        raise LspumpError(
            f"{option} {key}: this parameter set has no components (the thesis's circuit); "
            f"give a system file with --system FILE.toml"
        )
    names = circuit.names()
    if comp not in names:
        close = difflib.get_close_matches(comp, names, n=1, cutoff=0.5)
        hint = f" (did you mean {close[0]}?)" if close else ""
        raise LspumpError(
            f"{option} {key}: the system has no component {comp!r}{hint}; its components: "
            f"{', '.join(names)}"
        )
    inst = params.system.component(comp)
    if inst.legacy:
        raise LspumpError(
            f"{option} {key}: the thesis's {inst.type} takes its values from the parameter set "
            f"(give the set's key, e.g. {option} {k}=...)"
        )
    specs = {p.key: p for p in inst.parameters}
    if k not in specs:
        close = difflib.get_close_matches(k, list(specs), n=1, cutoff=0.5)
        hint = f" (did you mean {close[0]}?)" if close else ""
        raise LspumpError(
            f"{option} {key}: component {comp} ({inst.type}) has no parameter {k!r}{hint}; its "
            f"parameters: {', '.join(specs) or 'none'}"
        )
    return specs[k]


def parse_grid(specs, params, max_keys: int | None = None) -> dict:
    """``lspump sweep --vary`` specs as ``{key: values [SI]}``: the set's keys through
    :func:`lspump.stability.sweeps.parse_range`, component keys ``COMPONENT.KEY`` in the same
    form ``KEY=START:STOP:N[:log]`` with the component's unit; a key given twice is an error.

    Parameters
    ----------
    specs : sequence of str
        ``--vary`` specs.
    params : Parameters or None
        The loaded set (``None``: component keys are skipped, for an early check of the rest).
    max_keys : int, optional
        Most keys allowed.
    """
    import numpy as np

    from .._check import integer
    from ..stability.sweeps import parse_range
    from ..units import parse_quantity

    grid: dict = {}
    for spec in specs:
        key = spec.split("=", 1)[0].strip() if "=" in spec else ""
        if "." not in key:
            k, v = parse_range(spec)
        else:
            if params is None:
                continue
            ps = component_param(params, key, "--vary")
            unit = ps.unit if ps.unit != "-" else None
            parts = spec.split("=", 1)[1].split(":")
            if len(parts) not in (3, 4):
                raise LspumpError(f"--vary {spec!r}: expected KEY=START:STOP:N[:log]")
            a = parse_quantity(parts[0], unit, what=f"--vary {key}")
            b = parse_quantity(parts[1], unit, what=f"--vary {key}")
            try:
                n = int(parts[2])
            except ValueError:
                raise LspumpError(
                    f"--vary {spec!r}: N must be an integer, got {parts[2]!r}"
                ) from None
            n = integer(n, f"--vary {key}: N", lo=1, hi=10000)
            if n > 1 and a == b:
                raise LspumpError(f"--vary {spec!r}: START equals STOP; use N = 1 or a range")
            for x in (a, b):
                params.replace(**{key: x})  # the physical range, named by the key
            if len(parts) == 4:
                if parts[3] != "log":
                    raise LspumpError(f"--vary {spec!r}: the 4th field may only be 'log'")
                if a <= 0 or b <= 0:
                    raise LspumpError(f"--vary {spec!r}: a log range needs positive ends")
                k, v = key, np.geomspace(a, b, n)
            else:
                k, v = key, np.linspace(a, b, n)
        if k in grid:
            raise LspumpError(f"--vary: {k} is given twice; vary each key once")
        grid[k] = v
    if max_keys is not None and len(specs) > max_keys:
        raise LspumpError(f"--vary: at most {max_keys} keys, got {len(specs)}")
    return grid
