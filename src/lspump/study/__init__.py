"""The study stage: the thesis's Ch. 6 scenarios as one chain (operating point, both saturation
cases, describing functions, verification by simulation, what the thesis reports)."""

# (the scoreboard function is ``lspump.scoreboard`` or ``lspump.study.scoreboard.scoreboard``:
# not re-exported here, where its name would hide the submodule of the same name)
from .bifurcation import BifurcationStudy, bifurcation_study
from .scenarios import SCENARIOS, THESIS, Study, run_study
from .scoreboard import Scoreboard

__all__ = [
    "run_study",
    "Study",
    "SCENARIOS",
    "THESIS",
    "Scoreboard",
    "bifurcation_study",
    "BifurcationStudy",
]
