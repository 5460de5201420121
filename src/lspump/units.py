"""Unit parsing: every value that enters lspump is converted to SI here.

Parameter files, ``--set KEY=VALUE`` overrides and data-file column headers may carry a
unit (``210bar``, ``1800 rpm``, ``100 cc/rev``, ``20 L/min``, ``16.83deg``). Inside the code
everything is SI. A unit is accepted for a quantity only if it has the same dimension as the
quantity's SI unit, so ``--set V_L=2bar`` fails with a message naming both.
"""

from __future__ import annotations

import math
import re

from ._check import is_real
from .errors import LspumpError

__all__ = [
    "PA_PER_BAR",
    "PA_PER_MPA",
    "M3S_PER_LPM",
    "RADS_PER_RPM",
    "canonical_unit",
    "to_si",
    "from_si",
    "parse_quantity",
    "si_unit",
]

#: Named conversion factors (value in the unit times the factor gives SI).
PA_PER_BAR = 1e5
PA_PER_MPA = 1e6
M3S_PER_LPM = 1e-3 / 60.0  # m^3/s per L/min
RADS_PER_RPM = 2 * math.pi / 60.0  # rad/s per rev/min

# unit string -> (factor to SI, SI unit it converts to)
_UNITS: dict[str, tuple[float, str]] = {
    # pressure
    "Pa": (1.0, "Pa"),
    "kPa": (1e3, "Pa"),
    "MPa": (PA_PER_MPA, "Pa"),
    "GPa": (1e9, "Pa"),
    "bar": (PA_PER_BAR, "Pa"),
    "mbar": (1e2, "Pa"),
    "psi": (6894.757293168, "Pa"),
    # length
    "m": (1.0, "m"),
    "cm": (1e-2, "m"),
    "mm": (1e-3, "m"),
    "um": (1e-6, "m"),
    # velocity
    "m/s": (1.0, "m/s"),
    "mm/s": (1e-3, "m/s"),
    # area
    "m^2": (1.0, "m^2"),
    "cm^2": (1e-4, "m^2"),
    "mm^2": (1e-6, "m^2"),
    # volume
    "m^3": (1.0, "m^3"),
    "L": (1e-3, "m^3"),
    "l": (1e-3, "m^3"),
    "cm^3": (1e-6, "m^3"),
    "cc": (1e-6, "m^3"),
    # flow
    "m^3/s": (1.0, "m^3/s"),
    "L/min": (M3S_PER_LPM, "m^3/s"),
    "l/min": (M3S_PER_LPM, "m^3/s"),
    "lpm": (M3S_PER_LPM, "m^3/s"),
    "L/s": (1e-3, "m^3/s"),
    # laminar (leakage) conductance: flow per pressure
    "m^3/s/Pa": (1.0, "m^3/s/Pa"),
    "m^3/(s Pa)": (1.0, "m^3/s/Pa"),
    "L/min/bar": (M3S_PER_LPM / PA_PER_BAR, "m^3/s/Pa"),
    # flow resistance (pressure per flow): a relief valve's gradient
    "Pa s/m^3": (1.0, "Pa s/m^3"),
    "bar/(L/min)": (PA_PER_BAR / M3S_PER_LPM, "Pa s/m^3"),
    # kinematic viscosity
    "m^2/s": (1.0, "m^2/s"),
    "cSt": (1e-6, "m^2/s"),
    "mm^2/s": (1e-6, "m^2/s"),
    # displacement per shaft angle
    "m^3/rad": (1.0, "m^3/rad"),
    "cc/rev": (1e-6 / (2 * math.pi), "m^3/rad"),
    "cm^3/rev": (1e-6 / (2 * math.pi), "m^3/rad"),
    "m^3/rev": (1.0 / (2 * math.pi), "m^3/rad"),
    # angular speed
    "rad/s": (1.0, "rad/s"),
    "rpm": (RADS_PER_RPM, "rad/s"),
    "rev/min": (RADS_PER_RPM, "rad/s"),
    # angle
    "rad": (1.0, "rad"),
    "deg": (math.pi / 180.0, "rad"),
    # mass
    "kg": (1.0, "kg"),
    "g": (1e-3, "kg"),
    "t": (1e3, "kg"),
    # density
    "kg/m^3": (1.0, "kg/m^3"),
    "g/cm^3": (1e3, "kg/m^3"),
    # stiffness, damping, inertia
    "N/m": (1.0, "N/m"),
    "N/mm": (1e3, "N/m"),
    "N s/m": (1.0, "N s/m"),
    "N m s": (1.0, "N m s"),
    "N m s/rad": (1.0, "N m s/rad"),
    "kg m^2": (1.0, "kg m^2"),
    # force, time, frequency
    "N": (1.0, "N"),
    "kN": (1e3, "N"),
    "s": (1.0, "s"),
    "ms": (1e-3, "s"),
    "Hz": (1.0, "Hz"),
    # dimensionless
    "-": (1.0, "-"),
    "": (1.0, "-"),
    "1": (1.0, "-"),
}

_ALIASES = {
    "m2": "m^2",
    "kg/m3": "kg/m^3",
    "cm2": "cm^2",
    "mm2": "mm^2",
    "m3": "m^3",
    "cm3": "cm^3",
    "m3/s": "m^3/s",
    "m3/rad": "m^3/rad",
    "m3/rev": "m^3/rev",
    "cm3/rev": "cm^3/rev",
    "N-s/m": "N s/m",
    "Ns/m": "N s/m",
    "N*s/m": "N s/m",
    "N-m-s": "N m s",
    "Nms": "N m s",
    "N*m*s": "N m s",
    "kg-m^2": "kg m^2",
    "kg*m^2": "kg m^2",
    "kgm2": "kg m^2",
    "kg m2": "kg m^2",
    "degree": "deg",
    "degrees": "deg",
    "µm": "um",
    "LPM": "L/min",
}

_NUM = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def canonical_unit(unit: str) -> str:
    """Return the canonical spelling of ``unit``; raise :class:`LspumpError` if unknown.

    Parameters
    ----------
    unit : str
        A unit text (``"bar"``, ``"L/min"``, ``"m^3"``).
    """
    if not isinstance(unit, str):
        raise LspumpError(f"unit {unit!r} is not a text such as 'bar' or 'm^3'")
    u = unit.strip()
    u = _ALIASES.get(u, u)
    if u not in _UNITS:
        import difflib

        close = difflib.get_close_matches(u, list(_UNITS) + list(_ALIASES), n=3)
        hint = f" (did you mean {', '.join(repr(c) for c in close)}?)" if close else ""
        raise LspumpError(f"unknown unit {unit!r}{hint}")
    return u


def si_unit(unit: str) -> str:
    """The SI unit that ``unit`` converts to (``"bar"`` -> ``"Pa"``).

    Parameters
    ----------
    unit : str
        A unit text.
    """
    return _UNITS[canonical_unit(unit)][1]


def to_si(value: float, unit: str, expected_si: str | None = None, *, what: str = "value") -> float:
    """Convert ``value`` in ``unit`` to SI.

    Parameters
    ----------
    value : float
        Number in ``unit``.
    unit : str
        Any unit known to lspump (see the module table), e.g. ``"bar"``, ``"rpm"``.
    expected_si : str, optional
        SI unit of the quantity (``"Pa"``); a unit of another dimension is an error.
    what : str
        Name used in error messages (the parameter or column).
    """
    if not is_real(value):
        raise LspumpError(f"{what}: {value!r} is not a number")
    try:
        u = canonical_unit(unit)
    except LspumpError as e:
        raise LspumpError(f"{what}: {e}") from None
    factor, si = _UNITS[u]
    if expected_si is not None and si != _UNITS[canonical_unit(expected_si)][1]:
        raise LspumpError(f"{what}: unit {unit!r} is a {si} unit, but {what} is in {expected_si}")
    return float(value) * factor


def parse_quantity(text: str, expected_si: str | None = None, *, what: str = "value") -> float:
    """Parse ``"210bar"``, ``"2.1 MPa"``, ``"1800rpm"`` or a bare SI number into SI.

    Raises :class:`LspumpError` naming ``what`` if the text is not a number with a known unit.

    Parameters
    ----------
    text : str
        A number with an optional unit.
    expected_si : str, optional
        The SI unit of the quantity; a unit of another dimension is an error.
    what : str
        What names the value in messages (``"--set margin"``).
    """
    if not isinstance(text, str):
        raise LspumpError(f"{what}: {text!r} is not a text such as '21bar'")
    m = _NUM.match(text)
    if not m:
        raise LspumpError(f"{what}: cannot parse {text!r} as a number with an optional unit")
    number, unit = m.group(1), m.group(2)
    if unit == "":
        return float(number)
    return to_si(float(number), unit, expected_si, what=what)


def from_si(value, unit: str):
    """Convert an SI value (or array) to ``unit``: ``from_si(2.1e6, "bar")`` gives 21.

    Parameters
    ----------
    value : float or array_like
        SI value(s) [SI unit of ``unit``'s dimension].
    unit : str
        The target unit.
    """
    return value / _UNITS[canonical_unit(unit)][0]
