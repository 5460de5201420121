"""Model order reduction and the analyses it enables (thesis Ch. 8 items 2, 3 and 5;
lspump extensions): linear reduction of G(s) (balanced and modal truncation), nonlinear
reduction by singular perturbation, Routh-Hurwitz conditions in closed form, the phase plane
of a second-order reduction, and root loci with continuous mode tracking."""

from .linear import LinearReduction, hankel_singular_values, reduce_linear, reduce_loop
from .nonlinear import ReducedModel, default_slow_states, singular_perturbation
from .phase_plane import PhasePlane, phase_plane
from .rlocus import RootLocus, root_locus
from .routh import RouthHurwitz, routh_hurwitz
from .study import NonlinearReduction, compare_reduction

__all__ = [
    "LinearReduction",
    "hankel_singular_values",
    "reduce_loop",
    "reduce_linear",
    "ReducedModel",
    "default_slow_states",
    "singular_perturbation",
    "PhasePlane",
    "phase_plane",
    "RootLocus",
    "root_locus",
    "RouthHurwitz",
    "routh_hurwitz",
    "NonlinearReduction",
    "compare_reduction",
]
