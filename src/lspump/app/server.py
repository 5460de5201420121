"""The design page's Bokeh server (``lspump app``): one local page per browser tab, BokehJS
served by the server itself (no CDN: works offline), bound to 127.0.0.1 by default."""

from __future__ import annotations

from functools import partial

from .._check import integer
from ..errors import LspumpError

__all__ = ["make_server", "serve"]


def make_server(name: str = "thesis", port: int = 5006, address: str = "127.0.0.1"):
    """A started-but-not-running :class:`bokeh.server.server.Server` of the design page of
    parameter set ``name`` at ``http://address:port/``.

    Parameters
    ----------
    name : str
        The parameter set the page starts with (a motor-load set).
    port : int
        TCP port, 1 .. 65535.
    address : str
        Address to listen on (default the local machine only).
    """
    from bokeh.application import Application
    from bokeh.application.handlers.function import FunctionHandler
    from bokeh.server.server import Server

    from ..model import sets
    from .design import check_design_set
    from .page import build_document

    port = integer(port, "port", lo=1, hi=65535)
    if not isinstance(address, str) or not address.strip():  # Bokeh's ValueError before
        raise LspumpError(
            f"address must be a host name or IP address text, got {address!r}",
            argument="address",
            value=address,
        )
    base = sets.load(name)  # a bad name fails here, before any socket is opened
    check_design_set(base, name)
    app = Application(FunctionHandler(partial(build_document, name=name)))
    origins = [f"{address}:{port}", f"localhost:{port}", f"127.0.0.1:{port}"]
    try:
        server = Server(
            {"/": app}, port=port, address=address, allow_websocket_origin=origins, num_procs=1
        )
    except OSError as e:
        raise LspumpError(f"cannot listen on {address}:{port}: {e.strerror or e}") from None
    return server


def serve(
    name: str = "thesis",
    port: int = 5006,
    address: str = "127.0.0.1",
    *,
    open_browser: bool = False,
    on_start=None,
) -> None:
    """Run the design page until interrupted (Ctrl+C). ``on_start(url)`` is called once the
    server listens.

    Parameters
    ----------
    name : str
        The parameter set the page starts with (a motor-load set).
    port : int
        TCP port, 1 .. 65535.
    address : str
        Address to listen on (default the local machine only).
    open_browser : bool
        Open the page in the default browser.
    on_start : callable, optional
        ``on_start(url)`` once the server listens.
    """
    server = make_server(name, port, address)
    server.start()
    url = f"http://{address}:{port}/"
    if on_start is not None:
        on_start(url)
    if open_browser:
        server.io_loop.add_callback(server.show, "/")
    try:
        server.io_loop.start()
    except KeyboardInterrupt:
        pass
    finally:  # also on SIGTERM (the CLI turns it into SystemExit)
        server.stop()
        from .page import shutdown_pool

        shutdown_pool()
