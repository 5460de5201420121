"""The stability stage: loop breaking (G(s), Eq. 32), describing functions (Eq. 29, App. A),
their limit-cycle predictions and verdicts, verification by simulation, and design sweeps."""

from .describing import (
    DeadZone,
    DescribingFunctionAnalysis,
    Intersection,
    Saturation,
    StaticNonlinearity,
    analyze,
    saturation_for,
)
from .loop import LoopTransfer, loop_transfer
from .sensitivity import EigenSensitivity, eigen_sensitivity
from .sweeps import SweepResult, sweep
from .verification import LinearComparison, Verification, compare_linear_nonlinear, verify

__all__ = [
    "loop_transfer",
    "LoopTransfer",
    "analyze",
    "saturation_for",
    "Saturation",
    "DeadZone",
    "StaticNonlinearity",
    "Intersection",
    "DescribingFunctionAnalysis",
    "verify",
    "Verification",
    "compare_linear_nonlinear",
    "LinearComparison",
    "sweep",
    "SweepResult",
    "eigen_sensitivity",
    "EigenSensitivity",
]
