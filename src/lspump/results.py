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
]

#: the key of the result type in every ``to_dict`` document
RESULT_TYPE_KEY = "result_type"
#: the Parquet schema-metadata key holding a table's result document
PARQUET_RESULT_KEY = b"lspump.result"

_TYPES: dict[str, type["Result"]] = {}


def _tagged(to_dict):
    @functools.wraps(to_dict)
    def wrapper(self, *args, **kwargs):
        d = to_dict(self, *args, **kwargs)
        if isinstance(d, dict) and RESULT_TYPE_KEY not in d:
            d = {RESULT_TYPE_KEY: type(self).__name__, **d}
        return d

    wrapper._lspump_tagged = True  # type: ignore[attr-defined]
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
            cls.to_dict = _tagged(own)  # type: ignore[method-assign]

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Result":
        """The result from its :meth:`to_dict` document (JSON-decoded: lists for arrays,
        ``None`` for non-finite numbers). Unknown keys (``provenance``) are ignored."""
        raise LspumpError(f"{cls.__name__} cannot be read back from a saved document")

    @classmethod
    def from_frame(cls, frame, doc: dict[str, Any]) -> "Result":
        """The result from a saved table (:meth:`to_frame`) and its document; by default the
        document alone."""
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
        """:meth:`to_dict` as JSON text (NumPy values converted, non-finite numbers null)."""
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
    """The result a ``to_dict`` document (tagged with ``"result_type"``) describes."""
    if not isinstance(d, dict) or not isinstance(d.get(RESULT_TYPE_KEY), str):
        raise LspumpError(
            f"{where}: not an lspump result (no {RESULT_TYPE_KEY!r} key; "
            "it was not written by lspump, or by a version before results could load back)"
        )
    cls = _type_named(d[RESULT_TYPE_KEY], where)
    try:
        return cls.from_dict(d)
    except LspumpError:
        raise
    except (KeyError, TypeError, ValueError, IndexError) as e:
        raise LspumpError(
            f"{where}: damaged or incomplete {cls.__name__} document ({type(e).__name__}: {e})"
        ) from None


def result_metadata(result: Result) -> dict[bytes, bytes]:
    """The Parquet schema metadata that lets :func:`load_result` read a table back: the
    result's ``to_dict`` document under ``lspump.result``."""
    from .io import json_text

    return {PARQUET_RESULT_KEY: json_text(result.to_dict(), indent=None).encode("utf-8")}


def load_result(path: str | os.PathLike) -> Result:
    """The result lspump saved at ``path``: a JSON document, a Parquet table written with its
    result, or a campaign store folder. A clear :class:`~lspump.errors.LspumpError` names the
    file when it is missing, unreadable, or not an lspump result."""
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
        except OSError as e:
            raise LspumpError(f"{p}: not a readable Parquet file ({e})") from None
        meta = table.schema.metadata or {}
        if PARQUET_RESULT_KEY not in meta:
            raise LspumpError(
                f"{p}: a table without its result document (written by an older lspump, or "
                "not by lspump): read it with pandas.read_parquet"
            )
        doc = json.loads(meta[PARQUET_RESULT_KEY].decode("utf-8"))
        cls = _type_named(doc.get(RESULT_TYPE_KEY, ""), str(p))
        return cls.from_frame(table.to_pandas(), doc)
    raise LspumpError(f"{p}: lspump reads back .json and .parquet results and campaign folders")
