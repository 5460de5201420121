"""Work cycles: schedules of the model inputs in a TOML file (lspump extension, Ch. 8 item 6).

A work cycle says what the load asks of the pump over time: the load pressure (test-bed
sets, where it is an input), the flow or the FCV area, and the pump speed. Each schedule is a
:class:`lspump.model.inputs.Signal` (piecewise linear, held outside its breakpoints: the same
object as ``lspump simulate --input NAME=schedule:...``)::

    [cycle]
    name = "duty-step-ramp"
    title = "Step and ramp duty cycle"
    source = "engineering judgement (say where the numbers come from)"
    description = "what the cycle represents"
    params = "thesis"          # the set the cycle is written for (default of --params)
    dt = "0.1 ms"              # output and accounting step (default 0.1 ms)
    start = "trim"             # trim: the operating point at the t = 0 inputs; rest: Ch. 4.1
    duration = "12 s"          # optional: default the end of the last phase

    [[phase]]                  # optional: named intervals, reported one by one
    name = "idle"
    end = "2 s"                # each phase runs from the previous end (0 for the first)

    [inputs.A_o]               # or [inputs.flow], [inputs.omega_p], [inputs.p_load]
    unit = "mm^2"              # unit of the numbers below (default SI); texts carry their own
    time_unit = "s"            # s or ms (default s)
    points = [[0, 37.5], [2, 37.5], [2.2, 20], ["5 s", "20 mm^2"]]
    source = "where this schedule comes from"

    [inputs.omega_p]
    value = "1800 rpm"         # a constant instead of points

Inputs:

``A_o``      FCV area [m²] (Eq. 6).
``flow``     flow demand [m³/s], converted to the FCV area that passes it at the set's margin
             (``A_o = Q / (C_d sqrt(2 Δp_margin / ρ))``, the regularised orifice of the model):
             the area an operator's lever opens for that flow in an ideal LS system (lspump
             extension). ``A_o`` or ``flow``, not both.
``omega_p``  pump speed [rad/s] (Eq. 5); default the set's constant speed.
``p_load``   load pressure [Pa]; an input only in the test-bed mode (``table2``, Ch. 4.1). The
             motor-load model computes it (x3, Eqs. 10, 22): there a pressure demand is made by
             the flow (the motor's viscous load sets x3 = b_m Q / V_m² at steady state).

``COMPONENT.NAME``  an input of a system's component (``[inputs.boom.force]`` or
             ``[inputs."boom.force"]``: a cylinder's external force, a section's area), in
             its SI unit or with units; checked against the system when the cycle is run
             (the input must exist, the unit's dimension and the component's limits fit).

Every problem is an :class:`~lspump.errors.LspumpError` naming the file, the line, the table,
the key and the valid range: ``dig.toml:23: [inputs.p_load] points: value 150 MPa at t = 3 s
is outside -0.1 .. 100 MPa``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from .._check import is_real
from .._toml import Locator, did_you_mean, parse, path_argument, read_text
from ..errors import LspumpError, LspumpTypeError
from ..model.inputs import INPUT_LIMITS, Inputs, Signal
from ..model.parameters import Parameters
from ..units import _NUM, canonical_unit, from_si, parse_quantity, si_unit, to_si

__all__ = [
    "WorkCycle",
    "Phase",
    "load_cycle",
    "parse_cycle",
    "CYCLE_INPUTS",
    "fcv_area_for_flow",
    "DEFAULT_DT",
    "MAX_DURATION",
]

#: The schedulable inputs, their SI units and physical ranges [SI].
CYCLE_INPUTS = {
    "A_o": ("m^2", INPUT_LIMITS["A_o"]),
    "flow": ("m^3/s", (0.0, 0.05)),  # 0 .. 3000 L/min
    "omega_p": ("rad/s", (0.0, INPUT_LIMITS["omega_p"][1])),
    "p_load": ("Pa", INPUT_LIMITS["p_load"]),
}
#: Display unit of each input in messages.
_SHOW = {"A_o": "mm^2", "flow": "L/min", "omega_p": "rpm", "p_load": "MPa"}
DEFAULT_DT = 1e-4  # [s]
MAX_DURATION = 3600.0  # [s]
_DT_RANGE = (1e-6, 1e-2)  # [s]
_STARTS = ("trim", "rest")
#: keys of each table (None: any key); typed loosely, the values are tuples of str
_TABLES: dict[str, Any] = {
    "cycle": ("name", "title", "description", "source", "params", "dt", "start", "duration"),
    "phase": ("name", "end", "description"),
    "inputs": None,
}
_INPUT_FIELDS = ("unit", "time_unit", "points", "value", "source")


@dataclass(frozen=True)
class Phase:
    """A named interval of a work cycle, ``[t0, t1]`` [s].

    Parameters
    ----------
    name : str
        The phase's name.
    t0, t1 : float
        Start and end of the phase [s], ``0 <= t0 < t1 <= duration``.
    description : str
        Free text.
    """

    name: str
    t0: float
    t1: float
    description: str = ""


@dataclass(frozen=True)
class WorkCycle:
    """A validated work cycle: input schedules (SI) over ``[0, duration]`` s.

    Attributes
    ----------
    schedules : dict
        ``{input: Signal}`` for the inputs the cycle sets (``A_o``, ``flow``, ``omega_p``,
        ``p_load``), SI values.
    phases : tuple of Phase
        Named intervals covering ``[0, duration]``.
    input_lines : dict of str to int
        The TOML line of each input, for error messages.
    input_units : dict of str to str
        The SI unit a component input's values were given in (``{"boom.force": "N"}``), for
        the check against the system in :meth:`inputs`.
    path : str
        The TOML file read ("" for a text).
    input_sources : dict of str to str
        The citation of each input schedule.
    params : str or None
        The parameter set the cycle names (``[cycle] params``), if any.
    title, description, source : str
        Free text and the citation of the cycle.
    start : {"trim", "rest"}
        Start at the equilibrium of the first inputs, or from rest (Ch. 4.1 initial state).
    dt : float
        Output step of its simulation [s], > 0.
    duration : float
        Length of the cycle [s], > 0.
    name : str
        The cycle's name.
    """

    name: str
    duration: float
    schedules: dict[str, Signal]
    phases: tuple[Phase, ...]
    dt: float = DEFAULT_DT
    start: str = "trim"
    title: str = ""
    description: str = ""
    source: str = ""
    params: str | None = None
    input_sources: dict[str, str] = field(default_factory=dict)
    path: str = ""
    input_lines: dict[str, int] = field(default_factory=dict)
    input_units: dict[str, str] = field(default_factory=dict)

    def inputs(self, p: Parameters) -> Inputs:
        """The model :class:`~lspump.model.inputs.Inputs` of this cycle for parameter set
        ``p``: unset inputs keep the set's constants; ``flow`` becomes the FCV area
        (:func:`fcv_area_for_flow`).

        Parameters
        ----------
        p : Parameters
            The parameter set (its constants fill the inputs the cycle does not set).
        """
        if not isinstance(p, Parameters):
            raise LspumpTypeError(
                f"WorkCycle.inputs: expected lspump Parameters, got {type(p).__name__}"
            )
        where = self.path or f"cycle {self.name!r}"
        used = p.system.used_inputs
        for k in ("flow", "A_o"):
            if k in self.schedules and "A_o" not in used:
                line = self.input_lines.get(k)
                raise LspumpError(
                    f"{where}{f':{line}' if line else ''}: [inputs.{k}]: the system has no "
                    "thesis FCV (input A_o); its inputs are "
                    f"{', '.join(used) or 'none'}: schedule those instead"
                )
        sysm = p.system
        for k, s in self.schedules.items():
            if k in CYCLE_INPUTS:
                continue
            line = self.input_lines.get(k)
            place = f"{where}{f':{line}' if line else ''}: [inputs.{k}]"
            comp_inputs = [n for n in sysm.input_names if n not in CYCLE_INPUTS]
            if k not in sysm.input_names:
                raise LspumpError(
                    f"{place}: the system has no input {k!r}{did_you_mean(k, comp_inputs)}; "
                    f"its component inputs: {', '.join(comp_inputs) or 'none'}"
                )
            want = sysm.input_units[k]
            got = self.input_units.get(k)
            if got is not None and si_unit(got) != si_unit(want):
                raise LspumpError(f"{place}: given in {got}, but {k} is in {want}")
            lo, hi = sysm.input_specs[k][1].limits
            bad = s.values[(s.values < lo) | (s.values > hi)]
            if bad.size:
                raise LspumpError(
                    f"{place}: value {bad[0]:.6g} {want} is outside {lo:g} .. {hi:g} {want}"
                )
        if "p_load" in self.schedules and "p_load" not in used:
            line = self.input_lines.get("p_load")
            raise LspumpError(
                f"{where}{f':{line}' if line else ''}: [inputs.p_load]: the load pressure is an input only in the test-bed "
                "mode (a set with load_model = 'testbed', e.g. table2); the motor-load model "
                "computes it (x3, Eqs. 10 and 22): schedule the flow or the FCV area instead"
            )
        over: dict[str, Signal] = {}
        for k, s in self.schedules.items():
            if k == "flow":
                over["A_o"] = Signal(s.times, fcv_area_for_flow(p, s.values), "A_o")
            else:
                over[k] = s
        try:
            return Inputs.from_params(p, **over)
        except LspumpError as e:
            raise LspumpError(f"{where}: {e}") from None

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe description: names, duration, phases and the schedules (SI)."""
        return {
            "name": self.name,
            "title": self.title,
            "source": self.source,
            "description": self.description,
            "file": self.path,
            "params": self.params,
            "duration_s": self.duration,
            "dt_s": self.dt,
            "start": self.start,
            "phases": [{"name": ph.name, "t0_s": ph.t0, "t1_s": ph.t1} for ph in self.phases],
            "inputs": {
                k: {
                    "unit": CYCLE_INPUTS[k][0] if k in CYCLE_INPUTS else self.input_units.get(k),
                    "times_s": s.times.tolist(),
                    "values": s.values.tolist(),
                    "source": self.input_sources.get(k, ""),
                }
                for k, s in self.schedules.items()
            },
        }


def fcv_area_for_flow(p: Parameters, q):
    """FCV area [m²] that passes flow ``q`` [m³/s] at the set's margin pressure through the
    model's orifice (Eq. 6 with the laminar regularisation of docs/model.md): the inverse of
    ``Q = A_o C_d sqrt(2/ρ) Δp (Δp² + Δp_l²)^(-1/4)`` at ``Δp = margin`` (lspump extension).
    With the optional laminar-turbulent orifice transition (``Re_critical > 0``) the FCV is
    still turbulent at the margin for the flows of interest (Re above 3000 for 10-60 L/min at
    2.9 MPa), where both laws are the square-root law.

    Parameters
    ----------
    p : Parameters
        The set (its margin pressure, C_d, ρ and Δp_l).
    q : float or array_like
        The flow [m³/s], >= 0.
    """
    dp = p.margin
    per_area = p.C_d * math.sqrt(2.0 / p.rho) * dp / (dp * dp + p.dp_laminar**2) ** 0.25
    return np.asarray(q, dtype=float) / per_area


# ---------------------------------------------------------------------- locating lines
class _Where:
    """``file:line: [table] key: message`` for a TOML text (tomllib reports no lines).

    ``table`` may name an array-of-tables entry by index (``("phase", 2)``)."""

    def __init__(self, source: str, text: str):
        self.source = source or "work cycle"
        self.loc = Locator(text)

    def line(self, table: str | None, key: str | None = None, index: int = 0) -> int | None:
        return self.loc.find(table, key, index=index)

    def error(
        self,
        msg: str,
        table: str | None = None,
        key: str | None = None,
        index: int = 0,
        label: str | None = None,
    ) -> LspumpError:
        line = self.line(table, key, index) if table else None
        place = f"{self.source}:{line}" if line else self.source
        what = label or (f"[{table}]" if table else "")
        if key:
            what += f" {key}"
        return LspumpError(f"{place}: {what + ': ' if what else ''}{msg}")


def _show(name: str, v: float) -> str:
    unit = _SHOW[name]
    return f"{from_si(v, unit):.6g} {unit}"


def _range_text(name: str) -> str:
    lo, hi = CYCLE_INPUTS[name][1]
    unit = _SHOW[name]
    return f"{from_si(lo, unit):g} .. {from_si(hi, unit):g} {unit}"


# ---------------------------------------------------------------------- parsing
def load_cycle(path: str | os.PathLike) -> WorkCycle:
    """Read and validate a work-cycle TOML file (see the module docstring).

    Parameters
    ----------
    path : str or path-like
        The work-cycle TOML file.
    """
    p = path_argument(path, "work cycle")
    return parse_cycle(read_text(p, "work cycle"), source=str(p))


def parse_cycle(text: str, *, source: str = "") -> WorkCycle:
    """Validate the TOML ``text`` of a work cycle (``source`` names it in errors).

    Parameters
    ----------
    text : str
        TOML text of a work cycle.
    source : str
        Name of the text in error messages (a file name).
    """
    if not isinstance(text, str):
        raise LspumpTypeError(f"parse_cycle: text must be a str, got {type(text).__name__}")
    where = _Where(source, text)
    doc = parse(text, where.source)
    for t in doc:
        if t not in _TABLES:
            line = where.line(t) or where.line("", t)
            place = f"{where.source}:{line}" if line else where.source
            raise LspumpError(
                f"{place}: unknown table or key [{t}]{did_you_mean(t, _TABLES)}; "
                f"tables: [cycle], [[phase]], [inputs.NAME]"
            )
    head = doc.get("cycle")
    if not isinstance(head, dict):
        raise LspumpError(
            f"{where.source}: no [cycle] table (it names the cycle and says where "
            "its numbers come from: name, source, description)"
        )
    for k in head:
        if k not in _TABLES["cycle"]:
            raise where.error(
                f"unknown key{did_you_mean(k, _TABLES['cycle'])}; keys: {', '.join(_TABLES['cycle'])}",
                "cycle",
                k,
            )

    def text_of(k: str, default: str | None = "") -> str | None:
        v = head.get(k, default)
        if v is not None and not isinstance(v, str):
            raise where.error(f"must be a text, got {type(v).__name__} {v!r}", "cycle", k)
        return v

    name = text_of("name", None)
    if not name or not name.strip():
        raise where.error(
            "missing: every cycle has a name", "cycle", "name" if "name" in head else None
        )
    src = cast(str, text_of("source"))  # a str default gives a str
    if not src.strip():
        raise where.error(
            "source: missing or empty: say where the cycle's numbers come from "
            "(measurements, a standard, or engineering judgement)"
            if "source" not in head
            else "missing or empty: say where the cycle's numbers come from "
            "(measurements, a standard, or engineering judgement)",
            "cycle",
            "source" if "source" in head else None,
        )
    start = text_of("start", "trim")
    if start not in _STARTS:
        raise where.error(
            f"must be 'trim' (the operating point at the t = 0 inputs) or 'rest' "
            f"(Ch. 4.1: all zero, x4 = x_null), got {start!r}",
            "cycle",
            "start",
        )
    dt = _seconds(head.get("dt", DEFAULT_DT), where, "cycle", "dt", _DT_RANGE)

    phases = _phases(doc.get("phase"), where)
    duration = None
    if "duration" in head:
        duration = _seconds(
            head["duration"], where, "cycle", "duration", (0.0, MAX_DURATION), open_low=True
        )
        if phases and abs(phases[-1].t1 - duration) > 1e-9 * duration:
            raise where.error(
                f"{duration:g} s, but the last phase ends at {phases[-1].t1:g} s; "
                "give one of them or make them equal",
                "cycle",
                "duration",
            )
    inputs_doc = doc.get("inputs", {})
    if not isinstance(inputs_doc, dict):
        raise where.error(
            f"must be tables [inputs.NAME], got {type(inputs_doc).__name__}", "inputs"
        )
    schedules, sources, units = {}, {}, {}
    flat: list[tuple[str, Any]] = []
    for k, body in inputs_doc.items():
        nested = (
            isinstance(body, dict)
            and body
            and all(isinstance(v, dict) for v in body.values())
            and not set(body) & set(_INPUT_FIELDS)
        )
        if k in CYCLE_INPUTS or "." in k:
            flat.append((k, body))
        elif nested:  # [inputs.COMPONENT.NAME]: a component's input
            flat += [(f"{k}.{sub}", b) for sub, b in body.items()]
        else:
            line = where.line(f"inputs.{k}") or where.line("inputs", k)
            place = f"{where.source}:{line}" if line else where.source
            raise LspumpError(
                f"{place}: [inputs.{k}]: unknown input{did_you_mean(k, CYCLE_INPUTS)}; "
                f"inputs: {', '.join(CYCLE_INPUTS)}, or a component's COMPONENT.NAME"
            )
    for k, body in flat:
        schedules[k], sources[k], unit_k = _schedule(k, body, where)
        if unit_k:
            units[k] = unit_k
    if "A_o" in schedules and "flow" in schedules:
        raise where.error(
            "give the FCV area ([inputs.A_o]) or the flow demand ([inputs.flow]), not both",
            "inputs.flow",
        )
    if not schedules:
        raise where.error(
            "no schedule: a cycle sets at least one of "
            f"{', '.join(CYCLE_INPUTS)} ([inputs.NAME] tables)",
            "cycle",
        )
    if duration is None:
        if phases:
            duration = phases[-1].t1
        else:
            duration = max(float(s.times[-1]) for s in schedules.values())
            if not duration > 0:
                raise where.error(
                    "cannot tell how long the cycle is: give duration, phases "
                    "or a schedule with breakpoints after t = 0",
                    "cycle",
                )
    if not phases:
        phases = (Phase("cycle", 0.0, duration),)
    n = duration / dt
    if abs(n - round(n)) > 1e-6 * max(n, 1.0):
        raise where.error(
            f"the cycle's {duration:g} s is not a whole number of dt = {dt:g} s "
            "steps; choose dt that divides it",
            "cycle",
            "dt" if "dt" in head else None,
        )
    if round(n) > 20_000_000:
        raise where.error(
            f"{duration:g} s at dt = {dt:g} s is {n:.3g} samples (limit 2e7); use a larger dt",
            "cycle",
            "dt" if "dt" in head else None,
        )
    for k, s in schedules.items():
        if s.times[-1] > duration * (1 + 1e-12):
            line_key = f"inputs.{k}"
            raise where.error(
                f"the last breakpoint is at {s.times[-1]:g} s, after the end of "
                f"the cycle ({duration:g} s)",
                line_key,
                "points",
            )
    return WorkCycle(
        name=name.strip(),
        duration=float(duration),
        schedules=schedules,
        phases=phases,
        dt=dt,
        start=start,
        title=cast(str, text_of("title")),
        description=cast(str, text_of("description")),
        source=src,
        params=text_of("params", None),
        input_sources=sources,
        path=source,
        input_lines={k: where.line(f"inputs.{k}") or 0 for k in schedules},
        input_units=units,
    )


def _seconds(
    v: Any,
    where: _Where,
    table: str,
    key: str,
    rng: tuple[float, float],
    *,
    open_low: bool = False,
    index: int = 0,
    label: str | None = None,
) -> float:
    try:
        if isinstance(v, str):
            t = parse_quantity(v, "s", what="time")
        elif is_real(v):
            t = float(v)
        else:
            raise LspumpError(
                f"expected seconds or a text with a unit ('2 s', '500 ms'), got "
                f"{type(v).__name__} {v!r}"
            )
    except LspumpError as e:
        raise where.error(str(e), table, key, index, label) from None
    lo, hi = rng
    if not math.isfinite(t) or (t <= lo if open_low else t < lo) or t > hi:
        raise where.error(
            f"{t:g} s is outside {'> ' if open_low else ''}{lo:g} .. {hi:g} s",
            table,
            key,
            index,
            label,
        )
    return t


def _phases(raw: Any, where: _Where) -> tuple[Phase, ...]:
    if raw is None:
        return ()
    if not isinstance(raw, list) or not all(isinstance(x, dict) for x in raw):
        raise where.error("phases are [[phase]] tables (name, end, description)", "phase")
    out: list[Phase] = []
    t0 = 0.0
    names: set[str] = set()
    for i, ph in enumerate(raw):
        label = f"[[phase]] #{i + 1}"
        for k in ph:
            if k not in _TABLES["phase"]:
                raise where.error(
                    f"unknown key{did_you_mean(k, _TABLES['phase'])}; keys: "
                    f"{', '.join(_TABLES['phase'])}",
                    "phase",
                    k,
                    i,
                    label,
                )
        nm = ph.get("name")
        if not isinstance(nm, str) or not nm.strip():
            raise where.error(
                "every phase has a name (a text)",
                "phase",
                "name" if "name" in ph else None,
                i,
                label,
            )
        if nm in names:
            raise where.error(f"phase name {nm!r} is used twice", "phase", "name", i, label)
        names.add(nm)
        if "end" not in ph:
            raise where.error("missing: the time the phase ends ('4 s')", "phase", None, i, label)
        t1 = _seconds(
            ph["end"],
            where,
            "phase",
            "end",
            (0.0, MAX_DURATION),
            open_low=True,
            index=i,
            label=label,
        )
        if t1 <= t0:
            raise where.error(
                f"{t1:g} s: a phase must end after the previous one ({t0:g} s)",
                "phase",
                "end",
                i,
                label,
            )
        desc = ph.get("description", "")
        if not isinstance(desc, str):
            raise where.error(f"must be a text, got {desc!r}", "phase", "description", i, label)
        out.append(Phase(nm.strip(), t0, t1, desc))
        t0 = t1
    return tuple(out)


def _schedule(name: str, body: Any, where: _Where) -> tuple[Signal, str, str | None]:
    """``(signal [SI], source, SI unit seen or None)`` of one ``[inputs.NAME]`` table; a
    component input (``COMPONENT.NAME``) has no unit or range known here: its values are
    converted by their own units and checked against the system by :meth:`WorkCycle.inputs`."""
    table = f"inputs.{name}"
    component = name not in CYCLE_INPUTS
    seen: list[str] = []
    if not isinstance(body, dict):
        raise where.error("must be a table with 'points' or 'value' (and 'unit', 'source')", table)
    for k in body:
        if k not in _INPUT_FIELDS:
            raise where.error(
                f"unknown key{did_you_mean(k, _INPUT_FIELDS)}; keys: {', '.join(_INPUT_FIELDS)}",
                table,
                k,
            )
    si, (lo, hi) = (None, (-math.inf, math.inf)) if component else CYCLE_INPUTS[name]
    unit = body.get("unit")
    if unit is not None:
        try:
            if not isinstance(unit, str):
                eg = "N" if component else _SHOW[name]
                raise LspumpError(f"must be a text such as {eg!r}, got {unit!r}")
            u = canonical_unit(unit)
            seen.append(si_unit(u))
            if si is not None and si_unit(u) != si_unit(si):
                raise LspumpError(
                    f"{unit!r} is a {si_unit(u)} unit; {name} is in {si} (e.g. {_SHOW[name]!r})"
                )
        except LspumpError as e:
            raise where.error(str(e), table, "unit") from None
    tunit = body.get("time_unit", "s")
    if tunit not in ("s", "ms"):
        raise where.error(f"must be 's' or 'ms', got {tunit!r}", table, "time_unit")
    src = body.get("source", "")
    if not isinstance(src, str):
        raise where.error(f"must be a text, got {src!r}", table, "source")

    def value(v: Any, what: str, key: str) -> float:
        try:
            if isinstance(v, str):
                x = parse_quantity(
                    v, si if si is not None else (seen[0] if seen else None), what=what
                )
                mt = _NUM.match(v)
                if component and mt and mt.group(2):
                    seen.append(si_unit(mt.group(2)))
            elif is_real(v):
                x = to_si(float(v), unit, si, what=what) if unit else float(v)
            else:
                raise LspumpError(
                    f"{type(v).__name__} {v!r} is not a number (nor a text with a unit)"
                )
        except LspumpError as e:
            raise where.error(str(e), table, key) from None
        if component:
            if not math.isfinite(x):
                raise where.error(f"{what} {x!r} is not finite", table, key)
            return x
        if not math.isfinite(x) or not lo <= x <= hi:
            raise where.error(f"{what} {_show(name, x)} is outside {_range_text(name)}", table, key)
        return x

    def time_of(v: Any, what: str) -> float:
        try:
            if isinstance(v, str):
                t = parse_quantity(v, "s", what=what)
            elif is_real(v):
                t = float(v) * (1e-3 if tunit == "ms" else 1.0)
            else:
                raise LspumpError(
                    f"expected a number of {tunit} or a text with a unit, got "
                    f"{type(v).__name__} {v!r}"
                )
        except LspumpError as e:
            raise where.error(str(e), table, "points") from None
        if not math.isfinite(t) or not 0.0 <= t <= MAX_DURATION:
            raise where.error(f"{what} {t:g} s is outside 0 .. {MAX_DURATION:g} s", table, "points")
        return t

    has_pts, has_val = "points" in body, "value" in body
    if has_pts == has_val:
        raise where.error(
            "give either 'points' (a schedule [[t, v], ...]) or 'value' (a constant)", table
        )

    def unit_seen() -> str | None:
        if len(set(seen)) > 1:
            raise where.error(f"values in units of {' and '.join(sorted(set(seen)))}", table)
        return seen[0] if seen else None

    if has_val:
        sig = Signal.constant(value(body["value"], "value", "value"), name)
        return sig, src, unit_seen()
    pts = body["points"]
    if (
        not isinstance(pts, list)
        or not pts
        or not all(isinstance(q, list) and len(q) == 2 for q in pts)
    ):
        raise where.error(
            "must be a non-empty list of [time, value] pairs, e.g. [[0, 5], [1.5, 18]]",
            table,
            "points",
        )
    ts, vs = [], []
    for j, (tt, vv) in enumerate(pts):
        t = time_of(tt, f"point {j + 1}: time")
        ts.append(t)
        vs.append(value(vv, f"point {j + 1} (t = {t:g} s): value", "points"))
        if j and t <= ts[j - 1]:
            raise where.error(
                f"point {j + 1}: time {t:g} s does not increase (previous "
                f"{ts[j - 1]:g} s); breakpoint times must increase strictly",
                table,
                "points",
            )
    return Signal(np.array(ts), np.array(vs), name), src, unit_seen()
