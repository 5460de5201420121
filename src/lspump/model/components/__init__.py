"""Components of LS systems (docs/components.md): the thesis's pump, FCV, motor and test-bed
pressure (:mod:`.thesis`), and the components of an engineer's circuit. Importing this package
registers every built-in type with :func:`lspump.model.system.register`."""

from .base import Component, InputSpec, OptionSpec, ParamSpec, StateSpec, SurfaceSpec, register
from .cylinder import Cylinder
from .lines import Hose, LsLine, Relief
from .thesis import Fcv, Motor, PressureSource, Pump
from .valves import PressureCutoff, Section, Shuttle

for _cls in (
    Pump,
    Fcv,
    Motor,
    PressureSource,
    LsLine,
    Hose,
    Relief,
    PressureCutoff,
    Section,
    Shuttle,
    Cylinder,
):
    register(_cls)

__all__ = [
    "Component",
    "StateSpec",
    "ParamSpec",
    "InputSpec",
    "OptionSpec",
    "SurfaceSpec",
    "Pump",
    "Fcv",
    "Motor",
    "PressureSource",
    "LsLine",
    "Hose",
    "Relief",
    "PressureCutoff",
    "Section",
    "Shuttle",
    "Cylinder",
]
