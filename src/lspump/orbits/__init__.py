"""The orbits stage: exact periodic orbits of the full nonlinear model (multiple shooting on
CVODES sensitivities with saltation at the stops), Floquet multipliers, continuation of
equilibria and cycles with bifurcation detection, Hopf criticality, harmonic balance."""

# (the continuation function is ``lspump.continuation`` or
# ``lspump.orbits.continuation.continuation``: not re-exported here, where its name would hide
# the submodule of the same name)
from .continuation import ContinuationResult, continue_orbit
from .harmonic_balance import HarmonicBalanceResult, hb_convergence
from .shooting import OrbitGuess, PeriodicOrbit, find_orbit, guess_from_simulation, shoot
from .system import OdeSystem, pump_system

__all__ = [
    "find_orbit",
    "shoot",
    "guess_from_simulation",
    "OrbitGuess",
    "PeriodicOrbit",
    "OdeSystem",
    "pump_system",
    "continue_orbit",
    "ContinuationResult",
    "hb_convergence",
    "HarmonicBalanceResult",
]
