"""What a component of an LS system is: its states, parameters, inputs, ports, equations,
switching surfaces and energy terms (the component model of docs/components.md).

A :class:`Component` is a class with declarations and two equation methods, evaluated in two
phases by :class:`~lspump.model.system.System` against the math back ends of
:mod:`lspump.model.equations` (plain floats, NumPy arrays, CasADi symbols):

1. :meth:`Component.flows`: every component puts the volumetric flows it passes into the
   hydraulic nodes it connects (``ctx.add_flow(node, q)``, q > 0 *into* the node) and the
   output signals it computes (``ctx.outputs``);
2. :meth:`Component.rates`: every component writes the time derivative of each of its states
   (``ctx.rates[state] = ...``); a component that owns a node's volume reads the flows the
   *other* components put into that node with ``ctx.external_inflow(node)``.

A node's pressure (``ctx.p(node)``) is a state of the component that owns the node's volume
(:meth:`Component.owned_nodes`), an algebraic expression of a component that defines it
(:meth:`Component.defined_nodes`: a pressure source, the LS shuttle network), or the tank
``"T"`` (the parameter ``P_tank``).

Components of the thesis's circuits (:mod:`lspump.model.components.thesis`) keep the thesis's
state names ``x1`` .. ``x8`` and read the constants of :data:`lspump.model.equations.CONSTANT_NAMES`
(``ctx.c``); every other component's states are named ``COMPONENT.STATE`` and its parameters
``COMPONENT.KEY`` (``ctx.k``: the component's own constants, by key).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Mapping

from ...errors import LspumpError

__all__ = [
    "StateSpec",
    "ParamSpec",
    "InputSpec",
    "OptionSpec",
    "SurfaceSpec",
    "Component",
    "Context",
    "ComponentSpec",
    "plus",
    "TANK",
    "COMPONENT_TYPES",
    "register",
]

#: The tank node: pressure ``P_tank`` (the pump's case pressure as well).
TANK = "T"


@dataclass(frozen=True)
class StateSpec:
    """One state of a component.

    Attributes
    ----------
    name : str
        The component's own name of the state (``"p"``, ``"x"``, ``"v"``); the system's name is
        ``COMPONENT.NAME`` (the thesis components give the full name ``x1`` .. ``x8``).
    unit : str
        SI unit.
    scale : float
        Typical magnitude [unit]: integrators and Newton solves work on state / scale.
    label : str
        What the state is, in words.
    drift : bool
        A position that may move at an operating point (see the attribute's comment).
    """

    name: str
    unit: str
    scale: float
    label: str
    #: A position that may keep moving at an operating point (a cylinder's stroke): the trim
    #: holds it at its given value (its rate is not a residual) and the linearization treats
    #: it as a parameter.
    drift: bool = False


@dataclass(frozen=True)
class ParamSpec:
    """One parameter of a component, with its unit, ranges and source.

    Attributes
    ----------
    key : str
        The key in system files (``nozzle_diameter``); ``COMPONENT.KEY`` in ``--set``.
    unit : str
        SI unit (``-`` dimensionless).
    description : str
        What it is.
    physical : (float, float)
        Outside this range the value is meaningless: rejected.
    typical : (float, float)
        Outside this range the value is accepted and reported.
    default : float or None
        ``None``: required in every system file.
    source : str
        Where the default (or the equation using it) comes from.
    lo_open : bool
        The physical lower bound itself is excluded (strictly positive quantities).
    integer : bool
        A whole number.
    """

    key: str
    unit: str
    description: str
    physical: tuple[float, float]
    typical: tuple[float, float]
    default: float | None = None
    source: str = ""
    lo_open: bool = False
    integer: bool = False

    def range_text(self, which: str = "physical") -> str:
        lo, hi = getattr(self, which)
        u = f" {self.unit}" if self.unit and self.unit != "-" else ""
        if self.lo_open and lo == 0 and which == "physical":
            return f"> 0 and <= {hi:g}{u}"
        return f"{lo:g} .. {hi:g}{u}"

    def contains(self, v: float, which: str = "physical") -> bool:
        lo, hi = getattr(self, which)
        low_ok = v > lo if (self.lo_open and which == "physical") else v >= lo
        return low_ok and v <= hi


@dataclass(frozen=True)
class InputSpec:
    """One input signal of a component (a time series in simulations).

    Attributes
    ----------
    name : str
        The component's name of the input (``"area"``, ``"force"``); the system's name is
        ``COMPONENT.NAME`` (the thesis components give ``A_o``, ``omega_p``, ``p_load``).
    unit : str
        SI unit.
    description : str
        What it is.
    default_key : str
        The component parameter whose value is the input's constant default (``""``: 0).
    limits : (float, float)
        Valid values [unit].
    """

    name: str
    unit: str
    description: str
    default_key: str = ""
    limits: tuple[float, float] = (-math.inf, math.inf)


@dataclass(frozen=True)
class OptionSpec:
    """A structural option of a component (it changes the equations, not only values): a
    number of segments, a compensator kind, whether a lag is modelled.

    Attributes
    ----------
    key : str
        The key in system files.
    default : Any
        Default value.
    choices : tuple or None
        The allowed values (texts or booleans); ``None`` with an integer default: a whole number
        in ``int_range``.
    int_range : (int, int)
        Valid range of an integer option.
    description : str
        What it changes.
    """

    key: str
    default: Any
    choices: tuple | None = None
    int_range: tuple[int, int] = (1, 64)
    description: str = ""


@dataclass(frozen=True)
class SurfaceSpec:
    """A switching surface ``state = level`` across which the right-hand side is kinked or
    discontinuous (an end stop, a valve branch), for saltation, contact fractions and grazing.

    Attributes
    ----------
    state : str
        The component's name of the state (``"x"``), or the full name for thesis components.
    name : str
        The surface's name (``"x4=x_null"``, ``"boom.x=0"``).
    level : float
        A constant level [unit of the state], used when ``level_constant`` is empty.
    level_constant : str
        A constant's name whose value is the level (legacy constant or ``COMPONENT.KEY``).
    contact : str
        The name of the contact region (``"spool_low"``), or ``""``.
    side : str
        ``"below"`` or ``"above"``: the side of the surface on which the contact holds.
    """

    state: str
    name: str
    level: float = 0.0
    level_constant: str = ""
    contact: str = ""
    side: str = "below"


class Context:
    """What a component's equations see (:meth:`Component.flows`, :meth:`Component.rates`).

    Attributes
    ----------
    ops : namespace
        The math back end.
    c : namespace
        The legacy constants (:data:`lspump.model.equations.CONSTANT_NAMES`) by name.
    k : namespace
        The current component's own constants by key (set by the system before each call).
    x : dict
        ``{state name: value}`` of the current component (its own names, not prefixed).
    u : dict
        ``{input name: value}`` of the system (full names).
    rates : dict
        ``{own state name: derivative}``, written by :meth:`Component.rates`.
    outputs : dict
        Output signals and internal terms (full names), written by any phase.
    """

    def __init__(self, ops, c, u: dict, pressures: dict, states: dict, consts: dict):
        self.ops = ops
        self.c = c
        self.u = u
        self.outputs: dict[str, Any] = {}
        self._pressure = pressures  # node -> expression (filled by the system)
        self._states = states  # component name -> {own state: value}
        self._consts = consts  # component name -> namespace of own constants
        self._flows: dict[str, list[tuple[str, Any]]] = {}
        self._rates: dict[str, dict[str, Any]] = {}
        self._scratch: dict[str, dict[str, Any]] = {}
        self.component: Component | None = None

    # -- set by the system around each call
    def _enter(self, comp: "Component") -> None:
        self.component = comp
        self.x = self._states.get(comp.name, {})
        self.k = self._consts.get(comp.name)
        self.rates = self._rates.setdefault(comp.name, {})
        self.s = self._scratch.setdefault(comp.name, {})  # kept from phase 1 to phase 2

    def p(self, node: str):
        """Pressure of ``node`` [Pa]."""
        try:
            return self._pressure[node]
        except KeyError:
            raise LspumpError(
                f"component {self.component.name if self.component else '?'}: node {node!r} "
                "has no pressure (no component owns or defines it)"
            ) from None

    def define(self, node: str, value) -> None:
        """Define an algebraic node pressure (phase 0, :meth:`Component.defined_nodes`)."""
        self._pressure[node] = value

    def add_flow(self, node: str, q, source: str | None = None) -> None:
        """Put the flow ``q`` [m³/s] *into* ``node`` (negative: out of it).

        Parameters
        ----------
        node : str
            The node.
        q : value
            The flow into the node [m³/s].
        source : str, optional
            Who puts it there, for :meth:`external_inflow` (default the current component; a
            composite names its parts: a section's valve part is ``"NAME/valve"``, so that its
            own load part sees the valve's flow as external).
        """
        who = source if source is not None else self.component.name  # type: ignore[union-attr]
        self._flows.setdefault(node, []).append((who, q))

    def external_inflow(self, node: str):
        """Sum of the flows the other components put into ``node`` [m³/s], in the order the
        components come in the system, or ``None`` when none does."""
        me = self.component.name if self.component else None
        terms = [q for who, q in self._flows.get(node, ()) if who != me]
        if not terms:
            return None
        total = terms[0]
        for q in terms[1:]:
            total = total + q
        return total

    def inflow(self, node: str):
        """Sum of every flow into ``node`` [m³/s] (all components, own included), 0 if none."""
        terms = [q for _, q in self._flows.get(node, ())]
        if not terms:
            return 0.0
        total = terms[0]
        for q in terms[1:]:
            total = total + q
        return total


#: ``{type name: Component subclass}`` of every registered component type.
COMPONENT_TYPES: dict[str, type["Component"]] = {}


def register(cls):
    """Register a component class under its ``type`` (a class decorator)."""
    if not cls.type:
        raise TypeError(f"{cls.__name__} has no type name")
    COMPONENT_TYPES[cls.type] = cls
    return cls


def plus(a, b):
    """``a + b``, or ``a`` when ``b`` is ``None`` (no external flow: the expression is then the
    same as without the node's neighbours, bit for bit)."""
    return a if b is None else a + b


class Component:
    """Base class of a component. Subclasses declare the class attributes and implement
    :meth:`flows` and :meth:`rates`; the instance holds the component's name, its structural
    options and its port-to-node wiring.

    Class attributes
    ----------------
    type : str
        The type name in system files (``"ls_line"``).
    description : str
        One line.
    parameters : tuple of ParamSpec
        The component's own parameters (values live in the system's constants).
    options : tuple of OptionSpec
        Structural options.
    port_names : tuple of str
        The hydraulic ports, wired to nodes by the system (``{"a": "LSH", "b": "LS"}``).
    legacy : bool
        A thesis component: states, inputs and constants keep the thesis's names (an instance
        may decide otherwise, :meth:`is_legacy`).
    references : str
        The sources of the equations (docs/components.md).
    """

    type: ClassVar[str] = ""
    description: ClassVar[str] = ""
    parameters: ClassVar[tuple[ParamSpec, ...]] = ()
    options: ClassVar[tuple[OptionSpec, ...]] = ()
    port_names: ClassVar[tuple[str, ...]] = ()
    legacy: bool = False  # class default; an instance may decide (is_legacy)
    #: A consumer (motor, cylinder, pressure load): the energy account books the power it
    #: takes at its ports as output, and the trim estimates its node at the load pressure.
    is_load: ClassVar[bool] = False
    references: ClassVar[str] = ""

    def __init__(self, name: str, options: Mapping[str, Any], ports: Mapping[str, str]):
        self.name = name
        unknown = sorted(set(options) - {o.key for o in self.options})
        if unknown:
            raise LspumpError(
                f"component {name} ({self.type}) has no option {unknown[0]!r}; its options: "
                f"{', '.join(o.key for o in self.options) or 'none'}",
                argument=f"{name}.{unknown[0]}",
            )
        self.opt = {o.key: options.get(o.key, o.default) for o in self.options}
        for o in self.options:
            v = self.opt[o.key]
            if o.choices is not None and v not in o.choices:
                raise LspumpError(
                    f"component {name} ({self.type}): option {o.key} = {v!r} is not one of "
                    f"{', '.join(map(repr, o.choices))}",
                    argument=f"{name}.{o.key}",
                    value=v,
                    valid=", ".join(map(str, o.choices)),
                )
            if o.choices is None and isinstance(o.default, int) and not isinstance(o.default, bool):
                lo, hi = o.int_range
                if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                    raise LspumpError(
                        f"component {name} ({self.type}): option {o.key} = {v!r} must be a "
                        f"whole number in {lo} .. {hi}",
                        argument=f"{name}.{o.key}",
                        value=v,
                        valid=f"{lo} .. {hi}",
                    )
        self.ports = {p: ports.get(p, "") for p in self.port_names}
        #: thesis naming for this instance (states, inputs and constants as in the thesis)
        self.legacy = self.is_legacy()

    def is_legacy(self) -> bool:
        """Whether this instance keeps the thesis's names (class default ``legacy``)."""
        return type(self).legacy

    # ---------------------------------------------------------------- declarations
    def states(self) -> tuple[StateSpec, ...]:
        """The component's states (may depend on the options: hose segments)."""
        return ()

    def inputs(self) -> tuple[InputSpec, ...]:
        """The component's input signals."""
        return ()

    def owned_nodes(self) -> dict[str, str]:
        """``{node: own state name}``: the nodes whose pressure is one of this component's states."""
        return {}

    def defined_nodes(self, ctx: Context) -> None:
        """Phase 0: define algebraic node pressures with ``ctx.define(node, value)``."""

    def surfaces(self) -> tuple[SurfaceSpec, ...]:
        """Switching surfaces of the component's states."""
        return ()

    def loop_breaks(self) -> dict[str, tuple[str, tuple[str, ...]]]:
        """The saturations at which the loop may be broken for G(s) and describing functions:
        ``{case: (saturated own state, own rows routed into B)}`` (the pump: ``"actuator"``
        at x6, ``"spool"`` at x4, reconciliation R7). Default: none."""
        return {}

    def initial(self, k: Mapping[str, float], c: Mapping[str, float]) -> dict[str, float]:
        """Initial state ``{own state: value}`` (``k`` own constants, ``c`` legacy constants);
        default zero for every state."""
        return {}

    def check_values(self, k: Mapping[str, float]) -> None:
        """Check the component's values together (a combination the single ranges cannot see:
        a segmented line without its length); raise an LspumpError naming ``NAME.KEY``.
        Called when a circuit is validated. Default: nothing to check.

        Parameters
        ----------
        k : mapping of str to float
            The component's own values ``{key: value}`` [SI].
        """

    def guess(self, k: Mapping[str, float], c: Mapping[str, float], p: Mapping[str, float]):
        """A starting point for the operating-point (trim) Newton solve: ``{own state: value}``
        given the node pressures ``p`` (``{node: Pa}``) that the system estimated (the pump's
        discharge pressure, the load pressures). Default: :meth:`initial`."""
        return self.initial(k, c)

    def state_name(self, own: str) -> str:
        """The system's name of an own state (``COMPONENT.STATE``; thesis components: as is)."""
        return own if self.legacy else f"{self.name}.{own}"

    def input_name(self, own: str) -> str:
        """The system's name of an own input."""
        return own if self.legacy else f"{self.name}.{own}"

    # ---------------------------------------------------------------- equations
    def flows(self, ctx: Context) -> None:
        """Phase 1: put flows into nodes and compute output signals."""

    def rates(self, ctx: Context) -> None:
        """Phase 2: write ``ctx.rates[own state]`` for every state."""

    def power(self, ctx: Context) -> dict[str, Any]:
        """Energy terms [W] of the component at the current point: ``{"stored": dE/dt,
        "loss": dissipated power >= 0, "supplied": power put in by inputs, ...}`` plus any
        named parts (``"loss.nozzle"``); the balance ``supplied + Σ (p q) at ports =
        stored + loss`` is tested per component. Default: nothing."""
        return {}


@dataclass(frozen=True)
class ComponentSpec:
    """One component of a :class:`~lspump.model.system.Circuit`: type, name, structural
    options, port wiring (structure) and parameter values [SI] (not structure).

    Attributes
    ----------
    type : str
        Registered component type.
    name : str
        Unique name in the circuit.
    options : tuple of (str, Any)
        Structural options, sorted by key.
    ports : tuple of (str, str)
        ``(port, node)`` pairs.
    values : tuple of (str, float)
        Parameter values [SI], in the component's parameter order.
    """

    type: str
    name: str
    options: tuple = ()
    ports: tuple = ()
    values: tuple = field(default=(), compare=True)

    @property
    def structure(self) -> tuple:
        return (self.type, self.name, self.options, self.ports)

    def value(self, key: str) -> float:
        """The value of parameter ``key`` [SI] (KeyError if absent).

        Parameters
        ----------
        key : str
            A parameter key of the component.
        """
        for k, v in self.values:
            if k == key:
                return v
        raise KeyError(key)
