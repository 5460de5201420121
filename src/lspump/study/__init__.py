"""The study stage: the thesis's Ch. 6 scenarios as one chain (operating point, both saturation
cases, describing functions, verification by simulation, what the thesis reports)."""

from .scenarios import SCENARIOS, THESIS, Study, run_study

__all__ = ["run_study", "Study", "SCENARIOS", "THESIS"]
