"""The solver object: which integrator, with which tolerances and limits.

Every entry point that integrates the model (simulation, test-bed simulation, validation,
calibration, verification, sweeps, studies, periodic orbits) takes ``solver=Solver(...)``::

    from lspump import Solver, simulate
    simulate(p, solver=Solver(rtol=1e-8, atol=1e-8))
    simulate(p, solver=Solver.reference())           # SciPy BDF, plain-Python RHS, 1e-9

Integrators:

``"native"``
    SUNDIALS CVODES (BDF, Newton) driven by lspump's own small C driver on the model compiled
    to C by CasADi, exact AD Jacobian, states scaled to O(1), and CVODES's *stability limit
    detection* (BDF orders 3-5 are unstable for the lightly damped spool and pressure modes;
    see :mod:`lspump.solve.native`). Needs a C compiler; compiled once per machine and cached.
``"casadi"``
    The same CVODES through CasADi's interface: no compiler needed, 3-6x slower, and no
    stability limit detection (a spurious tolerance-level spool oscillation can appear once a
    run has settled).
``"reference"``
    SciPy ``solve_ivp`` BDF on the plain-Python right-hand side at tight tolerance: an
    independent integrator and evaluator for checking the others, 100-1000x slower.
``"auto"`` (default)
    ``"native"`` where it is available, else ``"casadi"``.

Where the requested integrator is not available the slower one is used, the reason is recorded
in the result (``result.solver["fallback"]``) and a
:class:`~lspump.errors.SolverFallbackWarning` is raised: never silently.

Tolerances act on the *scaled* states (``x / STATE_SCALE``, :mod:`lspump.model.equations`).
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
from typing import Any

from .. import _check
from ..errors import ArgumentError, LspumpTypeError, SolverFallbackWarning

__all__ = ["Solver", "INTEGRATORS", "as_solver"]

INTEGRATORS = ("auto", "native", "casadi", "reference")


@dataclass(frozen=True)
class Solver:
    """Integrator choice and its options.

    Parameters
    ----------
    integrator : {"auto", "native", "casadi", "reference"}
        See the module docstring.
    rtol, atol : float
        Relative and absolute tolerance on the scaled states, in [1e-14, 0.1].
    max_steps : int
        Step budget of one integration; exceeding it is a :class:`~lspump.errors.SolverError`.
    stald : bool
        CVODES stability limit detection (native integrator only).
    max_order : int
        Highest BDF order, 1..5 (CVODES integrators).
    """

    integrator: str = "auto"
    rtol: float = 1e-6
    atol: float = 1e-6
    max_steps: int = 10_000_000
    stald: bool = True
    max_order: int = 5

    def __post_init__(self) -> None:
        try:
            _check.choice(self.integrator, "integrator", INTEGRATORS)
            for name in ("rtol", "atol"):
                v = _check.real(getattr(self, name), name, lo=1e-14, hi=0.1)
                object.__setattr__(self, name, v)
            for name, lo, hi in (("max_steps", 1, 10**12), ("max_order", 1, 5)):
                object.__setattr__(
                    self, name, _check.integer(getattr(self, name), name, lo=lo, hi=hi)
                )
            object.__setattr__(self, "stald", _check.boolean(self.stald, "stald"))
        except ArgumentError as e:  # the same error, said to be a solver setting
            raise type(e)(
                f"solver {e}", argument=e.argument, value=e.value, valid=e.valid
            ) from None

    @classmethod
    def reference(cls, rtol: float = 1e-9, atol: float = 1e-9) -> "Solver":
        """The reference integrator at its default tight tolerance.

        Parameters
        ----------
        rtol, atol : float
            Relative and absolute tolerance on the scaled states [-], in [1e-14, 0.1].
        """
        return cls("reference", rtol, atol)

    def replace(self, **changes: Any) -> "Solver":
        """A copy with ``changes`` (validated again).

        Parameters
        ----------
        **changes
            Fields of :class:`Solver` (``integrator``, ``rtol``, ``atol``, ...) and their new values.
        """
        return dataclasses.replace(self, **changes)

    def resolve(self) -> tuple[str, str | None]:
        """The integrator that will run here and, for a fallback, why (else ``None``)."""
        if self.integrator in ("casadi", "reference"):
            return self.integrator, None
        from .native import unavailable_reason

        why = unavailable_reason()
        if why is None:
            return "native", None
        return (
            "casadi",
            f"native CVODES driver not available ({why}); using CasADi's CVODES "
            "interface (slower, no stability limit detection)",
        )

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def as_solver(solver: Solver | None, default: Solver | None = None) -> Solver:
    """``solver``, or ``default`` (or ``Solver()``) when it is ``None``; a clear error for
    anything else.

    Parameters
    ----------
    solver : Solver or None
        The solver given.
    default : Solver, optional
        The solver used for ``None``; default ``Solver()``.
    """
    if solver is None:
        return default or Solver()
    if not isinstance(solver, Solver):
        raise LspumpTypeError(
            f"solver must be a lspump Solver (lspump.Solver(rtol=...)), got {type(solver).__name__}"
        )
    return solver


def warn_fallback(reason: str) -> None:
    """Raise the fallback warning (the caller also records the reason in its result)."""
    warnings.warn(SolverFallbackWarning(reason), stacklevel=3)
