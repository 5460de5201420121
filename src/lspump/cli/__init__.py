"""The ``lspump`` command line: one module per command group (``params``, ``simulate`` with
``trim`` and ``linearize``, ``analysis`` with ``df``, ``study`` and ``sweep``, ``testbed`` with
``validate`` and ``calibrate``); :mod:`lspump.cli.app` assembles them."""

from .app import app, main

__all__ = ["app", "main"]

# the thesis's future work (Ch. 8; docs/future-work.md)
from . import future as _future  # noqa: E402

app.command("reduce")(_future.reduce_cmd)
app.command("routh")(_future.routh_cmd)
app.command("phase-plane")(_future.phase_plane_cmd)
app.command("rlocus")(_future.rlocus_cmd)
