"""The autonomous ODE that periodic orbits, continuation and harmonic balance work on.

An :class:`OdeSystem` is ``dx/dt = f(x; c)`` with CasADi expressions (SI units), a state scale,
the switching surfaces across which ``f`` may be discontinuous or kinked, and a vector of
constants ``c``. The pump's system (:func:`pump_system`) folds the constant inputs (FCV area,
pump speed, and in the test-bed mode the load pressure) into the constants, so that *every*
parameter of :class:`~lspump.model.parameters.Parameters`, inputs included, is a direction in
constant space: a continuation parameter, a sensitivity direction.

A :class:`Family` is a one-parameter family of constants vectors ``c(v)`` with its derivative
``dc/dv``: for the pump, ``v`` is a parameter key's SI value and ``c(v)`` is computed through
``Parameters.replace`` (derived quantities such as x_null, C_i, the stop levels follow);
for a test system, ``v`` is one entry of ``c``.

The same code paths serve the pump and the textbook systems of the tests (Hopf normal form,
Van der Pol, an oscillator on a penalty stop): only the system differs.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Callable, Sequence

import numpy as np

from ..errors import LspumpError, LspumpTypeError
from ..model import equations as model
from ..model.parameters import Parameters
from ..model.sets import ParameterSet, as_params
from ..solve.flow import FlowDriver, Surface, compile_flow_driver
from ..solve.keys import key_info

__all__ = [
    "OdeSystem",
    "SavedSystem",
    "Family",
    "pump_system",
    "pump_family",
    "system_surfaces",
    "CONTACTS",
]

#: Contact and branch indicators of the thesis's pump: name -> (surface, side on which it
#: holds); a system's are its components' (:func:`system_surfaces`)
CONTACTS = {
    "spool_low": ("x4=x4_min", "below"),
    "spool_high": ("x4=x4_max", "above"),
    "actuator_full_stroke": ("x6=0", "below"),
    "actuator_zero_stroke": ("x6=y_max", "above"),
    "vented_branch": ("x4=x_null", "below"),
}


@dataclass(frozen=True, eq=False)
class OdeSystem:
    """``dx/dt = f(x; c)``: CasADi SX symbols ``x`` (n) and ``c`` (constants), expression ``f``
    (SI), the current constants ``constants``, state ``scale`` (typical magnitudes), switching
    ``surfaces`` and ``contacts`` (name -> (surface name, "below"|"above")). ``tag`` names the
    structure uniquely (the compiled driver is reused by it).

    Attributes
    ----------
    tag : str
        Unique name of the structure (the compiled flow driver is cached by it).
    state_names : tuple of str
        Names of the states, in order.
    x, c : casadi.SX
        Symbols of the state (n) and of the constants.
    f : casadi.SX
        The right-hand side dx/dt in terms of ``x`` and ``c`` [SI per second].
    constants : ndarray
        The current value of ``c``.
    scale : ndarray
        Typical magnitude of each state [SI] (error control and Newton scaling).
    surfaces : tuple of Surface
        Switching surfaces (stops, valve branches) where the flow map applies saltation.
    contacts : dict
        ``{name: (surface name, "below" | "above")}``: the contact regions reported.
    state_units : dict
        ``{state: unit}`` for labels.
    params : Parameters or None
        The pump parameters behind ``constants`` (``None`` for a bare system).
    parameter_set : str
        The parameter set's name.
    """

    tag: str
    state_names: tuple[str, ...]
    x: Any
    c: Any
    f: Any
    constants: np.ndarray
    scale: np.ndarray
    surfaces: tuple[Surface, ...] = ()
    contacts: dict = field(default_factory=dict)
    state_units: dict = field(default_factory=dict)
    params: Parameters | None = None
    parameter_set: str = ""

    @property
    def n(self) -> int:
        return len(self.state_names)

    def with_constants(self, c: np.ndarray, params: Parameters | None = None) -> "OdeSystem":
        """A copy of the system with other constants (same structure, same compiled driver).

        Parameters
        ----------
        c : array_like
            The new constants vector.
        params : Parameters, optional
            The pump parameters behind ``c``; default the current ones.
        """
        return dataclasses.replace(
            self,
            constants=np.asarray(c, float),
            params=params if params is not None else self.params,
        )

    @cached_property
    def _functions(self):
        import casadi as ca

        J = ca.jacobian(self.f, self.x)
        return (
            ca.Function("f", [self.x, self.c], [self.f]),
            ca.Function("J", [self.x, self.c], [J]),
            ca.Function("Jc", [self.x, self.c], [ca.jacobian(self.f, self.c)]),
        )

    def rhs(self, x, c=None) -> np.ndarray:
        """The right-hand side f(x; c) [SI per second].

        Parameters
        ----------
        x : array_like
            State [SI], length :attr:`n`.
        c : array_like, optional
            Constants vector; default :attr:`constants`.
        """
        c = self.constants if c is None else c
        return np.asarray(self._functions[0](x, c)).ravel()

    def jacobian(self, x, c=None) -> np.ndarray:
        """∂f/∂x at state ``x`` [SI per second per SI unit of each state].

        Parameters
        ----------
        x : array_like
            State [SI], length :attr:`n`.
        c : array_like, optional
            Constants vector; default :attr:`constants`.
        """
        c = self.constants if c is None else c
        return np.asarray(self._functions[1](x, c))

    def jacobian_c(self, x, c=None) -> np.ndarray:
        """∂f/∂c at state ``x``: the derivative of the right-hand side by the constants.

        Parameters
        ----------
        x : array_like
            State [SI], length :attr:`n`.
        c : array_like, optional
            Constants vector; default :attr:`constants`.
        """
        c = self.constants if c is None else c
        return np.asarray(self._functions[2](x, c))

    @cached_property
    def driver(self) -> FlowDriver:
        import casadi as ca

        u = ca.SX.sym("u_unused", 3)
        return compile_flow_driver(self.tag, self.x, u, self.c, self.f, self.scale, self.surfaces)

    def flow(self, x0, T, c=None, **kw):
        """:meth:`lspump.solve.flow.FlowDriver.flow` with this system's constants.

        Parameters
        ----------
        x0 : array_like
            Initial state [SI].
        T : float
            Integration time [s], > 0.
        c : array_like, optional
            Constants vector; default :attr:`constants`.
        **kw
            Options of :meth:`lspump.solve.flow.FlowDriver.flow` (``rtol``, ``atol``, ``sens``,
            ``dc``, ``n_dense``, ...).
        """
        return self.driver.flow(x0, T, self.constants if c is None else c, **kw)

    @classmethod
    def from_expressions(
        cls,
        tag: str,
        x,
        c,
        f,
        constants,
        *,
        scale=None,
        state_names=None,
        surfaces: Sequence[Surface] = (),
        contacts: dict | None = None,
    ):
        """A system from CasADi SX symbols and expression (for user or textbook models).

        Parameters
        ----------
        tag : str
            Unique name of the structure (the compiled flow driver is cached by it).
        x : casadi.SX
            State symbols (n).
        c : casadi.SX
            Constant symbols.
        f : casadi.SX
            The right-hand side dx/dt [SI per second].
        constants : array_like
            The value of ``c``.
        scale : array_like, optional
            Typical magnitude of each state [SI]; default ones.
        state_names : sequence of str, optional
            Names of the states; default ``x1`` .. ``xn``.
        surfaces : sequence of Surface
            Switching surfaces where the flow map applies saltation.
        contacts : dict, optional
            ``{name: (surface name, "below" | "above")}``.
        """
        n = x.shape[0]
        names = tuple(state_names or (f"x{i + 1}" for i in range(n)))
        return cls(
            tag,
            names,
            x,
            c,
            f,
            np.asarray(constants, float),
            np.ones(n) if scale is None else np.asarray(scale, float),
            tuple(surfaces),
            dict(contacts or {}),
        )


@dataclass(frozen=True, eq=False)
class SavedSystem:
    """What a result read back from a saved document knows of its system: the state names,
    units and scale and the parameter set's name (no model: nothing can be integrated)."""

    state_names: tuple[str, ...]
    state_units: dict
    scale: np.ndarray
    parameter_set: str = ""
    tag: str = "saved"
    params: None = None
    surfaces: tuple = ()
    contacts: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.state_names)


def pump_system(params: Parameters | ParameterSet, u=None) -> OdeSystem:
    """The pump model (Eqs. 4-22, either load variant, or any system of components) as an
    :class:`OdeSystem`: constants are ``[model constants, inputs]``, surfaces every
    component's switching surfaces (:meth:`~lspump.model.system.System.surfaces`: for the
    pump the spool and actuator stops, where the contact force jumps: saltation, and the
    valve branch x4 = x_null, a kink).

    Parameters
    ----------
    params : Parameters or ParameterSet
        The pump (either load model) or a system (``params.circuit``).
    u : array_like, optional
        Constant inputs in the system's order (``A_o [m²], omega_p [rad/s], p_load [Pa]``,
        then the component inputs [SI]); default the set's.
    """
    import casadi as ca

    params, name = as_params(params, "pump_system: params")
    m = model.compiled(params.model_key)
    nc = m.c.shape[0]
    n_u = m.u.shape[0]
    c_ext = ca.SX.sym("c", nc + n_u)
    f = ca.substitute(m.ode, ca.vertcat(m.c, m.u), c_ext)
    names = model.state_names(params)
    surfaces, contacts = system_surfaces(params)
    units = dict(model.STATE_UNITS) if params.circuit is None else dict(params.system.state_units)
    u = model.default_inputs(params) if u is None else np.asarray(u, float)
    return OdeSystem(
        f"pump-{params.model_key}",
        names,
        m.x,
        c_ext,
        f,
        pump_constants(params, u),
        model.state_scale(params),
        surfaces,
        contacts,
        units,
        params,
        name,
    )


def system_surfaces(params: Parameters) -> tuple[tuple[Surface, ...], dict]:
    """The switching surfaces of ``params``'s system as flow-map :class:`Surface` objects (state
    and level-constant positions looked up by name) and its contact regions ``{contact:
    (surface name, side)}``, from :meth:`~lspump.model.system.System.surfaces`.

    Parameters
    ----------
    params : Parameters
        The parameter set (its system).
    """
    sysm = params.system
    out = []
    contacts = {}
    for state, spec in sysm.surfaces():
        i = sysm.index(state)
        if spec.level_constant:
            out.append(
                Surface(i, spec.name, level_constant=sysm.constant_names.index(spec.level_constant))
            )
        else:
            out.append(Surface(i, spec.name, level=float(spec.level)))
        if spec.contact:
            contacts[spec.contact] = (spec.name, spec.side)
    return tuple(out), contacts


def pump_constants(params: Parameters, u=None) -> np.ndarray:
    """``[model constants, inputs]`` of a parameter set (inputs default to the set's own)."""
    u = model.default_inputs(params) if u is None else np.asarray(u, float)
    return np.r_[model.constants(params), u]


@dataclass(frozen=True)
class Family:
    """A one-parameter family of constants vectors: ``constants(v)``, ``dc(v)`` = dc/dv, and
    (for the pump) ``params(v)``. ``key`` and ``unit`` label the parameter."""

    key: str
    unit: str
    constants: Callable[[float], np.ndarray]
    dc: Callable[[float], np.ndarray]
    params: Callable[[float], Parameters | None] = lambda v: None
    lower: float = -math.inf
    upper: float = math.inf

    def parameters(self, v: float) -> Parameters:
        """The pump parameters at ``v``; an error for a family of bare constants (no
        :class:`Parameters` behind it)."""
        p = self.params(v)
        if p is None:
            raise LspumpError(f"the family in {self.key} has no pump parameters")
        return p

    def check(self, v: float) -> None:
        if not self.lower <= v <= self.upper:
            raise LspumpError(
                f"{self.key} = {v:g} {self.unit} is outside its range "
                f"{self.lower:g} .. {self.upper:g}"
            )


_INPUT_KEYS = {"A_o": 0, "omega_p": 1}


def pump_family(params: Parameters | ParameterSet, key: str, u=None) -> Family:
    """The family of the pump's constants when the parameter ``key`` varies (``A_o`` and
    ``omega_p`` are inputs: their entry of the inputs moves too; so does a component input
    whose default is the varied component parameter, when ``u`` is not given). dc/dv by
    central differences of the algebraic map v -> constants (smooth: relative error ~1e-10).

    Parameters
    ----------
    params : Parameters or ParameterSet
        The pump, or a system of components.
    key : str
        The varied parameter: a numeric :class:`~lspump.model.parameters.Parameters` field, or
        a component parameter ``COMPONENT.KEY`` of a system (``ls_line.nozzle_diameter``).
    u : array_like, optional
        Constant inputs in the system's order (``A_o [m²], omega_p [rad/s], p_load [Pa]``,
        then the component inputs [SI]); default the set's.
    """
    params, _ = as_params(params, "pump_family: params")
    info = key_info(params, key)
    if info.check != "number":
        raise LspumpError(f"{key} is not a numeric parameter")
    u0 = model.default_inputs(params) if u is None else np.asarray(u, float)
    phys = info.physical
    moves: list[int] = []  # component inputs whose default is the varied parameter
    if info.component and u is None:
        comp, _, k = key.partition(".")
        sysm = params.system
        for i, n in enumerate(sysm.input_names):
            spec = sysm.input_specs.get(n)
            if spec is not None and spec[0].name == comp and spec[1].default_key == k:
                moves.append(i)

    def at(v: float) -> Parameters:
        return params.replace(**{key: float(v)})

    def consts(v: float) -> np.ndarray:
        p = at(v)
        u = u0.copy()
        if key in _INPUT_KEYS:
            u[_INPUT_KEYS[key]] = v
        for i in moves:
            u[i] = v
        return pump_constants(p, u)

    typical = max(abs(info.typical.hi), 1e-12)

    def dc(v: float) -> np.ndarray:
        h = 1e-6 * (abs(v) if v != 0 else typical)
        lo, hi = v - h, v + h
        if not phys.contains(lo):
            return (consts(v + h) - consts(v)) / h
        if not phys.contains(hi):
            return (consts(v) - consts(v - h)) / h
        return (consts(hi) - consts(lo)) / (2 * h)

    return Family(
        key,
        info.unit or "-",
        consts,
        dc,
        at,
        phys.lo if not phys.lo_open else phys.lo + 1e-300,
        phys.hi,
    )


def entry_family(system: OdeSystem, index: int, key: str | None = None) -> Family:
    """The family of a system whose parameter is the constants entry ``index``."""
    if not isinstance(system, OdeSystem):
        raise LspumpTypeError("entry_family: system must be an OdeSystem")
    c0 = np.asarray(system.constants, float)

    def consts(v):
        c = c0.copy()
        c[index] = v
        return c

    def dc(v):
        e = np.zeros_like(c0)
        e[index] = 1.0
        return e

    return Family(key or f"c[{index}]", "-", consts, dc)
