"""LS systems assembled from components: the circuit (what is connected to what, with which
values) and the system compiled from its structure (state layout, inputs, constants,
equations, switching surfaces).

A :class:`Circuit` is data: a tuple of :class:`~lspump.model.components.base.ComponentSpec`
(type, name, structural options, port-to-node wiring, parameter values [SI]). It rides on
:class:`~lspump.model.parameters.Parameters` (``Parameters.circuit``; ``None`` is the named
set's own thesis circuit, :data:`THESIS_CIRCUITS`), so that every analysis that takes a
parameter set runs on any system.

A :class:`System` is the structure compiled: one per :attr:`Circuit.structure` (values are
constants, so one compiled model serves a sweep over any component parameter). Analyses ask it
for states by name (:meth:`System.index`), their units and scales, the inputs, the switching
surfaces; they never assume a position.

Constants: the thesis's :data:`~lspump.model.equations.CONSTANT_NAMES` (the pump, its fluid,
the thesis's FCV and motor) first, then each non-thesis component's parameters as
``COMPONENT.KEY`` in circuit order. Inputs: ``A_o``, ``omega_p``, ``p_load`` first (every
system has them; a system without the thesis's FCV ignores ``A_o``), then each component's
inputs as ``COMPONENT.NAME``.
"""

from __future__ import annotations

import difflib
import hashlib
from dataclasses import dataclass
from functools import cached_property, lru_cache
from types import SimpleNamespace
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import LspumpError
from .components.base import (
    COMPONENT_TYPES,
    TANK,
    Component,
    ComponentSpec,
    Context,
    SurfaceSpec,
    register,
)
from .components.thesis import CONSTANT_NAMES

__all__ = [
    "Circuit",
    "ComponentSpec",
    "System",
    "Structure",
    "THESIS_CIRCUITS",
    "COMPONENT_TYPES",
    "register",
    "system_for",
    "LEGACY_INPUTS",
]

#: The inputs every system has, first in ``u`` (the thesis's Eq. 6 area, pump speed, test-bed
#: load pressure).
LEGACY_INPUTS = ("A_o", "omega_p", "p_load")


def _components_loaded() -> None:
    from . import components  # noqa: F401  (registers the built-in types)


class Structure(tuple):
    """The hashable structure of a circuit (types, names, options, wiring; no values): the key
    of the compiled model. ``tag`` is a short stable hash for file names."""

    @cached_property
    def tag(self) -> str:
        return "sys-" + hashlib.sha256(repr(tuple(self)).encode()).hexdigest()[:12]

    def __str__(self) -> str:  # used in messages and cache tags
        return self.tag


@dataclass(frozen=True)
class Circuit:
    """The components of an LS system and their values (frozen, picklable, saved with results).

    Attributes
    ----------
    components : tuple of ComponentSpec
        In evaluation order: the pump first.
    source : str
        Where it was read from (a system file), for messages and provenance.
    """

    components: tuple[ComponentSpec, ...]
    source: str = ""

    def __post_init__(self) -> None:
        comps = tuple(
            c if isinstance(c, ComponentSpec) else ComponentSpec(**_spec_fields(c))
            for c in self.components
        )
        object.__setattr__(self, "components", comps)

    @cached_property
    def structure(self) -> Structure:
        return Structure(c.structure for c in self.components)

    @property
    def system(self) -> "System":
        """The compiled structure (:class:`System`)."""
        return system_for(self.structure)

    def completed(self) -> "Circuit":
        """The circuit checked and complete: the structure built (wiring errors now), every
        component's values in its parameter order with the defaults filled in, each value in its
        physical range, unknown and missing required keys refused, and the component's own
        combined check (:meth:`~lspump.model.components.base.Component.check_values`)."""
        sysm = self.system
        out = []
        for spec in self.components:
            inst = sysm.component(spec.name)
            if inst.legacy:
                if spec.values:
                    raise _thesis_values(spec, spec.values[0][0])
                out.append(spec)
                continue
            specs = {p.key: p for p in inst.parameters}
            given = dict(spec.values)
            unknown = [k for k in given if k not in specs]
            if unknown:
                raise LspumpError(
                    f"component {spec.name} ({spec.type}) has no parameter {unknown[0]!r}"
                    f"{_hint(unknown[0], list(specs))}; its parameters: "
                    f"{', '.join(specs) or 'none'}",
                    argument=f"{spec.name}.{unknown[0]}",
                    valid=", ".join(specs),
                )
            vals = {}
            for key, ps in specs.items():
                if key in given:
                    vals[key] = check_value(ps, given[key], f"{spec.name}.{key}")
                elif ps.default is None:
                    raise LspumpError(
                        f"component {spec.name} ({spec.type}): the required parameter {key!r} "
                        f"({ps.description}, {ps.unit}) is missing",
                        argument=f"{spec.name}.{key}",
                    )
                else:
                    vals[key] = float(ps.default)
            inst.check_values(vals)
            out.append(
                ComponentSpec(spec.type, spec.name, spec.options, spec.ports, tuple(vals.items()))
            )
        return Circuit(tuple(out), self.source)

    def names(self) -> list[str]:
        return [c.name for c in self.components]

    def component(self, name: str) -> ComponentSpec:
        """The spec of the component ``name`` (KeyError if absent).

        Parameters
        ----------
        name : str
            A component's name.
        """
        for c in self.components:
            if c.name == name:
                return c
        raise KeyError(name)

    def values(self) -> dict[str, float]:
        """``{COMPONENT.KEY: value [SI]}`` of every component parameter."""
        return {f"{c.name}.{k}": v for c in self.components for k, v in c.values}

    def with_values(self, changes: Mapping[str, float]) -> "Circuit":
        """A copy with ``{COMPONENT.KEY: value [SI]}`` changed (each checked by the component's
        :class:`~lspump.model.components.base.ParamSpec`).

        Parameters
        ----------
        changes : mapping of str to float
            ``{COMPONENT.KEY: value}`` [SI unit of each key].
        """
        by_comp: dict[str, dict[str, float]] = {}
        for key, v in changes.items():
            comp, _, k = key.partition(".")
            by_comp.setdefault(comp, {})[k] = v
        unknown = [n for n in by_comp if n not in self.names()]
        if unknown:
            raise LspumpError(
                f"--set {unknown[0]}.{next(iter(by_comp[unknown[0]]))}: the system has no "
                f"component {unknown[0]!r}{_hint(unknown[0], self.names())}; its components: "
                f"{', '.join(self.names())}",
                argument=f"{unknown[0]}.{next(iter(by_comp[unknown[0]]))}",
                valid=", ".join(self.names()),
            )
        out = []
        for c in self.components:
            ch = by_comp.get(c.name)
            if not ch:
                out.append(c)
                continue
            inst = self.system.component(c.name)
            if inst.legacy:
                raise _thesis_values(c, next(iter(ch)))
            out.append(
                ComponentSpec(
                    c.type, c.name, c.options, c.ports, tuple({**dict(c.values), **ch}.items())
                )
            )
        return Circuit(tuple(out), self.source).completed()

    def to_dict(self) -> dict[str, Any]:
        """The circuit as plain data (JSON-safe): ``{source, components: [{type, name, options,
        ports, values}]}``."""
        return {
            "source": self.source,
            "components": [
                {
                    "type": c.type,
                    "name": c.name,
                    "options": {k: v for k, v in c.options},
                    "ports": {k: v for k, v in c.ports},
                    "values": {k: v for k, v in c.values},
                }
                for c in self.components
            ],
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Circuit":
        """The circuit :meth:`to_dict` wrote.

        Parameters
        ----------
        d : mapping
            ``{source, components}`` as written by :meth:`to_dict`.
        """
        return cls(
            tuple(ComponentSpec(**_spec_fields(c)) for c in d["components"]), d.get("source", "")
        )


def _spec_fields(c: Mapping[str, Any]) -> dict[str, Any]:
    def pairs(v):
        if isinstance(v, Mapping):
            return tuple(sorted(v.items())) if v is not None else ()
        return tuple(tuple(x) for x in v)

    return {
        "type": c["type"],
        "name": c["name"],
        "options": pairs(c.get("options", ())),
        "ports": pairs(c.get("ports", ())),
        # values keep the component's parameter order
        "values": tuple(c["values"].items())
        if isinstance(c.get("values"), Mapping)
        else tuple(tuple(x) for x in c.get("values", ())),
    }


def _thesis_values(spec: ComponentSpec, key: str) -> LspumpError:
    """The error for a value given to a thesis component (its values are the set's)."""
    return LspumpError(
        f"{spec.name}.{key}: the thesis's {spec.type} takes its values from the parameter set "
        f"(--set {key}=...)",
        argument=f"{spec.name}.{key}",
    )


def _hint(name: str, valid: Sequence[str]) -> str:
    close = difflib.get_close_matches(name, list(valid), n=1, cutoff=0.5)
    return f" (did you mean {close[0]}?)" if close else ""


def check_value(spec, v: Any, where: str) -> float:
    """A component parameter's value [SI] checked against its physical range (a clear error
    naming ``where``, the unit and the range)."""
    from .._check import is_real

    if not is_real(v) or isinstance(v, bool):
        raise LspumpError(
            f"parameter {where} ({spec.description}): {v!r} is not a number",
            argument=where,
            value=v,
            valid=spec.range_text(),
        )
    v = float(v)
    if not np.isfinite(v) or not spec.contains(v):
        raise LspumpError(
            f"parameter {where} ({spec.description}) = {v:g} {spec.unit} is outside the "
            f"physical range {spec.range_text()}",
            argument=where,
            value=v,
            valid=spec.range_text(),
        )
    if spec.integer and v != int(v):
        raise LspumpError(f"parameter {where} must be a whole number, got {v:g}", argument=where)
    return v


def _thesis(load: str) -> Circuit:
    pump = ComponentSpec("pump", "pump", (), (("C", "C"), ("LS", "L"), ("P", "P"), ("X", "C")), ())
    fcv = ComponentSpec("fcv", "fcv", (), (("a", "P"), ("b", "L")), ())
    thesis = (("thesis", True),)
    if load == "motor":
        return Circuit((pump, fcv, ComponentSpec("motor", "motor", thesis, (("a", "L"),), ())))
    return Circuit((pump, fcv, ComponentSpec("pressure", "load", thesis, (("a", "L"),), ())))


#: The thesis's two circuits as assemblies of components: ``"motor"`` (Eq. 1, 8 states) and
#: ``"testbed"`` (Ch. 4.1, 6 states).
THESIS_CIRCUITS = {"motor": _thesis("motor"), "testbed": _thesis("testbed")}


class System:
    """A compiled structure: the components instantiated and wired, the state layout, inputs,
    constants and the equations of the whole system.

    Parameters
    ----------
    structure : Structure
        The circuit's structure (:attr:`Circuit.structure`).
    key : str or Structure
        The model key (``"motor"``, ``"testbed"`` for the thesis's circuits).
    """

    def __init__(self, structure: Structure, key: Any):
        _components_loaded()

        self.key = key
        self.structure = structure
        comps: list[Component] = []
        names: set[str] = set()
        for typ, name, options, ports in structure:
            if typ not in COMPONENT_TYPES:
                raise LspumpError(
                    f"unknown component type {typ!r}{_hint(typ, list(COMPONENT_TYPES))}; types: "
                    f"{', '.join(sorted(COMPONENT_TYPES))}"
                )
            if name in names:
                raise LspumpError(f"two components are named {name!r}")
            names.add(name)
            comps.append(COMPONENT_TYPES[typ](name, dict(options), dict(ports)))
        self.components: tuple[Component, ...] = tuple(comps)
        # state layout
        # the thesis's states first in Eq. 1 order (x1 .. x8), then the others in circuit order
        layout = [(c, s) for c in comps for s in c.states()]
        legacy = sorted((t for t in layout if t[0].legacy), key=lambda t: int(t[1].name[1:]))
        self._layout: list[tuple[Component, Any]] = legacy + [t for t in layout if not t[0].legacy]
        self.state_names = tuple(c.state_name(s.name) for c, s in self._layout)
        if len(set(self.state_names)) != len(self.state_names):
            raise LspumpError(f"duplicate state names in the system: {self.state_names}")
        self.state_units = {c.state_name(s.name): s.unit for c, s in self._layout}
        self.state_labels = {c.state_name(s.name): s.label for c, s in self._layout}
        self.state_component = {c.state_name(s.name): c.name for c, s in self._layout}
        self.scale = np.array([s.scale for _, s in self._layout], dtype=float)
        # inputs
        extra = [(c, i) for c in comps if not c.legacy for i in c.inputs()]
        self.input_names = LEGACY_INPUTS + tuple(c.input_name(i.name) for c, i in extra)
        legacy_units = {"A_o": "m^2", "omega_p": "rad/s", "p_load": "Pa"}
        self.input_units = dict(legacy_units)
        self.input_specs: dict[str, tuple[Component, Any]] = {}
        for c in comps:
            for i in c.inputs():
                full = c.input_name(i.name)
                self.input_units[full] = i.unit
                self.input_specs[full] = (c, i)
        #: The inputs the components use (``A_o`` only with the thesis's FCV, ...).
        self.used_inputs = tuple(n for n in self.input_names if n in self.input_specs)
        # constants
        self.legacy_constants = CONSTANT_NAMES
        self.component_constants = tuple(
            f"{c.name}.{p.key}" for c in comps if not c.legacy for p in c.parameters
        )
        self.constant_names = self.legacy_constants + self.component_constants
        # nodes
        self._owner: dict[str, tuple[Component, str]] = {}
        for c in comps:
            for node, st in c.owned_nodes().items():
                if node in self._owner:
                    raise LspumpError(
                        f"node {node!r} has two volumes: {self._owner[node][0].name} and {c.name}"
                    )
                self._owner[node] = (c, st)
        for c in comps:
            for port, node in c.ports.items():
                if not node:
                    raise LspumpError(f"component {c.name}: port {port!r} is not connected")
        self.nodes = tuple(sorted({n for c in comps for n in c.ports.values()} | {TANK}))

    # ------------------------------------------------------------------ queries
    @property
    def n_x(self) -> int:
        return len(self.state_names)

    @property
    def n_u(self) -> int:
        return len(self.input_names)

    @property
    def is_thesis(self) -> bool:
        """The system is one of the thesis's two circuits."""
        return isinstance(self.key, str)

    def has(self, state: str) -> bool:
        """Whether the system has the state ``state``.

        Parameters
        ----------
        state : str
            A state name (``"x3"``, ``"boom.x"``).
        """
        return state in self.state_names

    def index(self, state: str) -> int:
        """Position of a state by name, or an error listing the system's states.

        Parameters
        ----------
        state : str
            A state name (``"x6"``, ``"ls_line.p"``).
        """
        try:
            return self.state_names.index(state)
        except ValueError:
            raise LspumpError(
                f"the system has no state {state!r}{_hint(state, self.state_names)}; states: "
                f"{', '.join(self.state_names)}",
                argument="state",
                value=state,
                valid=", ".join(self.state_names),
            ) from None

    def component(self, name: str) -> Component:
        """The component instance ``name`` (KeyError if absent).

        Parameters
        ----------
        name : str
            A component's name.
        """
        for c in self.components:
            if c.name == name:
                return c
        raise KeyError(name)

    def components_of(self, typ: str) -> tuple[Component, ...]:
        """The components of type ``typ``, in circuit order.

        Parameters
        ----------
        typ : str
            A component type (``"section"``).
        """
        return tuple(c for c in self.components if c.type == typ)

    def node_state(self, node: str) -> str | None:
        """The state that is ``node``'s pressure, or ``None`` (a defined node or the tank).

        Parameters
        ----------
        node : str
            A node name (``"P"``, ``"LS"``).
        """
        if node in self._owner:
            c, st = self._owner[node]
            return c.state_name(st)
        return None

    def surfaces(self) -> tuple[tuple[str, SurfaceSpec], ...]:
        """``((full state name, SurfaceSpec with full level-constant name), ...)``."""
        out = []
        for c in self.components:
            for s in c.surfaces():
                lvl = s.level_constant
                if lvl and not c.legacy:
                    lvl = f"{c.name}.{lvl}"
                out.append(
                    (
                        c.state_name(s.state),
                        SurfaceSpec(c.state_name(s.state), s.name, s.level, lvl, s.contact, s.side),
                    )
                )
        return tuple(out)

    def loop_breaks(self) -> dict[str, tuple[str, tuple[str, ...]]]:
        """``{case: (saturated state, routed rows)}`` of every component (full state names):
        the loop-break points of G(s) and the describing functions."""
        out: dict[str, tuple[str, tuple[str, ...]]] = {}
        for c in self.components:
            for case, (st, rows) in c.loop_breaks().items():
                out[case] = (c.state_name(st), tuple(c.state_name(r) for r in rows))
        return out

    def constant_index(self, name: str) -> int:
        """Position of a constant in the constants vector.

        Parameters
        ----------
        name : str
            A thesis constant (``"K_AG"``) or ``COMPONENT.KEY``.
        """
        return self.constant_names.index(name)

    def default_inputs(self, legacy: Any, cvec: Any) -> np.ndarray:
        """``u`` with the legacy triple given and every component input at its default (the
        value of its ``default_key`` parameter, else 0).

        Parameters
        ----------
        legacy : sequence of float
            ``(A_o [m²], omega_p [rad/s], p_load [Pa])``.
        cvec : sequence of float
            The constants [SI] (:func:`lspump.model.equations.constants`).
        """
        u = list(map(float, legacy))
        cd = dict(zip(self.constant_names, cvec))
        for name in self.input_names[len(LEGACY_INPUTS) :]:
            c, i = self.input_specs[name]
            u.append(float(cd[f"{c.name}.{i.default_key}"]) if i.default_key else 0.0)
        return np.array(u, dtype=float)

    def initial_state(self, cvec: Any) -> np.ndarray:
        """Each component's initial state (zero unless it says otherwise), in state order [SI].

        Parameters
        ----------
        cvec : sequence of float
            The constants [SI] (:func:`lspump.model.equations.constants`).
        """
        cd = dict(zip(self.constant_names, map(float, cvec)))
        init = {}
        for c in self.components:
            own = {p.key: cd[f"{c.name}.{p.key}"] for p in c.parameters} if not c.legacy else {}
            init[c.name] = c.initial(own, cd)
        return np.array([init[c.name].get(s.name, 0.0) for c, s in self._layout], dtype=float)

    # ------------------------------------------------------------------ equations
    def equations(self, x, u, cvec, ops):
        """Right-hand side (list in state order) and outputs (dict) of the whole system.

        Parameters
        ----------
        x : sequence
            State in :attr:`state_names` order [SI].
        u : sequence
            Inputs in :attr:`input_names` order [SI].
        cvec : sequence
            Constants in :attr:`constant_names` order [SI].
        ops : namespace
            Math back end.
        """
        ctx = self._evaluate(x, u, cvec, ops)
        rates = []
        for comp, s in self._layout:
            r = ctx._rates.get(comp.name, {})
            if s.name not in r:
                raise LspumpError(f"component {comp.name} wrote no rate for its state {s.name}")
            rates.append(r[s.name])
        return rates, ctx.outputs

    def power(self, x, u, cvec, ops) -> dict[str, dict[str, Any]]:
        """``{component: its power terms}`` (:meth:`Component.power`) at one point [W].

        Parameters
        ----------
        x : sequence
            State [SI].
        u : sequence
            Inputs [SI].
        cvec : sequence
            Constants [SI].
        ops : namespace
            Math back end (``FLOAT``, ``NUMPY``).
        """
        ctx = self._evaluate(x, u, cvec, ops)
        out = {}
        for comp in self.components:
            ctx._enter(comp)
            out[comp.name] = comp.power(ctx)
        return out

    def _evaluate(self, x, u, cvec, ops) -> Context:
        """Run the three phases (defined nodes, flows, rates) and return the context."""
        c = SimpleNamespace(**{k: cvec[i] for i, k in enumerate(self.legacy_constants)})
        consts: dict[str, SimpleNamespace] = {}
        j = len(self.legacy_constants)
        for comp in self.components:
            if comp.legacy or not comp.parameters:
                continue
            consts[comp.name] = SimpleNamespace(
                **{p.key: cvec[j + i] for i, p in enumerate(comp.parameters)}
            )
            j += len(comp.parameters)
        states: dict[str, dict[str, Any]] = {}
        for i, (comp, s) in enumerate(self._layout):
            states.setdefault(comp.name, {})[s.name] = x[i]
        uu = {n: u[i] for i, n in enumerate(self.input_names)}
        pressures: dict[str, Any] = {TANK: c.P_tank}
        for node, (comp, st) in self._owner.items():
            pressures[node] = states[comp.name][st]
        ctx = Context(ops, c, uu, pressures, states, consts)
        for phase in ("defined_nodes", "flows", "rates"):
            for comp in self.components:
                ctx._enter(comp)
                getattr(comp, phase)(ctx)
        return ctx

    def describe(self) -> dict[str, Any]:
        """``{components, states, inputs}`` of the structure (values: see :func:`describe`)."""
        return {
            "components": [{"name": c.name, "type": c.type} for c in self.components],
            "states": [
                {"name": n, "unit": self.state_units[n], "component": self.state_component[n]}
                for n in self.state_names
            ],
            "inputs": [{"name": n, "unit": self.input_units[n]} for n in self.used_inputs],
        }


@lru_cache(maxsize=64)
def _system(structure: Structure, key: Any) -> System:
    return System(structure, key)


def system_for(key: Any) -> System:
    """The :class:`System` of a model key: ``"motor"`` / ``"testbed"`` (the thesis's circuits)
    or a circuit's :class:`Structure`. Cached: one instance per structure.

    Parameters
    ----------
    key : str or Structure
        ``Parameters.model_key``.
    """
    if isinstance(key, str):
        if key not in THESIS_CIRCUITS:
            raise LspumpError(f"unknown load model {key!r}; use 'motor' or 'testbed'")
        return _system(THESIS_CIRCUITS[key].structure, key)
    if isinstance(key, Structure):
        return _system(key, key)
    raise LspumpError(f"not a model key: {key!r}")
