"""The solve stage: the solver object, simulation (native CVODES driver, CasADi's CVODES,
SciPy reference), equilibria (trim) and exact linearization."""

from .linearization import Linearization, appendix_b_jacobian, jacobian_comparison, linearize
from .operating_point import OperatingPoint, trim
from .simulation import SimulationResult, simulate
from .solver import Solver

__all__ = [
    "Solver",
    "simulate",
    "SimulationResult",
    "trim",
    "OperatingPoint",
    "linearize",
    "Linearization",
    "appendix_b_jacobian",
    "jacobian_comparison",
]
