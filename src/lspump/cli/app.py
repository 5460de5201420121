"""The ``lspump`` command line (Typer). Command names, options and JSON keys are a documented
contract (docs/cli.md). Every error, usage errors included, is one line ``error: ...`` on stderr
with exit status 2; warnings are ``warning: ...`` lines; output files are written only when the
command has succeeded."""

from __future__ import annotations

import sys
from typing import Annotated, Optional

import typer
from typer.core import TyperGroup

from ..io import install_signal_cleanup
from . import analysis, app_cmd, campaign, orbits, params, simulate, testbed
from . import efficiency as efficiency_cli
from . import export as export_cli
from . import system as system_cli

__all__ = ["app", "main"]


def _usage_errors() -> tuple[type, ...]:
    """Click's UsageError class(es): Typer >= 0.20 vendors its own click, older Typer uses the
    click package; catch whichever raises (typer.BadParameter derives from the right one)."""
    classes = {c for c in typer.BadParameter.__mro__ if c.__name__ == "UsageError"}
    try:
        import click

        classes.add(click.UsageError)
    except ImportError:  # pragma: no cover
        pass
    return tuple(classes)


_USAGE = _usage_errors()


class _Group(TyperGroup):
    """Click group whose usage errors are one line, and that survives a closed stdout pipe
    (``lspump params show thesis | head``)."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        install_signal_cleanup()
        try:
            rv = super().main(
                args=args,
                prog_name="lspump",
                complete_var=complete_var,
                standalone_mode=False,
                **extra,
            )
        except _USAGE as e:
            if type(e).__name__ == "NoArgsIsHelpError":  # bare 'lspump' or 'lspump params'
                typer.echo(e.ctx.get_help() if e.ctx else str(e))
                rv = 0
            else:
                cmd = e.ctx.command_path if e.ctx else "lspump"
                typer.echo(
                    f"error: {' '.join(e.format_message().split())} (see '{cmd} --help')", err=True
                )
                rv = 2
        except typer.Abort:
            typer.echo("error: interrupted", err=True)
            rv = 130
        if not standalone_mode:
            return rv
        sys.exit(rv if isinstance(rv, int) else 0)


app = typer.Typer(
    cls=_Group,
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    help="Modeling, simulation and stability analysis of load-sensing pumps.",
)


def _version(value: bool) -> None:
    if value:
        from .. import __version__

        typer.echo(f"lspump {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        Optional[bool],
        typer.Option(
            "--version", callback=_version, is_eager=True, help="print the version and exit"
        ),
    ] = None,
):
    """Modeling, simulation and stability analysis of load-sensing pumps."""


app.add_typer(params.app, name="params")
app.add_typer(system_cli.app, name="system")
app.command("simulate")(simulate.simulate_cmd)
app.command("trim")(simulate.trim_cmd)
app.command("linearize")(simulate.linearize_cmd)
app.command("df")(analysis.df_cmd)
app.command("study")(analysis.study_cmd)
app.command("sweep")(campaign.sweep_cmd)  # the campaign engine (--workers)
app.add_typer(campaign.app, name="campaign")
app.command("sensitivity")(campaign.sensitivity_cmd)
app.command("validate")(testbed.validate_cmd)
app.command("calibrate")(testbed.calibrate_cmd)
app.command("export-fmu")(export_cli.export_fmu_cmd)
app.command("app")(app_cmd.app_cmd)
app.command("orbit")(orbits.orbit_cmd)
app.command("continuation")(orbits.continuation_cmd)
app.command("scoreboard")(orbits.scoreboard_cmd)
app.command("efficiency")(efficiency_cli.efficiency_cmd)


def main() -> None:  # pragma: no cover - the console script
    app()
