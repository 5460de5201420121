"""The test-bed stage (Ch. 4.1): data files and their checks, the test-bed simulation driven by
the measured load pressure, the Eq. 25 metrics and Table 3, test-input profiles, a synthetic
benchmark run, and least-squares calibration."""

from .calibration import CalibrationResult, calibrate
from .data import TestData, load_test_data, save_test_data
from .metrics import ValidationResult, table3, validate
from .profiles import make_test_inputs
from .simulation import TestSimulation, simulate_test
from .synthetic import make_synthetic, synthetic_path

__all__ = [
    "TestData",
    "load_test_data",
    "save_test_data",
    "TestSimulation",
    "simulate_test",
    "ValidationResult",
    "validate",
    "table3",
    "make_test_inputs",
    "make_synthetic",
    "synthetic_path",
    "CalibrationResult",
    "calibrate",
]
