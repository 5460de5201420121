"""Exceptions raised by lspump.

Every error a user can cause (bad parameter, bad file, bad unit, a solver that fails) is an
:class:`LspumpError` with a message that names the problem; the CLI turns it into one line on
stderr and exit status 2.
"""


class LspumpError(ValueError):
    """A user-facing error: bad input or a computation that could not be completed."""


class SolverError(LspumpError):
    """A numerical solver (integrator, Newton) failed; the message says where and why."""


class NoEquilibriumError(LspumpError):
    """No equilibrium exists inside the physical limits for this parameter set."""
