"""System files: a TOML description of an LS system built from components (issue 17, item 4).

::

    [system]
    pump = "thesis"                 # a named set or a set file (relative to this file):
                                    # the pump and its fluid
    name = "my-excavator"           # optional (default: the file's stem)
    title = "DFR pump, LS line, two sections"
    source = "machine data sheet"   # the default citation of every value below

    [pressure_cutoff]               # optional: the DR spool (component pressure_cutoff)
    setting = "250 bar"

    [relief]                        # optional: pump-line relief valve
    cracking_pressure = "280 bar"

    [hose]                          # optional: pump to valve block
    length = "2 m"
    inner_diameter = "12 mm"
    segments = 2                    # a structural option (OptionSpec)

    [ls_line]                       # optional: highest load pressure to the pump's LS port
    volume = "0.05 L"
    nozzle_diameter = { value = 0.8, unit = "mm", source = "drawing 12-3" }
    bleed_diameter = "0.5 mm"       # 0 = no bleed

    [[section]]                     # any number of consumers
    name = "boom"
    area = "20 mm^2"
    compensator = "pre"             # none | pre | post
    [section.cylinder]              # exactly one of cylinder, motor, pressure
    bore = "80 mm"
    rod = "45 mm"
    stroke = "1 m"
    mass = "1500 kg"

The keys of a table are the component's :class:`~lspump.model.components.base.OptionSpec`
keys (structural choices: ``segments``, ``lag``, ``compensator``, ``load`` ...) and its
:class:`~lspump.model.components.base.ParamSpec` keys (values: a bare number in SI, a text with
a unit ``"0.8 mm"``, or a table ``{ value, unit, source }`` as in parameter sets); both are read
from the registered component classes (:data:`~lspump.model.components.base.COMPONENT_TYPES`),
so a new key of a component is a key of system files without a change here. A section's load
sub-table merges into the section: ``boom.area`` and ``boom.mass`` are both keys of the
component ``boom``.

Wiring (docs/components.md, "Wiring conventions"): tank ``T``; pump ``P`` = "P", ``C`` = "C",
``X`` = "C" (or "X" with a pressure cut-off, which owns it), ``LS`` = "LS" with an LS line, else
"LSH" (sections) or "L" (no sections); relief ``a`` = "P", ``b`` = "T"; hose ``a`` = "P",
``b`` = "VB"; LS line ``a`` = "LSH" (sections) or "L", ``b`` = "LS"; section ``in`` = "VB" (with a
hose) or "P"; a ``shuttle`` (``inputs`` = the number of sections) joins the sections' ``NAME.LS``
into "LSH". Without sections the pump set's own load stays: the thesis's FCV from "P" to "L"
and its motor (or, for a test-bed set, its measured pressure) at "L". A file with only
``[system]`` is the pump set's own circuit (``circuit`` None: the thesis model itself).

Every problem is an :class:`~lspump.errors.LspumpError` naming the file, the table and the key
(``system.toml: [ls_line] nozle_diameter: unknown key (did you mean nozzle_diameter?) ...``).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
import warnings
from pathlib import Path
from typing import Any, Mapping

from .._check import is_real
from .._toml import parse, read_text
from ..errors import LspumpError, LspumpTypeError, ParameterRangeWarning
from ..units import parse_quantity, to_si
from .components.base import COMPONENT_TYPES, TANK, ComponentSpec

# The pump set's reader and the result type come from lspump.model.sets, which imports this
# module (its ``load`` reads system files) and binds them here at its import (the package
# lspump.model imports sets first): the modules of the package form no import cycle.
_SETS: dict[str, Any] = {}


def bind_sets(load_set, parameter_set) -> None:
    """Called once by :mod:`lspump.model.sets`: its ``load_set`` and ``ParameterSet``.

    Parameters
    ----------
    load_set : callable
        :func:`lspump.model.sets.load_set`.
    parameter_set : type
        :class:`lspump.model.sets.ParameterSet`.
    """
    _SETS["load_set"] = load_set
    _SETS["ParameterSet"] = parameter_set


__all__ = [
    "load_system",
    "is_system_file",
    "bind_sets",
    "SYSTEM_KEYS",
    "COMPONENT_TABLES",
    "LOADS",
]

#: the keys of the ``[system]`` table
SYSTEM_KEYS = ("pump", "name", "title", "source", "notes")
#: the single-component tables (each a component of that type and name), in circuit order
COMPONENT_TABLES = ("pressure_cutoff", "relief", "hose", "ls_line")
#: a section's load sub-tables (its option ``load``)
LOADS = ("cylinder", "motor", "pressure")
_ENTRY_KEYS = ("value", "unit", "source", "note")


def _components_loaded() -> None:
    from . import components  # noqa: F401  (registers the built-in types)


def _hint(name: str, valid) -> str:
    close = difflib.get_close_matches(str(name), list(valid), n=1, cutoff=0.5)
    return f" (did you mean {close[0]}?)" if close else ""


def is_system_file(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a TOML file with a ``[system]`` table (a system file, not a set).

    Parameters
    ----------
    path : str or path-like
        A file path; anything that is not a readable ``.toml`` file gives ``False``.
    """
    try:
        p = Path(path)
        if p.suffix.lower() != ".toml" or not p.is_file():
            return False
        import tomllib

        return isinstance(tomllib.loads(p.read_text(encoding="utf-8")).get("system"), dict)
    except (OSError, ValueError, TypeError):
        return False


class _Reader:
    """Errors that name the file, the table and the key."""

    def __init__(self, where: str):
        self.where = where

    def error(self, table: str, key: str | None, msg: str, **kw) -> LspumpError:
        place = f"[{table}]" + (f" {key}" if key else "")
        return LspumpError(f"{self.where}: {place}: {msg}", **kw)


def _quantity(text: str, unit: str, what: str) -> float:
    """A text with a unit in SI; the component's own SI unit written out (``"0.01 N m s/rad"``)
    is accepted as it is."""
    si = unit if unit and unit != "-" else None
    try:
        return parse_quantity(text, si, what=what)
    except LspumpError:
        t = text.strip()
        if si and t.endswith(si):
            num = t[: -len(si)].strip()
            try:
                return float(num)
            except ValueError:
                pass
        raise


def _value(spec, entry: Any, what: str, rd: _Reader, table: str, key: str) -> tuple[float, str]:
    """``(SI value, source or "")`` of one parameter entry: a number (SI), a text with a unit,
    or ``{ value, unit, source }``; checked against the component's physical range."""
    from .system import check_value

    source = ""
    unit_si = spec.unit if spec.unit else "-"
    try:
        if isinstance(entry, dict):
            extra = [k for k in entry if k not in _ENTRY_KEYS]
            if extra:
                raise LspumpError(
                    f"unknown field {extra[0]!r}{_hint(extra[0], _ENTRY_KEYS)}; an entry is "
                    '{ value = ..., unit = "...", source = "..." }'
                )
            if "value" not in entry:
                raise LspumpError("the entry has no 'value'")
            value, unit = entry["value"], entry.get("unit")
            if "source" in entry:
                if not isinstance(entry["source"], str):
                    raise LspumpError(f"source must be a text, got {entry['source']!r}")
                source = entry["source"]
            if unit is not None and not isinstance(unit, str):
                raise LspumpError(f"unit must be a text such as {unit_si!r}, got {unit!r}")
            if isinstance(value, str):
                v = _quantity(f"{value} {unit}" if unit else value, spec.unit, what)
            elif not is_real(value) or isinstance(value, bool):
                raise LspumpError(f"value must be a number, got {type(value).__name__} {value!r}")
            elif unit is None or unit == spec.unit:
                v = float(value)
            else:
                try:
                    v = to_si(
                        float(value), unit, spec.unit if spec.unit != "-" else None, what=what
                    )
                except LspumpError:
                    v = _quantity(f"{value} {unit}", spec.unit, what)
        elif isinstance(entry, str):
            v = _quantity(entry, spec.unit, what)
        elif is_real(entry) and not isinstance(entry, bool):
            v = float(entry)
        else:
            raise LspumpError(
                f"expected a number (SI), a text with a unit or a table "
                f"{{ value, unit, source }}, got {type(entry).__name__} {entry!r}"
            )
        if not math.isfinite(v) or not spec.contains(v):
            u = f" {spec.unit}" if spec.unit and spec.unit != "-" else ""
            raise LspumpError(
                f"{v:g}{u} is outside the physical range {spec.range_text()} ({spec.description})"
            )
        v = check_value(spec, v, what)
    except LspumpError as e:
        msg = str(e)
        for prefix in (f"{what}: ", f"parameter {what} "):
            if msg.startswith(prefix):
                msg = msg[len(prefix) :]
        raise rd.error(
            table, key, msg, argument=what, value=entry, valid=spec.range_text()
        ) from None
    return v, source


def _option(spec, value: Any, rd: _Reader, table: str, key: str) -> Any:
    """A structural option's value checked against its OptionSpec."""
    if spec.choices is not None:
        if value not in spec.choices or isinstance(value, bool) != isinstance(
            spec.choices[0], bool
        ):
            raise rd.error(
                table,
                key,
                f"{value!r} is not one of {', '.join(map(repr, spec.choices))}"
                f"{_hint(value, [str(c) for c in spec.choices]) if isinstance(value, str) else ''}",
                argument=key,
                value=value,
            )
        return value
    d = spec.default
    if isinstance(d, bool):
        if not isinstance(value, bool):
            raise rd.error(table, key, f"must be true or false, got {value!r}", argument=key)
        return value
    if isinstance(d, int):
        lo, hi = spec.int_range
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise rd.error(
                table, key, f"must be a whole number in {lo} .. {hi}, got {value!r}", argument=key
            )
        return value
    if isinstance(d, float):
        if not is_real(value) or isinstance(value, bool):
            raise rd.error(table, key, f"must be a number, got {value!r}", argument=key)
        return float(value)
    if isinstance(d, str) and not isinstance(value, str):
        raise rd.error(table, key, f"must be a text, got {value!r}", argument=key)
    return value


def _component(
    typ: str,
    name: str,
    body: Mapping[str, Any],
    ports: dict[str, str],
    rd: _Reader,
    table: str,
    default_source: str,
    fixed_options: Mapping[str, Any] | None = None,
) -> tuple[ComponentSpec, dict[str, str]]:
    """The :class:`ComponentSpec` of one table (options split from parameter values, each
    checked) and the sources of its values ``{COMPONENT.KEY: source}``."""
    if typ not in COMPONENT_TYPES:
        raise rd.error(
            table,
            None,
            f"the component type {typ!r} is not available in this lspump (registered types: "
            f"{', '.join(sorted(COMPONENT_TYPES))})",
        )
    cls = COMPONENT_TYPES[typ]
    opt_specs = {o.key: o for o in cls.options}
    options: dict[str, Any] = dict(fixed_options or {})
    rest: dict[str, Any] = {}
    for k, v in body.items():
        if k in opt_specs and k not in options:
            options[k] = _option(opt_specs[k], v, rd, table, k)
        else:
            rest[k] = v
    try:
        inst = cls(name, options, ports)
    except LspumpError as e:
        raise rd.error(
            table, e.argument.partition(".")[2] if e.argument else None, str(e)
        ) from None
    specs = {p.key: p for p in inst.parameters}
    valid = list(specs) + [k for k in opt_specs if k not in (fixed_options or {})]
    for k in rest:
        if k not in specs:
            raise rd.error(
                table,
                k,
                f"unknown key{_hint(k, valid)}; the keys of {typ} {name}: "
                f"{', '.join(valid) or 'none'}",
                argument=k,
                valid=", ".join(valid),
            )
    values: list[tuple[str, float]] = []
    sources: dict[str, str] = {}
    for key, spec in specs.items():
        if key in rest:
            v, src = _value(spec, rest[key], f"{name}.{key}", rd, table, key)
            sources[f"{name}.{key}"] = src or default_source
        elif spec.default is None:
            raise rd.error(
                table,
                key,
                f"missing required parameter ({spec.description} [{spec.unit}], physical "
                f"range {spec.range_text()})",
                argument=f"{name}.{key}",
            )
        else:
            v = float(spec.default)
            sources[f"{name}.{key}"] = f"default ({spec.source})" if spec.source else "default"
        values.append((key, v))
    missing_ports = [p for p, n in inst.ports.items() if not n]
    if missing_ports:
        raise rd.error(
            table,
            None,
            f"{typ} {name}: port {missing_ports[0]!r} has no node in the wiring conventions of "
            "system files (docs/components.md)",
        )
    spec_ = ComponentSpec(
        typ,
        name,
        tuple(sorted(inst.opt.items())),
        tuple(sorted(inst.ports.items())),
        tuple(values),
    )
    return spec_, sources


def _ports(typ: str, mapping: Mapping[str, str], options: Mapping[str, Any] | None = None):
    """The port-to-node wiring of a component: ``mapping`` for its named ports, ``T`` for a
    port named ``T``; the port names are the instance's (they may follow an option)."""
    out = dict(mapping)
    cls = COMPONENT_TYPES.get(typ)
    if cls is not None:
        keys = {o.key for o in cls.options}
        opts = {k: v for k, v in (options or {}).items() if k in keys}
        try:
            names = cls("_", opts, {}).port_names
        except LspumpError:
            names = cls.port_names
        if isinstance(names, (tuple, list)) and TANK in names:
            out.setdefault(TANK, TANK)
    return out


def load_system(path: str | os.PathLike, overrides: Mapping[str, Any] | None = None):
    """Read a system file (see the module docstring) into a
    :class:`~lspump.model.sets.ParameterSet` whose ``params.circuit`` is the system (``None``
    for a file with only ``[system]``).

    Parameters
    ----------
    path : str or path-like
        The system file (``.toml`` with a ``[system]`` table).
    overrides : mapping of str to number or str, optional
        ``{key: value}`` changes on top: the pump set's keys (``margin``) and component keys
        ``COMPONENT.KEY`` (``ls_line.nozzle_diameter``), numbers [SI] or texts with a unit.

    Returns
    -------
    lspump.model.sets.ParameterSet
        ``name`` (``[system] name`` or the file's stem), ``params`` (the pump set's values and
        the circuit), ``meta`` (the ``[system]`` table and ``system`` = the file), ``sources``
        (every value's citation: the pump set's keys and ``COMPONENT.KEY``), ``path``.

    Raises
    ------
    LspumpError
        A missing or unreadable file, not TOML, an unknown table, component type or key (with
        the nearest name), a missing required parameter, two loads on one section, a
        compensator outside a section, a duplicate name, a value outside its physical range or
        with a unit of another dimension; the message names the file, the table and the key.
    """
    _components_loaded()
    if not isinstance(path, (str, os.PathLike)) or str(path).strip() == "":
        raise LspumpTypeError(f"a system file is a .toml path, got {path!r}")
    if overrides is not None and not isinstance(overrides, Mapping):
        raise LspumpTypeError(
            f"overrides must be a mapping such as {{'ls_line.volume': '0.1 L'}}, got "
            f"{type(overrides).__name__}"
        )
    p = Path(path)
    where = f"system file {p}"
    doc = parse(read_text(p, "system file"), where)
    rd = _Reader(where)
    tables = ("system", "pump", *COMPONENT_TABLES, "section")
    for t, body in doc.items():
        if t not in tables:
            if t == "compensator" or t in ("compensator_setting",):
                raise rd.error(
                    t,
                    None,
                    'a compensator belongs to a section: give compensator = "pre" (or '
                    '"post") and its keys in a [[section]]',
                )
            if t in COMPONENT_TYPES and t in LOADS:
                raise rd.error(
                    t,
                    None,
                    f"a {t} load belongs to a section: write it as [section.{t}] under a "
                    "[[section]] with a name",
                )
            raise rd.error(
                t,
                None,
                f"unknown table{_hint(t, tables)}; tables: [system], [pump], "
                + ", ".join(f"[{x}]" for x in COMPONENT_TABLES)
                + ", [[section]]",
            )
        if t == "section":
            if not isinstance(body, list):
                raise rd.error(t, None, "write sections as [[section]] (an array of tables)")
        elif not isinstance(body, dict):
            raise rd.error(t, None, f"must be a table ([{t}]), got {type(body).__name__} {body!r}")
    sysd = doc.get("system")
    if sysd is None:
        raise LspumpError(f'{where}: no [system] table (it names the pump: pump = "thesis")')
    for k, v in sysd.items():
        if k == "compensator":
            raise rd.error("system", k, "a compensator belongs to a section ([[section]])")
        if k not in SYSTEM_KEYS:
            raise rd.error(
                "system", k, f"unknown key{_hint(k, SYSTEM_KEYS)}; keys: {', '.join(SYSTEM_KEYS)}"
            )
        if not isinstance(v, str):
            raise rd.error("system", k, f"must be a text, got {type(v).__name__} {v!r}")
    if "pump" not in sysd:
        raise rd.error("system", "pump", "missing: the pump set (a named set or a set file)")
    # [pump]: the pump component's structural options (its values are the pump set's)
    pump_opts: dict[str, Any] = {}
    pump_specs = {o.key: o for o in COMPONENT_TYPES["pump"].options}
    for k, v in doc.get("pump", {}).items():
        if k not in pump_specs:
            raise rd.error(
                "pump",
                k,
                f"unknown option{_hint(k, list(pump_specs))}; options: {', '.join(pump_specs)} "
                "(the pump's values come from the pump set: [system] pump, --set KEY=...)",
            )
        o = pump_specs[k]
        if o.choices is not None and (
            v not in o.choices or isinstance(v, bool) != isinstance(o.default, bool)
        ):
            raise rd.error("pump", k, f"must be one of {', '.join(map(str, o.choices))}, got {v!r}")
        pump_opts[k] = v
    pump_ref = sysd["pump"]
    ref: str = pump_ref
    pr = Path(pump_ref)
    if pump_ref.lower().endswith(".toml") or os.sep in pump_ref:
        ref = str(pr if pr.is_absolute() else p.resolve().parent / pr)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ParameterRangeWarning)  # reported once below
            pset = _SETS["load_set"](ref)
    except LspumpError as e:
        raise rd.error("system", "pump", str(e)) from None
    name = sysd.get("name") or p.stem
    default_source = sysd.get("source") or where
    meta = dict(sysd)
    meta["system"] = str(p)
    sources = dict(pset.sources)
    plain = {k: v for k, v in (overrides or {}).items() if "." not in str(k)}
    own = {k: v for k, v in (overrides or {}).items() if "." in str(k)}
    sections = doc.get("section", [])
    has_components = any(t in doc for t in COMPONENT_TABLES) or bool(sections)
    base = pset.params
    if not has_components:
        if own:
            key = next(iter(own))
            raise LspumpError(
                f"--set {key}: the system {where} has no components (only [system]): "
                f"no component {key.partition('.')[0]!r}",
                argument=key,
            )
        params = base.with_overrides(plain) if plain else base
        return _finish(name, params, meta, sources, overrides, p, plain)

    # ------------------------------------------------------------------ circuit
    names_seen: dict[str, str] = {}

    def claim(nm: str, table: str, key: str | None) -> None:
        if not isinstance(nm, str) or not nm.strip():
            raise rd.error(table, key, f"a name is a non-empty text, got {nm!r}")
        if "." in nm or nm in ("T", "P", "C", "X", "L", "LS", "LSH", "VB"):
            raise rd.error(table, key, f"{nm!r} cannot name a component (no dots; not a node name)")
        if nm in names_seen:
            raise rd.error(
                table, key, f"duplicate name {nm!r} (also the {names_seen[nm]})", argument=nm
            )
        names_seen[nm] = table

    for reserved in ("pump", "fcv", "shuttle", "motor", "load"):
        names_seen[reserved] = f"system's own component {reserved}"
    for t in COMPONENT_TABLES:
        if t in doc:
            names_seen.setdefault(t, f"[{t}] table")
    cutoff, ls_line = "pressure_cutoff" in doc, "ls_line" in doc
    hose = "hose" in doc
    if sections:
        pump_ls = "LS" if ls_line else "LSH"
    else:
        pump_ls = "LS" if ls_line else "L"
    # with an LS line the spool's displaced flow enters the line (the nozzle damps it),
    # unless [pump] spool_displacement = false says otherwise
    pump_options = {**({"spool_displacement": True} if ls_line else {}), **pump_opts}
    comps: list[ComponentSpec] = [
        ComponentSpec(
            "pump",
            "pump",
            tuple(sorted(pump_options.items())),
            tuple(sorted({"P": "P", "C": "C", "X": "X" if cutoff else "C", "LS": pump_ls}.items())),
            (),
        )
    ]
    ports = {
        "pressure_cutoff": {"P": "P", "X": "X", "C": "C", "T": TANK},
        "relief": {"a": "P", "b": TANK},
        "hose": {"a": "P", "b": "VB"},
        "ls_line": {"a": "LSH" if sections else "L", "b": "LS"},
    }
    for t in ("pressure_cutoff", "relief", "hose"):
        if t in doc:
            c, src = _component(t, t, doc[t], _ports(t, ports[t], doc[t]), rd, t, default_source)
            comps.append(c)
            sources.update(src)
    if not sections:
        # the thesis's FCV takes its oil at the valve block: after the hose when there is one
        comps.append(
            ComponentSpec("fcv", "fcv", (), (("a", "VB" if hose else "P"), ("b", "L")), ())
        )
        if base.load_model == "testbed":
            comps.append(ComponentSpec("pressure", "load", (("thesis", True),), (("a", "L"),), ()))
        else:
            comps.append(ComponentSpec("motor", "motor", (("thesis", True),), (("a", "L"),), ()))
    else:
        inlet = "VB" if hose else "P"
        sec_names: list[str] = []
        for i, body in enumerate(sections):
            table = "section"
            if not isinstance(body, dict):
                raise rd.error(table, None, f"section {i + 1} is not a table")
            nm = body.get("name")
            if nm is None:
                raise rd.error(table, "name", f"section {i + 1} has no name")
            claim(nm, table, "name")
            table = f"section {nm}"
            loads = [k for k in LOADS if k in body]
            others = [
                k
                for k, v in body.items()
                if isinstance(v, dict) and k not in LOADS and not _is_entry(v)
            ]
            if others:
                k = others[0]
                if k == "compensator":
                    raise rd.error(
                        table, k, 'a compensator is a key of the section: compensator = "pre"'
                    )
                raise rd.error(
                    table,
                    k,
                    f"unknown load table [section.{k}]{_hint(k, LOADS)}; loads: "
                    + ", ".join(f"[section.{x}]" for x in LOADS),
                )
            if len(loads) > 1:
                raise rd.error(
                    table,
                    loads[1],
                    f"two loads on one section ([section.{loads[0]}] and [section.{loads[1]}]); "
                    "give one load per section",
                )
            given = body.get("load")
            if given is not None and loads and given != loads[0]:
                raise rd.error(
                    table,
                    "load",
                    f"load = {given!r} but the load table is [section.{loads[0]}]: two loads "
                    "on one section",
                )
            load = loads[0] if loads else given
            if load is None:
                raise rd.error(
                    table,
                    None,
                    "no load: give one of " + ", ".join(f"[section.{x}]" for x in LOADS),
                )
            if load not in LOADS:
                raise rd.error(
                    table,
                    "load",
                    f"unknown load {load!r}{_hint(load, LOADS)}; loads: {', '.join(LOADS)}",
                )
            merged: dict[str, Any] = {}
            for k, v in body.items():
                if k in ("name", "load") or k in LOADS:
                    continue
                merged[k] = v
            load_body = body.get(load) or {}
            if not isinstance(load_body, dict):
                raise rd.error(
                    table,
                    load,
                    f"must be a table [section.{load}] of the load's keys, got "
                    f"{type(load_body).__name__} {load_body!r}",
                )
            for k, v in load_body.items():
                if k in merged:
                    raise rd.error(
                        table,
                        k,
                        f"given both in the section and in [section.{load}]: give it once",
                    )
                merged[k] = v
            fixed = {"load": load}
            c, src = _component(
                "section",
                nm,
                merged,
                _ports("section", {"in": inlet}, {**merged, **fixed}),
                rd,
                table,
                default_source,
                fixed_options=fixed,
            )
            comps.append(c)
            sources.update(src)
            sec_names.append(nm)
        shuttle_ports = {f"in{j + 1}": f"{s}.LS" for j, s in enumerate(sec_names)}
        shuttle_ports["out"] = "LSH"
        c, src = _component(
            "shuttle",
            "shuttle",
            {},
            shuttle_ports,
            rd,
            "section",
            default_source,
            fixed_options={"inputs": len(sec_names)},
        )
        comps.append(c)
        sources.update(src)
    if ls_line:
        c, src = _component(
            "ls_line",
            "ls_line",
            doc["ls_line"],
            _ports("ls_line", ports["ls_line"], doc["ls_line"]),
            rd,
            "ls_line",
            default_source,
        )
        comps.append(c)
        sources.update(src)
    from .system import Circuit

    circuit = Circuit(tuple(comps), str(p))
    try:
        params = dataclasses.replace(base, circuit=circuit)
    except LspumpError as e:
        raise LspumpError(f"{where}: {e}") from None
    if plain or own:
        params = params.with_overrides({**plain, **own})
    return _finish(name, params, meta, sources, overrides, p, {**plain, **own})


def _is_entry(v: Mapping[str, Any]) -> bool:
    """A ``{ value, unit, source }`` entry (not a sub-table)."""
    return "value" in v and all(k in _ENTRY_KEYS for k in v)


def _finish(name, params, meta, sources, overrides, path: Path, applied):
    for k in applied:
        sources[k] = f"override {k}={applied[k]}"
    for msg in params.atypical():
        warnings.warn(ParameterRangeWarning(msg), stacklevel=3)
    if params.circuit is not None:
        sysm = params.system
        for c in params.circuit.components:
            inst = sysm.component(c.name)
            if inst.legacy:
                continue
            for ps in inst.parameters:
                v = c.value(ps.key)
                if not ps.contains(v, "typical"):
                    warnings.warn(
                        ParameterRangeWarning(
                            f"parameter {c.name}.{ps.key} ({ps.description}) = {v:g} {ps.unit} "
                            f"is outside the typical range {ps.range_text('typical')}"
                        ),
                        stacklevel=3,
                    )
    return _SETS["ParameterSet"](
        name=name,
        params=params,
        meta=meta,
        sources=sources,
        overrides=dict(overrides or {}),
        path=str(path),
    )
