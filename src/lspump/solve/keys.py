"""Parameter keys as the analyses see them: a :class:`~lspump.model.parameters.Parameters`
field (``K_AG``) or a component parameter of a system (``ls_line.nozzle_diameter``), with its
unit, description and physical and typical ranges, so that continuation, sensitivities and
sweeps take either kind of key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..errors import LspumpError
from ..model.parameters import Parameters, check_key

__all__ = ["KeyInfo", "key_info"]


@dataclass(frozen=True)
class _Range:
    """A physical or typical range with the interface of the Parameters field metadata."""

    lo: float
    hi: float
    lo_open: bool = False

    def contains(self, v: float) -> bool:
        ok_lo = v > self.lo if self.lo_open else v >= self.lo
        return ok_lo and v <= self.hi

    def text(self, unit: str = "") -> str:
        u = f" {unit}" if unit and unit != "-" else ""
        if self.lo_open and self.lo == 0:
            return f"> 0 and <= {self.hi:g}{u}"
        return f"{self.lo:g} .. {self.hi:g}{u}"


@dataclass(frozen=True)
class KeyInfo:
    """What an analysis needs to know of a parameter key.

    Attributes
    ----------
    key : str
        The key (``K_AG``, ``ls_line.nozzle_diameter``).
    unit : str
        Its SI unit (``""`` dimensionless).
    description : str
        What it is.
    symbol : str
        The thesis's symbol (``-`` for a component parameter).
    check : str
        ``"number"`` for a numeric key.
    physical, typical
        Ranges with ``lo``, ``hi``, ``lo_open``, ``contains(v)`` and ``text(unit)``.
    component : bool
        A component parameter ``COMPONENT.KEY``.
    """

    key: str
    unit: str
    description: str
    symbol: str
    check: str
    physical: Any
    typical: Any
    component: bool = False

    @property
    def metadata(self) -> dict:
        """The same fields as a Parameters field's metadata mapping."""
        return {
            "unit": self.unit,
            "description": self.description,
            "symbol": self.symbol,
            "check": self.check,
            "physical": self.physical,
            "typical": self.typical,
        }


def key_info(p: Parameters | None, key: str) -> KeyInfo:
    """The :class:`KeyInfo` of ``key``: a Parameters field (:func:`check_key`: an unknown key
    is an error with the closest names) or, with a dot, a parameter of a component of ``p``'s
    circuit (an error naming the component or key when the system has none).

    Parameters
    ----------
    p : Parameters or None
        The parameter set whose circuit holds component keys (``None``: fields only).
    key : str
        The key.
    """
    if isinstance(key, str) and "." in key:
        circuit = getattr(p, "circuit", None)
        comp, _, k = key.partition(".")
        if circuit is None:
            raise LspumpError(
                f"{key}: this parameter set has no components (it is a thesis circuit); give a "
                f"system file (--system FILE.toml) with a [{comp}] component",
                argument=key,
            )
        if comp not in circuit.names():
            raise LspumpError(
                f"{key}: the system has no component {comp!r}; its components: "
                f"{', '.join(circuit.names())}",
                argument=key,
                valid=", ".join(circuit.names()),
            )
        spec = circuit.component(comp)
        # the instance's parameters: a section's include its load's
        specs = {s.key: s for s in p.system.component(comp).parameters}  # type: ignore[union-attr]
        if k not in specs:
            raise LspumpError(
                f"{key}: component {comp} ({spec.type}) has no parameter {k!r}; its parameters: "
                f"{', '.join(specs) or 'none'}",
                argument=key,
                valid=", ".join(specs),
            )
        ps = specs[k]
        unit = "" if ps.unit == "-" else ps.unit
        return KeyInfo(
            key,
            unit,
            ps.description,
            "-",
            "number",
            _Range(float(ps.physical[0]), float(ps.physical[1]), bool(ps.lo_open)),
            _Range(float(ps.typical[0]), float(ps.typical[1])),
            True,
        )
    f = check_key(key)
    md = f.metadata
    return KeyInfo(
        key,
        md.get("unit", "") or "",
        md.get("description", ""),
        md.get("symbol", "-"),
        md.get("check", ""),
        md.get("physical", _Range(-math.inf, math.inf)),
        md.get("typical", _Range(-math.inf, math.inf)),
    )
