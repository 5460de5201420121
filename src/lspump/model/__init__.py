"""The model stage: parameters (cited TOML sets, SI dataclass), the components of an LS system
(the thesis's pump, FCV and motor, and an engineer's circuit) and their assembly, the equations
of Ch. 3 (Eqs. 4-22) with their exact derivatives, the static relations, and the model inputs."""

from .equations import (
    INPUT_NAMES,
    OUTPUT_NAMES,
    STATE_LABELS,
    STATE_SCALE,
    STATE_UNITS,
    initial_state,
    jacobian,
    rhs,
    state_names,
)
from .inputs import Inputs, Signal
from .parameters import Parameters, parameter_info
from .sets import ParameterSet, list_sets, load, load_set
from .statics import derive_y_p
from .system import Circuit, ComponentSpec, System, system_for

__all__ = [
    "Parameters",
    "ParameterSet",
    "load",
    "load_set",
    "list_sets",
    "parameter_info",
    "derive_y_p",
    "Circuit",
    "ComponentSpec",
    "System",
    "system_for",
    "Inputs",
    "Signal",
    "rhs",
    "jacobian",
    "initial_state",
    "state_names",
    "STATE_NAMES",
    "STATE_UNITS",
    "STATE_LABELS",
    "STATE_SCALE",
    "OUTPUT_NAMES",
    "INPUT_NAMES",
]

STATE_NAMES = ("x1", "x2", "x3", "x4", "x5", "x6", "x7", "x8")
