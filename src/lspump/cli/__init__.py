"""The ``lspump`` command line: one module per command group (``params``, ``simulate`` with
``trim`` and ``linearize``, ``analysis`` with ``df``, ``study`` and ``sweep``, ``testbed`` with
``validate`` and ``calibrate``); :mod:`lspump.cli.app` assembles them."""

from .app import app, main

__all__ = ["app", "main"]
