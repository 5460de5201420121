"""``lspump app``: the interactive design page (docs/app.md)."""

from __future__ import annotations

from typing import Annotated

import typer

from .common import ParamsOpt, SystemOpt, params_name, user_errors

__all__ = ["app_cmd"]


def app_cmd(
    params: ParamsOpt = "thesis",
    system: SystemOpt = None,
    port: Annotated[int, typer.Option("--port", help="TCP port of the page")] = 5006,
    address: Annotated[
        str, typer.Option("--address", help="address to listen on (default: this machine only)")
    ] = "127.0.0.1",
    open_browser: Annotated[
        bool, typer.Option("--open", help="open the page in the default browser")
    ] = False,
):
    """Serve the interactive design page (sliders, verdict, eigenvalues, Nyquist with
    -1/N(A), simulated response, exact orbit) until Ctrl+C."""
    from ..app.server import serve

    with user_errors():
        from .._check import integer

        integer(port, "--port", lo=1, hi=65535)  # named as the option
        name = params_name(params, system) or params
        serve(
            name,
            port,
            address,
            open_browser=open_browser,
            on_start=lambda url: typer.echo(
                f"lspump design page of {name} at {url} (Ctrl+C stops it)", err=True
            ),
        )
