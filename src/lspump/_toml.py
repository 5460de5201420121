"""TOML input files (parameter sets, campaign specs, work cycles): one reader with clear
errors, and line numbers for messages about a table or key (``tomllib`` reports none).

* :func:`read_text` reads a file named by the user: ``"<what> <path>: not found"``,
  ``"... is a folder"``, ``"... cannot read"``, ``"... not UTF-8 text (byte N is 0xNN)"``.
* :func:`parse` parses TOML text: ``"<source>:<line>: not valid TOML: ..."``.
* :class:`Locator` finds the line of ``[table]``, of ``key`` in it (also the dotted
  ``table.key = ...`` at top level), of ``field`` of an inline table ``key = {field = ...}``
  or of a sub-table ``[table.key]``, and of the n-th ``[[table]]`` entry of an array of tables.
* :func:`did_you_mean` is the hint appended to "unknown name" messages.
"""

from __future__ import annotations

import os
import re
import tomllib
from pathlib import Path
from typing import Any

from ._check import did_you_mean
from .errors import LspumpError, LspumpTypeError

__all__ = ["read_text", "decode", "parse", "Locator", "did_you_mean", "path_argument"]

_HEADER = re.compile(r"^\s*\[\[?\s*([^\[\]]+?)\s*\]\]?\s*(#.*)?$")
_KEY = re.compile(r"^\s*([A-Za-z0-9_.\-\"']+)\s*=")


def read_text(path: Path, what: str) -> str:
    """The UTF-8 text of the file ``path``; ``what`` names the kind of file in errors
    (e.g. ``"work cycle"``).

    Parameters
    ----------
    path : Path
        The file.
    what : str
        The kind of file in messages (``"work cycle"``).
    """
    if path.is_dir():
        raise LspumpError(f"{what} {path}: is a folder, expected a .toml file")
    if not path.is_file():
        raise LspumpError(f"{what} {path}: not found")
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise LspumpError(f"{what} {path}: cannot read ({e.strerror})") from None
    return decode(raw, f"{what} {path}")


def decode(raw: bytes, where: str) -> str:
    """``raw`` as UTF-8 text; ``where`` starts the error message.

    Parameters
    ----------
    raw : bytes
        The file's bytes.
    where : str
        The start of an error message (``"work cycle cycle.toml"``).
    """
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise LspumpError(
            f"{where}: not UTF-8 text (byte {e.start} is 0x{raw[e.start]:02x}); "
            "save the file as UTF-8"
        ) from None


def parse(text: str, source: str) -> dict[str, Any]:
    """The TOML document of ``text``; a syntax error names ``source`` and its line.

    Parameters
    ----------
    text : str
        TOML text.
    source : str
        The text's name in error messages (a file name).
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"at line (\d+)", str(e))
        place = f"{source}:{m.group(1)}" if m else source
        raise LspumpError(f"{place}: not valid TOML: {e}") from None


def _norm(name: str) -> str:
    return ".".join(part.strip().strip('"').strip("'") for part in name.split("."))


class Locator:
    """Line numbers (1-based) of tables and keys in a TOML text."""

    def __init__(self, text: str):
        self.lines = text.splitlines()

    def find(
        self,
        table: str | None = None,
        key: str | None = None,
        field: str | None = None,
        index: int = 0,
    ) -> int | None:
        """The line of ``key`` (and ``field``) in the ``index``-th ``[table]``/``[[table]]``;
        falls back to the key's line, the sub-table's header, then the table's header;
        ``None`` when the table is not in the text."""
        current, seen = "", (0 if not table else -1)  # the top level is always "seen"
        header = key_line = sub_header = None
        for i, raw in enumerate(self.lines, 1):
            line = raw.split("#", 1)[0] if '"' not in raw and "'" not in raw else raw
            m = _HEADER.match(line)
            if m:
                current = _norm(m.group(1))
                if current == table:
                    seen += 1
                    if seen == index and header is None:
                        header = i
                if key is not None and current == f"{table}.{key}" and sub_header is None:
                    sub_header = i
                continue
            kv = _KEY.match(line) if key is not None else None
            if not kv:
                continue
            name = _norm(kv.group(1))
            if (
                field is not None
                and sub_header is not None
                and current == f"{table}.{key}"
                and name == field
            ):
                return i
            if (current == table and seen == index and name == key) or (
                current == "" and name == f"{table}.{key}"
            ):
                key_line = key_line or i
                if field is None or re.search(rf"[{{,]\s*{re.escape(field)}\s*=", line):
                    return i
        return key_line or sub_header or header


def path_argument(path: Any, what: str) -> Path:
    """``path`` as a :class:`~pathlib.Path`, or the error naming ``what`` when it is not a
    non-empty path.

    Parameters
    ----------
    path : str or path-like
        The value given.
    what : str
        What names it in messages (``"work cycle"``).
    """
    if not isinstance(path, (str, os.PathLike)) or str(path) == "":
        raise LspumpTypeError(f"{what}: expected a .toml file path, got {path!r}")
    return Path(path)
