"""The one protocol every lspump result object follows.

Compute, return a result, then look at it::

    res = simulate(p)          # or trim(p), analyze(G, sat), find_orbit(p), ...
    res.summary()              # str: a few lines for a terminal or a log
    res.to_dict()              # JSON-safe dict (lspump.io.json_text writes it)
    res.to_frame()             # pandas DataFrame (the result's main table)
    res.plot()                 # matplotlib Figure (or a dict of them); never touches pyplot state
    res                        # in a notebook: _repr_html_ (summary + table)

States carry the same names everywhere (``x1`` .. ``x8``, Eq. 1), in SI units.

Results load back. Every :meth:`Result.to_dict` is tagged with ``"result_type"`` (the class
name) and every result type implements :meth:`Result.from_dict`, the inverse of ``to_dict``;
:func:`load_result` (and ``lspump.load(FILE)``) reads what lspump writes back into its type:

* a JSON document (``--json`` output, ``--summary``, ``--out F.json``): ``from_dict``;
* a Parquet table written with its result (``lspump.result`` in the schema metadata, the
  ``to_dict`` document; :func:`result_metadata`): :meth:`Result.from_frame`, which defaults to
  ``from_dict`` of the document and is overridden where the table holds what the document
  does not (a time series);
* a campaign store (a folder): its :class:`~lspump.campaign.result.CampaignResult`.

A document holds the numbers a reader wants (the report keys) and, under ``"fields"``, the
result's dataclass fields encoded exactly (:func:`saved_fields`, :func:`encode_value`: arrays
with their dtype and shape, long ones as the hex text of their bytes, NaN and infinities
kept, nested results as their own documents); the default :meth:`Result.from_dict` rebuilds
the object from them (:func:`from_saved_fields`), so that its ``summary``, ``to_frame``,
``plot`` and python-control systems are the original's. Reports that leave the bulk out (the
``--json``/``--summary`` of ``simulate`` and ``efficiency``) say so when loaded.
"""

from __future__ import annotations

import functools
import html
import importlib
import json
import os
from pathlib import Path
from typing import Any

from .errors import LspumpError

__all__ = [
    "Result",
    "RESULT_TYPE_KEY",
    "PARQUET_RESULT_KEY",
    "result_from_dict",
    "load_result",
    "result_types",
    "result_metadata",
    "FIELDS_KEY",
    "TABLE_FIELDS_KEY",
    "series_fields",
    "table_fields",
    "require_series",
    "saved_fields",
    "from_saved_fields",
    "encode_value",
    "decode_value",
]

#: the key of the result type in every ``to_dict`` document
RESULT_TYPE_KEY = "result_type"
#: the Parquet schema-metadata key holding a table's result document
PARQUET_RESULT_KEY = b"lspump.result"
#: the key of a document's saved fields (:func:`saved_fields`), from which ``from_dict``
#: rebuilds the object exactly
FIELDS_KEY = "fields"
#: the key of the fields a report document holds without its series (the table holds them)
TABLE_FIELDS_KEY = "table_fields"

_TYPES: dict[str, type["Result"]] = {}


def _tagged(to_dict):
    @functools.wraps(to_dict)
    def wrapper(self, *args, **kwargs):
        d = to_dict(self, *args, **kwargs)
        if isinstance(d, dict) and d.get(RESULT_TYPE_KEY) != type(self).__name__:
            # the type's own tag, first (a document may embed another's to_dict entries)
            d = {
                RESULT_TYPE_KEY: type(self).__name__,
                **{k: v for k, v in d.items() if k != RESULT_TYPE_KEY},
            }
        return d

    wrapper._lspump_tagged = True
    return wrapper


class Result:
    """Mixin of the result protocol. Subclasses implement :meth:`to_dict`, :meth:`summary`,
    :meth:`to_frame` and :meth:`plot`; :meth:`to_json` and :meth:`_repr_html_` follow.
    Every subclass is registered under its class name for :func:`result_from_dict`, and its
    ``to_dict`` output is tagged with ``"result_type"``."""

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        _TYPES[cls.__name__] = cls
        own = cls.__dict__.get("to_dict")
        if own is not None and not getattr(own, "_lspump_tagged", False):
            cls.to_dict = _tagged(own)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Result":
        """The result from its :meth:`to_dict` document (JSON-decoded: lists for arrays,
        ``None`` for non-finite numbers). Unknown keys (``provenance``) are ignored.

        By default the document's saved fields (``"fields"``, :func:`saved_fields`) are
        decoded and the dataclass rebuilt from them (:func:`from_saved_fields`).

        Parameters
        ----------
        d : dict
            A :meth:`to_dict` document, JSON-decoded (lists for arrays, ``None`` for non-finite
            numbers), such as ``json.loads(path.read_text())``; unknown keys (``provenance``,
            ``result_type``) are ignored.
        """
        if isinstance(d, dict) and isinstance(d.get(FIELDS_KEY), dict):
            return from_saved_fields(cls, d)
        raise LspumpError(
            f"{cls.__name__} cannot be read back from this document: it holds no saved "
            f"fields ({FIELDS_KEY!r}; a report, not a result)"
        )

    def table_document(self) -> dict[str, Any]:
        """The document stored beside the result's table in a Parquet file
        (:func:`result_metadata`): :meth:`to_dict` by default; a type whose table holds its
        bulk data (a time series) stores less and rebuilds it in :meth:`from_frame`."""
        return self.to_dict()

    @classmethod
    def from_frame(cls, frame, doc: dict[str, Any]) -> "Result":
        """The result from a saved table (:meth:`to_frame`) and its document; by default the
        document alone.

        Parameters
        ----------
        frame : pandas.DataFrame
            The result's saved table (:meth:`to_frame`, read back from Parquet).
        doc : dict
            The result's document saved with the table (:func:`result_metadata`).
        """
        return cls.from_dict(doc)

    def to_dict(self) -> dict[str, Any]:  # pragma: no cover - interface
        raise NotImplementedError

    def summary(self) -> str:  # pragma: no cover - interface
        raise NotImplementedError

    def to_frame(self):  # pragma: no cover - interface
        raise NotImplementedError

    def plot(self, *args, **kwargs):  # pragma: no cover - interface
        raise NotImplementedError

    def to_json(self, indent: int | None = 2) -> str:
        """:meth:`to_dict` as JSON text (NumPy values converted, non-finite numbers null).

        Parameters
        ----------
        indent : int or None
            Indentation of the JSON text [characters], >= 0; ``None`` for one line.
        """
        from .io import json_text

        return json_text(self.to_dict(), indent=indent)

    def _repr_html_(self) -> str:
        head = f"<pre>{html.escape(self.summary())}</pre>"
        try:
            frame = self.to_frame()
        except Exception:  # noqa: BLE001 - a display must not raise
            return head
        return head + frame.to_html(max_rows=40, max_cols=20, float_format=lambda v: f"{v:.6g}")


def result_types() -> dict[str, type[Result]]:
    """Every result type by name (those of the modules imported so far, and every public one
    of ``lspump``)."""
    import lspump

    for name in getattr(lspump, "__all__", ()):
        if name not in _TYPES and name[:1].isupper():
            try:
                getattr(lspump, name)
            except AttributeError:  # pragma: no cover - a stale name in __all__
                continue
    return dict(_TYPES)


def _type_named(name: str, where: str) -> type[Result]:
    if name not in _TYPES:
        lspump = importlib.import_module("lspump")
        try:
            getattr(lspump, name)
        except AttributeError:
            pass
    if name not in _TYPES:
        from ._check import did_you_mean

        raise LspumpError(
            f"{where}: unknown result type {name!r}{did_you_mean(name, result_types())}"
        )
    return _TYPES[name]


def result_from_dict(d: Any, where: str = "document") -> Result:
    """The result a ``to_dict`` document (tagged with ``"result_type"``) describes.

    Parameters
    ----------
    d : dict
        A ``to_dict`` document (JSON-decoded) with its ``"result_type"``.
    where : str
        What names the document in errors (a file name).
    """
    if not isinstance(d, dict) or not isinstance(d.get(RESULT_TYPE_KEY), str):
        raise LspumpError(
            f"{where}: not an lspump result (no {RESULT_TYPE_KEY!r} key; "
            "it was not written by lspump, or by a version before results could load back)"
        )
    cls = _type_named(d[RESULT_TYPE_KEY], where)
    return _rebuild(cls, where, cls.from_dict, d)


def _rebuild(cls: type, where: str, make, *args) -> Any:
    """``make(*args)``, with a damaged document's low-level error replaced by one naming it
    (``argument`` = ``where``; an error that already names it passes unchanged)."""
    try:
        return make(*args)
    except LspumpError as e:
        if e.argument == where:
            raise
        raise LspumpError(f"{where}: {e}", argument=where) from None
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as e:
        raise LspumpError(
            f"{where}: damaged or incomplete {cls.__name__} document ({type(e).__name__}: {e})",
            argument=where,
        ) from None


def result_metadata(result: Result) -> dict[bytes, bytes]:
    """The Parquet schema metadata that lets :func:`load_result` read a table back: the
    result's ``to_dict`` document under ``lspump.result``.

    Parameters
    ----------
    result : Result
        The result the table belongs to.
    """
    from .io import json_text

    doc = result.table_document()
    return {PARQUET_RESULT_KEY: json_text(doc, indent=None).encode("utf-8")}


def load_result(path: str | os.PathLike) -> Result:
    """The result lspump saved at ``path``: a JSON document, a Parquet table written with its
    result, or a campaign store folder. A clear :class:`~lspump.errors.LspumpError` names the
    file when it is missing, unreadable, or not an lspump result.

    Parameters
    ----------
    path : str or path-like
        A ``.json`` document, a ``.parquet`` table or a campaign store folder.
    """
    p = Path(path)
    if p.is_dir():
        mod = importlib.import_module("lspump.campaign.result")
        return mod.load_campaign(p)
    if not p.exists():
        raise LspumpError(f"{p}: not found")
    suffix = p.suffix.lower()
    if suffix == ".json":
        try:
            doc = json.loads(p.read_text(encoding="utf-8"))
        except OSError as e:
            raise LspumpError(f"{p}: cannot read ({e.strerror})") from None
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise LspumpError(f"{p}: not valid JSON ({e})") from None
        return result_from_dict(doc, str(p))
    if suffix == ".parquet":
        import pyarrow.parquet as pq

        try:
            table = pq.read_table(p)
        except (OSError, ValueError) as e:  # pyarrow's ArrowInvalid is a ValueError
            raise LspumpError(f"{p}: not a readable Parquet file ({e})") from None
        meta = table.schema.metadata or {}
        if PARQUET_RESULT_KEY not in meta:
            raise LspumpError(
                f"{p}: a table without its result document (written by an older lspump, or "
                "not by lspump): read it with pandas.read_parquet"
            )
        try:
            doc = json.loads(meta[PARQUET_RESULT_KEY].decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise LspumpError(
                f"{p}: damaged result document in the table's metadata ({e})"
            ) from None
        if not isinstance(doc, dict) or not isinstance(doc.get(RESULT_TYPE_KEY), str):
            raise LspumpError(f"{p}: the table's result document has no {RESULT_TYPE_KEY!r}")
        cls = _type_named(doc[RESULT_TYPE_KEY], str(p))
        return _rebuild(cls, str(p), cls.from_frame, table.to_pandas(), doc)
    raise LspumpError(f"{p}: lspump reads back .json and .parquet results and campaign folders")


# ---------------------------------------------------------------------------- saved fields
# A result's document carries its dataclass fields under "fields", encoded to JSON exactly:
# floats by repr (non-finite as "nan"/"inf"/"-inf" texts), arrays with their dtype and shape,
# tuples, paths, complex numbers, frames, nested results (their own to_dict documents) and
# lspump dataclasses (parameters, records) tagged so that decode_value rebuilds them.

_MARKERS = (
    "__float__",
    "__complex__",
    "__ndarray__",
    "__tuple__",
    "__path__",
    "__result__",
    "__dataclass__",
    "__frame__",
    "__mapping__",
    "__enum__",
)


def _enc_float(v: float) -> Any:
    import math

    if math.isfinite(v):
        return v
    return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")


def _dec_float(v: Any) -> float:
    if v is None:  # json_text wrote a non-finite number as null
        return float("nan")
    return float(v)


def _qualified(obj: Any) -> str:
    cls = type(obj)
    return f"{cls.__module__}:{cls.__qualname__}"


def _lspump_class(name: Any, what: str) -> type:
    if not isinstance(name, str) or ":" not in name:
        raise LspumpError(f"damaged document: {what} {name!r} is not a 'module:Class' name")
    module, qual = name.split(":", 1)
    if module != "lspump" and not module.startswith("lspump."):
        raise LspumpError(f"damaged document: {what} {name!r} is not an lspump class")
    try:
        obj: Any = importlib.import_module(module)
        for part in qual.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError):
        raise LspumpError(f"damaged document: unknown {what} {name!r}") from None
    return obj


def encode_value(v: Any) -> Any:
    """``v`` as a JSON-safe value that :func:`decode_value` turns back into an equal object
    (floats, NumPy arrays and scalars, complex numbers, tuples, paths, pandas frames, lspump
    results and dataclasses, enums). Anything else is a :class:`~lspump.errors.LspumpError`.

    Parameters
    ----------
    v : object
        The value.
    """
    import dataclasses
    import enum

    import numpy as np

    if v is None or isinstance(v, (bool, str)):
        return v
    if isinstance(v, np.generic):
        v = v.item()
        if isinstance(v, bytes):  # pragma: no cover - not used by lspump results
            raise LspumpError("cannot save a bytes value")
    if isinstance(v, bool) or isinstance(v, int):
        return v
    if isinstance(v, float):
        e = _enc_float(v)
        return e if isinstance(e, float) else {"__float__": e}
    if isinstance(v, complex):
        return {"__complex__": [_enc_float(v.real), _enc_float(v.imag)]}
    if isinstance(v, np.ndarray):
        return _encode_array(v)
    if isinstance(v, enum.Enum):
        return {"__enum__": _qualified(v), "value": encode_value(v.value)}
    if isinstance(v, os.PathLike):
        return {"__path__": os.fspath(v)}
    if isinstance(v, tuple):
        return {"__tuple__": [encode_value(x) for x in v]}
    if isinstance(v, list):
        return [encode_value(x) for x in v]
    if isinstance(v, Result):
        return {"__result__": v.to_dict()}
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return {"__dataclass__": _qualified(v), "fields": _fields(v)}
    from collections.abc import Mapping

    if isinstance(v, Mapping):
        if all(isinstance(k, str) and k not in _MARKERS for k in v):
            return {k: encode_value(x) for k, x in v.items()}
        return {"__mapping__": [[encode_value(k), encode_value(x)] for k, x in v.items()]}
    import pandas as pd

    if isinstance(v, pd.DataFrame):
        return {
            "__frame__": {
                "columns": [encode_value(c) for c in v.columns],
                "data": [_encode_array(v[c].to_numpy()) for c in v.columns],
                "index": _encode_array(v.index.to_numpy()),
                "index_name": encode_value(v.index.name),
                "default_index": isinstance(v.index, pd.RangeIndex)
                and v.index.start == 0
                and v.index.step == 1,
            }
        }
    raise LspumpError(f"cannot save a value of type {type(v).__name__} in a result document")


#: numeric arrays with more elements than this are saved as the hexadecimal text of their
#: bytes (exact, NaN and infinities included, and about half the size of the numbers as
#: indented JSON text; hex digits never spell a JSON token such as NaN); smaller ones as
#: readable lists
HEX_ABOVE = 64


def _encode_array(a) -> dict[str, Any]:
    import numpy as np

    a = np.asarray(a)
    out: dict[str, Any] = {
        "dtype": a.dtype.str if a.dtype.kind != "O" else "object",
        "shape": list(a.shape),
    }
    flat = a.ravel()
    if a.dtype.kind in "fciub" and flat.size > HEX_ABOVE:
        out["encoding"] = "hex"
        out["__ndarray__"] = np.ascontiguousarray(flat).tobytes().hex()
    elif a.dtype.kind == "f":
        out["__ndarray__"] = [_enc_float(x) for x in flat.tolist()]
    elif a.dtype.kind == "c":
        out["__ndarray__"] = [[_enc_float(x.real), _enc_float(x.imag)] for x in flat.tolist()]
    elif a.dtype.kind in "biuU":
        out["__ndarray__"] = flat.tolist()
    elif a.dtype.kind == "O":
        out["__ndarray__"] = [encode_value(x) for x in flat.tolist()]
    else:
        raise LspumpError(f"cannot save an array of dtype {a.dtype} in a result document")
    return out


def _decode_array(d: dict[str, Any]):
    import numpy as np

    dtype, shape, flat = d["dtype"], tuple(d["shape"]), d["__ndarray__"]
    if d.get("encoding") == "hex":
        raw = bytes.fromhex(flat)  # ValueError (a damaged document) when it is not hex
        return np.frombuffer(raw, dtype=np.dtype(dtype)).reshape(shape).copy()
    if dtype == "object":
        out = np.empty(len(flat), dtype=object)
        for i, x in enumerate(flat):
            out[i] = decode_value(x)
        return out.reshape(shape)
    dt = np.dtype(dtype)
    if dt.kind == "f":
        return np.array([_dec_float(x) for x in flat], dtype=dt).reshape(shape)
    if dt.kind == "c":
        return np.array([complex(_dec_float(r), _dec_float(i)) for r, i in flat], dtype=dt).reshape(
            shape
        )
    return np.array(flat, dtype=dt).reshape(shape)


def decode_value(v: Any) -> Any:
    """The object :func:`encode_value` encoded (JSON-decoded input).

    Parameters
    ----------
    v : object
        A JSON-decoded value written by :func:`encode_value`.
    """
    if isinstance(v, list):
        return [decode_value(x) for x in v]
    if not isinstance(v, dict):
        return v
    if "__ndarray__" in v:
        return _decode_array(v)
    if "__float__" in v:
        return float(v["__float__"])
    if "__complex__" in v:
        re, im = v["__complex__"]
        return complex(_dec_float(re), _dec_float(im))
    if "__tuple__" in v:
        return tuple(decode_value(x) for x in v["__tuple__"])
    if "__path__" in v:
        return Path(v["__path__"])
    if "__result__" in v:
        return result_from_dict(v["__result__"], "nested result")
    if "__dataclass__" in v:
        cls = _lspump_class(v["__dataclass__"], "record type")
        return cls(**{k: decode_value(x) for k, x in v["fields"].items()})
    if "__enum__" in v:
        return _lspump_class(v["__enum__"], "enumeration")(decode_value(v["value"]))
    if "__mapping__" in v:
        return {decode_value(k): decode_value(x) for k, x in v["__mapping__"]}
    if "__frame__" in v:
        import pandas as pd

        f = v["__frame__"]
        cols = [decode_value(c) for c in f["columns"]]
        data = {c: _decode_array(a) for c, a in zip(cols, f["data"])}
        index = None if f["default_index"] else pd.Index(_decode_array(f["index"]))
        frame = pd.DataFrame(data, index=index, columns=cols)
        frame.index.name = decode_value(f["index_name"])
        return frame
    return {k: decode_value(x) for k, x in v.items()}


def _fields(obj: Any, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    import dataclasses

    return {
        f.name: encode_value(getattr(obj, f.name))
        for f in dataclasses.fields(obj)
        if f.init and not f.name.startswith("_") and f.name not in skip
    }


def saved_fields(obj: Any, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """``{"fields": ...}``: the dataclass fields of ``obj`` (those set by its constructor,
    caches named ``_...`` and ``skip`` left out) encoded by :func:`encode_value`, to merge into
    a ``to_dict`` document so that :func:`from_saved_fields` rebuilds ``obj`` exactly.

    Parameters
    ----------
    obj : dataclass instance
        The result.
    skip : tuple of str
        Fields left out (rebuilt from elsewhere, e.g. a table).
    """
    return {FIELDS_KEY: _fields(obj, skip)}


def from_saved_fields(cls: type, d: dict[str, Any], **extra: Any) -> Any:
    """``cls`` rebuilt from the ``"fields"`` of a ``to_dict`` document (:func:`saved_fields`);
    ``extra`` gives fields the document does not hold (e.g. a time series from a table).

    Parameters
    ----------
    d : dict
        The ``to_dict`` document (JSON-decoded).
    **extra
        Fields the document does not hold.
    """
    saved = d.get(FIELDS_KEY)
    if not isinstance(saved, dict):
        raise LspumpError(
            f"{cls.__name__} document without its saved fields ({FIELDS_KEY!r}): a report, "
            "not a result that loads back"
        )
    return cls(**{k: decode_value(x) for k, x in saved.items()}, **extra)


def series_fields(obj: Any, series: bool, skip: tuple[str, ...]) -> dict[str, Any]:
    """The fields to merge into a ``to_dict`` document of a result with time series: with
    ``series`` all of them (``{"fields": ...}``, the document loads back alone); without,
    those but ``skip`` (``{"table_fields": ...}``: a report, or the document beside the
    Parquet table that holds the series, read by :func:`table_fields`).

    Parameters
    ----------
    obj : dataclass instance
        The result.
    series : bool
        Include the series.
    skip : tuple of str
        The series fields (left out without ``series``).
    """
    if series:
        return saved_fields(obj)
    return {TABLE_FIELDS_KEY: saved_fields(obj, skip=skip)[FIELDS_KEY]}


def table_fields(doc: dict[str, Any]) -> dict[str, Any]:
    """The decoded ``table_fields`` of a document written by :func:`series_fields` without
    the series.

    Parameters
    ----------
    doc : dict
        The document (JSON-decoded).
    """
    return {k: decode_value(v) for k, v in doc[TABLE_FIELDS_KEY].items()}


def require_series(d: dict[str, Any], what: str, hint: str) -> None:
    """Refuse to rebuild a result from a report document that lacks its series.

    Parameters
    ----------
    d : dict
        The document (JSON-decoded).
    what : str
        The result, as the message names it.
    hint : str
        Where the series can be had instead.
    """
    if FIELDS_KEY not in d and TABLE_FIELDS_KEY in d:
        raise LspumpError(f"{what} without its time series: {hint}")
