"""lspump: modeling, simulation and stability analysis of hydraulic load-sensing pumps.

The pipeline, one stage per subpackage (lower stages never import higher ones):

=================  =====================================================================
``lspump.model``    parameters (cited TOML sets, SI dataclass), equations (Eqs. 4-22), inputs
``lspump.solve``    the solver object, simulation, equilibria (trim), linearization
``lspump.stability`` loop breaking G(s), describing functions, verification, sweeps
``lspump.testbed``  test-bed data, validation (Eq. 25, Table 3), calibration
``lspump.orbits``   exact periodic orbits (shooting, Floquet), continuation, harmonic balance
``lspump.study``    the thesis's Ch. 6 scenarios as one chain, the DF scored against orbits,
                    bifurcation diagrams with DF and simulation overlays
``lspump.report``   self-contained HTML reports
``lspump.cli``      the ``lspump`` command
=================  =====================================================================

The names below are importable from ``lspump`` directly (loaded on first use)::

    import lspump
    p = lspump.load("thesis-scenario2")
    res = lspump.simulate(p, t_end=2.0, solver=lspump.Solver(rtol=1e-8))
    op = lspump.trim(p)
"""

from __future__ import annotations

import importlib

from ._version import __version__

_EXPORTS = {
    # model
    "Parameters": "lspump.model.parameters",
    "ParameterSet": "lspump.model.sets",
    "load": "lspump.model.sets",
    "load_set": "lspump.model.sets",
    "list_sets": "lspump.model.sets",
    "Inputs": "lspump.model.inputs",
    "Signal": "lspump.model.inputs",
    # solve
    "Solver": "lspump.solve.solver",
    "simulate": "lspump.solve.simulation",
    "SimulationResult": "lspump.solve.simulation",
    "trim": "lspump.solve.operating_point",
    "OperatingPoint": "lspump.solve.operating_point",
    "linearize": "lspump.solve.linearization",
    "Linearization": "lspump.solve.linearization",
    # stability
    "loop_transfer": "lspump.stability.loop",
    "LoopTransfer": "lspump.stability.loop",
    "analyze": "lspump.stability.describing",
    "saturation_for": "lspump.stability.describing",
    "Saturation": "lspump.stability.describing",
    "DeadZone": "lspump.stability.describing",
    "StaticNonlinearity": "lspump.stability.describing",
    "DescribingFunctionAnalysis": "lspump.stability.describing",
    "verify": "lspump.stability.verification",
    "Verification": "lspump.stability.verification",
    "compare_linear_nonlinear": "lspump.stability.verification",
    "sweep": "lspump.stability.sweeps",
    "SweepResult": "lspump.stability.sweeps",
    # testbed
    "TestData": "lspump.testbed.data",
    "load_test_data": "lspump.testbed.data",
    "simulate_test": "lspump.testbed.simulation",
    "validate": "lspump.testbed.metrics",
    "ValidationResult": "lspump.testbed.metrics",
    "calibrate": "lspump.testbed.calibration",
    "CalibrationResult": "lspump.testbed.calibration",
    "make_synthetic": "lspump.testbed.synthetic",
    "synthetic_path": "lspump.testbed.synthetic",
    # orbits
    "find_orbit": "lspump.orbits.shooting",
    "shoot": "lspump.orbits.shooting",
    "PeriodicOrbit": "lspump.orbits.shooting",
    "OrbitGuess": "lspump.orbits.shooting",
    "continuation": "lspump.orbits.continuation",
    "ContinuationResult": "lspump.orbits.continuation",
    "harmonic_balance": "lspump.orbits.harmonic_balance",
    "hb_convergence": "lspump.orbits.harmonic_balance",
    # study and report
    "run_study": "lspump.study.scenarios",
    "Study": "lspump.study.scenarios",
    "scoreboard": "lspump.study.scoreboard",
    "Scoreboard": "lspump.study.scoreboard",
    "bifurcation_study": "lspump.study.bifurcation",
    "BifurcationStudy": "lspump.study.bifurcation",
    "write_report": "lspump.report.study",
    "write_validation_report": "lspump.report.validation",
    # errors
    "LspumpError": "lspump.errors",
    "SolverError": "lspump.errors",
    "NoEquilibriumError": "lspump.errors",
    "NoCycleError": "lspump.errors",
    "LspumpWarning": "lspump.errors",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str):
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module 'lspump' has no attribute {name!r}")
    value = getattr(importlib.import_module(mod), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
