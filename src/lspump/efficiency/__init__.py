"""The efficiency stage (lspump extension, Ch. 8 item 6): work cycles in TOML, power and
energy accounting of a simulation built on :func:`lspump.model.equations.flow_breakdown`,
dynamic efficiency over a cycle with a closing energy balance."""

from .accounting import EnergyAccount, account, power_series
from .cycle import Phase, WorkCycle, load_cycle, parse_cycle
from .run import CycleEfficiency, cycle_efficiency

__all__ = [
    "WorkCycle",
    "Phase",
    "load_cycle",
    "parse_cycle",
    "account",
    "power_series",
    "EnergyAccount",
    "CycleEfficiency",
    "cycle_efficiency",
]
