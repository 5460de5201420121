"""Parameter sets as cited data: TOML files with a source and a unit beside every value.

Each built-in set is a file under ``lspump/model/data`` with a ``[meta]`` table citing its source
in the thesis (App. C, Table 2, Ch. 6) and in docs/reconciliations.md. A set may name a ``base``
set (a built-in name, or a ``.toml`` path relative to the file) and override some of its values
(``thesis`` = ``appendix-c`` with the reconciled load volume; the scenarios = ``thesis`` with one
piston area scaled). User files follow the same format::

    [meta]
    name = "my-pump"
    base = "thesis"
    source = "supplier data sheet"

    [parameters]
    k_spool = { value = 20, unit = "N/mm", source = "data sheet p. 3" }
    margin = "25 bar"          # a text with a unit, or a bare SI number

y_p is not listed anywhere in the thesis (reconciliation R4): a set may declare
``[derive] y_p = { control_pressure = ..., unit = "Pa" }``; y_p is then solved so that the
model's regulating-branch equilibrium has that control pressure (:mod:`lspump.model.statics`).
A set that inherits from a base keeps the base's y_p (a spring is hardware: changing a piston
area in Ch. 6 does not re-tune the spring), unless it declares its own ``[derive]`` or ``y_p``.

Every problem with a file is an :class:`~lspump.errors.LspumpError` naming the file, the table
and key, and what was expected.
"""

from __future__ import annotations

import dataclasses
import difflib
import os
import warnings
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Mapping, cast

from .._check import is_real
from .._toml import decode, parse, read_text
from ..errors import LspumpError, LspumpTypeError, ParameterRangeWarning
from ..units import parse_quantity, to_si
from .parameters import LOAD_MODELS, Parameters, check_key, override_value

__all__ = [
    "ParameterSet",
    "load_set",
    "load",
    "list_sets",
    "thesis",
    "parse_assignments",
    "as_params",
]

_META_KEYS = ("name", "base", "title", "source", "notes", "load_model")
_ENTRY_KEYS = ("value", "unit", "source", "note")
_TABLES = ("meta", "parameters", "derive")


@dataclass(frozen=True)
class ParameterSet:
    """A named, cited parameter set: the validated :class:`Parameters`, its ``[meta]``, the
    source of every value, and the overrides applied on top (``--set``, kept as given).

    Parameters
    ----------
    name : str
        The set's name (``[meta] name``, or the built-in name).
    params : Parameters
        The validated parameters [SI], overrides applied.
    meta : mapping
        The file's ``[meta]`` table.
    sources : mapping of str to str
        The citation of every value, by key.
    overrides : mapping
        The overrides applied on top, as given (numbers [SI] or strings with a unit).
    path : str
        The file the set was read from ("" for a built-in set).
    """

    name: str
    params: Parameters
    meta: Mapping[str, Any]
    sources: Mapping[str, str]  # per-key citation
    overrides: Mapping[str, Any] = field(default_factory=dict)
    path: str = ""


def _data_dir():
    return resources.files("lspump.model") / "data"


def list_sets() -> list[str]:
    """Names of the built-in parameter sets."""
    return sorted(p.name[:-5] for p in _data_dir().iterdir() if p.name.endswith(".toml"))


def _decode(raw: bytes, where: str) -> dict:
    return parse(decode(raw, where), where)


def _read_toml(
    name_or_path: str | os.PathLike, relative_to: Path | None = None
) -> tuple[dict, str, Path | None]:
    """``(document, where, path)`` of a built-in set name or a TOML file."""
    if not isinstance(name_or_path, (str, os.PathLike)) or str(name_or_path).strip() == "":
        raise LspumpTypeError(
            f"a parameter set is a built-in name or a .toml path, got {name_or_path!r}"
        )
    text = str(name_or_path)
    p = Path(text)
    if relative_to is not None and not p.is_absolute():
        p = relative_to / p
    if p.suffix.lower() == ".toml" or os.sep in text or p.is_file():
        where = f"parameter file {p}"
        return parse(read_text(p, "parameter file"), where), where, p.resolve()
    res = _data_dir() / f"{text}.toml"
    if not res.is_file():
        close = difflib.get_close_matches(text, list_sets(), n=3, cutoff=0.4)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise LspumpError(
            f"unknown parameter set {text!r} (not a built-in set nor a .toml file)"
            f"{hint}; built-in sets: {', '.join(list_sets())}"
        )
    return _decode(res.read_bytes(), f"built-in set {text}"), f"lspump/model/data/{text}.toml", None


def _check_structure(doc: dict, where: str) -> None:
    unknown = [k for k in doc if k not in _TABLES]
    if unknown:
        raise LspumpError(
            f"{where}: unknown table(s) or top-level key(s) {sorted(unknown)}; "
            "use [meta], [parameters], [derive]"
        )
    for t in _TABLES:
        if t in doc and not isinstance(doc[t], dict):
            raise LspumpError(
                f"{where}: '{t}' must be a table ([{t}]), got {type(doc[t]).__name__} {doc[t]!r}"
            )
    for k, v in doc.get("meta", {}).items():
        if k not in _META_KEYS:
            close = difflib.get_close_matches(k, _META_KEYS, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise LspumpError(
                f"{where}: [meta] has an unknown key {k!r}{hint}; known keys: "
                f"{', '.join(_META_KEYS)}"
            )
        if not isinstance(v, str):
            raise LspumpError(f"{where}: [meta] {k} must be a text, got {type(v).__name__} {v!r}")
    lm = doc.get("meta", {}).get("load_model")
    if lm is not None and lm not in LOAD_MODELS:
        raise LspumpError(f"{where}: [meta] load_model = {lm!r}; use 'motor' or 'testbed'")


def _value_si(key: str, entry: Any, where: str) -> Any:
    """The SI value of one ``[parameters]`` entry: a number (SI), a text with a unit, or a
    table ``{ value, unit, source }``."""
    what = f"{where}: [parameters] {key}"
    try:
        f = check_key(key)
    except LspumpError as e:
        raise LspumpError(f"{where}: [parameters] {e}") from None
    md = f.metadata
    if md["check"] == "choice":
        v = entry.get("value") if isinstance(entry, dict) else entry
        if v not in LOAD_MODELS:
            raise LspumpError(f"{what}: {v!r} is not one of {', '.join(LOAD_MODELS)}")
        return v
    si_unit = md["unit"] or "-"
    if isinstance(entry, dict):
        extra = [k for k in entry if k not in _ENTRY_KEYS]
        if extra:
            raise LspumpError(
                f"{what}: unknown field(s) {extra}; an entry is "
                '{ value = ..., unit = "...", source = "..." }'
            )
        if "value" not in entry:
            raise LspumpError(f"{what}: has no 'value'")
        value, unit = entry["value"], entry.get("unit", si_unit)
        if not isinstance(unit, str):
            raise LspumpError(
                f"{what}: unit must be a text such as {si_unit!r}, got "
                f"{type(unit).__name__} {unit!r}"
            )
        if "source" in entry and not isinstance(entry["source"], str):
            raise LspumpError(f"{what}: source must be a text, got {entry['source']!r}")
        if not is_real(value):
            raise LspumpError(
                f"{what}: value must be a number, got {type(value).__name__} {value!r}",
                argument=key,
                value=value,
                valid="a number",
            )
        return to_si(cast(float, value), unit, si_unit, what=what)  # a checked Real
    if isinstance(entry, str):
        return parse_quantity(entry, md["unit"] or None, what=what)
    if not is_real(entry):
        raise LspumpError(
            f"{what}: expected a number, a text with a unit or a table "
            f"{{ value, unit, source }}, got {type(entry).__name__} {entry!r}",
            argument=key,
            value=entry,
            valid="a number, a text with a unit or a table { value, unit, source }",
        )
    return float(entry)


class _CircularBase(LspumpError):
    """A parameter set's ``base`` chain loops back on itself (the message names the chain)."""


def _resolve(
    name_or_path, relative_to: Path | None, stack: tuple[str, ...]
) -> tuple[dict[str, Any], dict[str, str], dict, str, Path | None]:
    """Values (SI, y_p derived), sources, meta, where and path of a set and its bases."""
    from .statics import derive_y_p

    doc, where, path = _read_toml(name_or_path, relative_to)
    ident = str(path) if path is not None else where
    if ident in stack:
        chain = " -> ".join([*stack, ident])
        raise _CircularBase(f"{where}: its 'base' chain is circular ({chain})")
    _check_structure(doc, where)
    meta = dict(doc.get("meta", {}))
    values: dict[str, Any] = {}
    sources: dict[str, str] = {}
    base = meta.get("base")
    if base:
        try:
            bvals, bsrc, _, _, _ = _resolve(base, path.parent if path else None, (*stack, ident))
        except _CircularBase:
            raise  # already names the whole chain
        except LspumpError as e:
            raise LspumpError(f"{where}: base {base!r}: {e}") from None
        values.update(bvals)
        sources.update(bsrc)
    for key, entry in doc.get("parameters", {}).items():
        values[key] = _value_si(key, entry, where)
        src = entry.get("source") if isinstance(entry, dict) else None
        sources[key] = src or meta.get("source", where)
    derive = doc.get("derive", {})
    for k in derive:
        if k != "y_p":
            raise LspumpError(f"{where}: [derive] {k}: only y_p can be derived")
    if "y_p" in derive:
        values.setdefault("y_p", 0.0)
    missing = [
        f.name
        for f in dataclasses.fields(Parameters)
        if f.name not in values and f.default is dataclasses.MISSING
    ]
    if missing:
        raise LspumpError(
            f"{where}: missing parameter(s) {', '.join(missing)} (give them in "
            "[parameters] or name a complete 'base' set)"
        )
    try:
        params = Parameters(**values)
    except LspumpError as e:
        raise LspumpError(f"{where}: {e}") from None
    if "y_p" in derive:
        spec = derive["y_p"]
        if not isinstance(spec, dict) or "control_pressure" not in spec:
            raise LspumpError(
                f'{where}: [derive] y_p must be a table {{ control_pressure = ..., unit = "Pa" }}'
            )
        unit = spec.get("unit", "Pa")
        if not isinstance(unit, str):
            raise LspumpError(f"{where}: [derive] y_p unit must be a text, got {unit!r}")
        x2 = to_si(spec["control_pressure"], unit, "Pa", what=f"{where}: [derive] y_p")
        try:
            params = params.replace(y_p=derive_y_p(params, x2))
        except LspumpError as e:
            raise LspumpError(f"{where}: [derive] y_p: {e}") from None
        values["y_p"] = params.y_p
        sources["y_p"] = str(spec.get("source", "derived"))
    if meta.get("load_model"):
        values["load_model"] = meta["load_model"]
    return values, sources, meta, where, path


def load_set(
    name_or_path: str | os.PathLike = "thesis", overrides: Mapping[str, Any] | None = None
) -> ParameterSet:
    """Load a built-in set by name, or a TOML file by path, and apply ``overrides``.

    Overrides are applied after y_p has been derived (a user changing the FCV area does not
    re-tune the bias spring); override ``y_p`` itself to change it. Values outside their
    typical range are reported as :class:`~lspump.errors.ParameterRangeWarning`.

    Parameters
    ----------
    name_or_path : str or path-like
        A built-in set name (:func:`list_sets`: ``"thesis"``, ``"thesis-scenario2"``, ...) or
        the path of a TOML set file.
    overrides : mapping of str to number or str, optional
        ``{key: value}`` applied on top: numbers in SI, or strings with a unit
        (``{"margin": "21bar", "omega_p": "1500rpm"}``).
    """
    if overrides is not None and not isinstance(overrides, Mapping):
        raise LspumpTypeError(
            f"overrides must be a mapping such as {{'margin': '21bar'}}, got "
            f"{type(overrides).__name__}"
        )
    values, sources, meta, where, path = _resolve(name_or_path, None, ())
    params = Parameters(**values)
    if overrides:
        changes = {k: override_value(k, v) for k, v in overrides.items() if "." not in k}
        own = {k: v for k, v in overrides.items() if "." in k}
        params = dataclasses.replace(params, **changes)
        if own:  # COMPONENT.KEY: a set has no components (the error says so)
            params = params.with_overrides(own)
        for k in overrides:
            sources[k] = f"override {k}={overrides[k]}"
    for msg in params.atypical():
        warnings.warn(ParameterRangeWarning(msg), stacklevel=2)
    name = meta.get("name", str(name_or_path))
    return ParameterSet(
        name=name,
        params=params,
        meta=meta,
        sources=sources,
        overrides=dict(overrides or {}),
        path=str(path) if path else where,
    )


#: the suffixes of the results lspump writes (:func:`lspump.results.load_result`)
RESULT_SUFFIXES = (".json", ".parquet")


def _names_a_result(name_or_path: Any) -> bool:
    """True when ``name_or_path`` is a saved result rather than a parameter set: a path ending
    ``.json`` or ``.parquet``, or a folder (a campaign store; a bare name that is also a
    built-in set stays the set)."""
    if not isinstance(name_or_path, (str, os.PathLike)):
        return False
    p = Path(name_or_path)
    suffix = p.suffix.lower()
    if suffix in RESULT_SUFFIXES:
        return True
    if suffix == ".toml" or not p.is_dir():
        return False
    return not (isinstance(name_or_path, str) and name_or_path in list_sets())


def load(
    name_or_path: str | os.PathLike = "thesis", overrides: Mapping[str, Any] | None = None
) -> Any:
    """A parameter set's :class:`Parameters`, or a result lspump saved.

    Parameters
    ----------
    name_or_path : str or path
        * a built-in set's name (``"thesis"``, :func:`list_sets`) or a ``.toml`` path: the
          :class:`Parameters` of :func:`load_set` (with ``overrides``);
        * a system file (a ``.toml`` file with a ``[system]`` table): the :class:`Parameters`
          of :func:`lspump.model.system_file.load_system`, its ``circuit`` the system
          (overrides may name component keys ``COMPONENT.KEY``);
        * a ``.json`` document (``--json`` output, ``--summary``, ``--out F.json``,
          ``Result.to_json()``), a ``.parquet`` table written with its result (``--out
          F.parquet``, ``SimulationResult.save``) or a campaign store folder: the result
          object it holds, of its own type (:func:`lspump.results.load_result`), e.g. an
          :class:`~lspump.solve.operating_point.OperatingPoint` from ``lspump trim --json``.
    overrides : mapping, optional
        ``{key: value}`` changes of a parameter set (SI numbers or texts with a unit); not
        allowed with a saved result.

    Raises
    ------
    LspumpError
        An unknown set or a missing file; a JSON document that is not an lspump result
        (no ``result_type``); a damaged document or table (the message names the file).
    """
    if _names_a_result(name_or_path):
        if overrides:
            raise LspumpError(
                f"load: overrides apply to parameter sets, not to the saved result "
                f"{os.fspath(name_or_path)}"
            )
        from ..results import load_result

        return load_result(name_or_path)
    if is_system_file(name_or_path):
        return load_system(name_or_path, overrides).params
    return load_set(name_or_path, overrides).params


def thesis() -> Parameters:
    """The default set: App. C reconciled (docs/reconciliations.md) so that it reproduces the
    thesis."""
    return load("thesis")


def parse_assignments(items: list[str] | None, option: str = "--set") -> dict[str, str]:
    """Parse CLI ``KEY=VALUE`` strings (values keep their unit text for the overrides).
    A key given twice is an error (the second would silently win). ``COMPONENT.KEY`` names a
    component's parameter of a system (checked when the overrides are applied).

    Parameters
    ----------
    items : list of str or None
        ``KEY=VALUE`` strings (``"margin=21bar"``).
    option : str
        The CLI option named in messages.
    """
    out: dict[str, str] = {}
    for item in items or []:
        if "=" not in item:
            raise LspumpError(f"{option} {item!r}: expected KEY=VALUE, e.g. {option} margin=21bar")
        k, v = item.split("=", 1)
        k, v = k.strip(), v.strip()
        if "." in k:  # a component's key COMPONENT.KEY (checked against the system)
            comp, _, sub = k.partition(".")
            if not comp or not sub:
                raise LspumpError(
                    f"{option} {item!r}: a component key is COMPONENT.KEY, e.g. "
                    f"{option} ls_line.nozzle_diameter=0.8mm"
                )
        else:
            check_key(k)
        if v == "":
            raise LspumpError(f"{option} {item!r}: empty value for {k}")
        if k in out:
            raise LspumpError(f"{option}: {k} is given twice ({k}={out[k]} and {k}={v})")
        out[k] = v
    return out


def as_params(obj: Any, what: str) -> tuple[Parameters, str]:
    """``(Parameters, set name)`` from :class:`Parameters` or :class:`ParameterSet`; a clear
    :class:`~lspump.errors.LspumpTypeError` naming ``what`` for anything else.

    Parameters
    ----------
    obj : Parameters or ParameterSet
        The value given.
    what : str
        What names it in messages (``"simulate: params"``).
    """
    if isinstance(obj, ParameterSet):
        return obj.params, obj.name
    if isinstance(obj, Parameters):
        return obj, ""
    hint = " (load it first: lspump.load_set(...))" if isinstance(obj, (str, os.PathLike)) else ""
    raise LspumpTypeError(
        f"{what} must be lspump Parameters or a ParameterSet{hint}, got {type(obj).__name__}"
    )


# system files (lspump.model.system_file) read their pump set with load_set
from .system_file import bind_sets, is_system_file, load_system  # noqa: E402

bind_sets(load_set, ParameterSet)
