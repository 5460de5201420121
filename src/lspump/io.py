"""Output files: checked before any work starts, written atomically, never left half-written.

* :func:`check_output_path` / :func:`check_output_dir` validate a destination (suffix, parent
  folder, not a folder where a file is wanted) *before* a computation, so a long run never
  ends with "cannot write".
* :func:`atomic_write` writes to a hidden temporary file in the destination folder and renames
  it over the target. The temporary file is removed on any failure, including
  ``KeyboardInterrupt`` and (once :func:`install_signal_cleanup` has run, as the CLI does)
  SIGTERM, and at interpreter exit.
* :class:`Outputs` groups several outputs of one command into a transaction: nothing is
  written until the computation has succeeded, and if one write fails, the files the command
  had already written are removed again (files that existed before are replaced only by a
  complete new version).
* :func:`json_text` is the one JSON writer (NumPy values converted, non-finite numbers as
  ``null``) and :func:`dumps_toml` a minimal TOML writer.
"""

from __future__ import annotations

import atexit
import json
import math
import os
import signal
import tempfile
import threading
from pathlib import Path
from typing import Any, Callable, Sequence

from .errors import LspumpError, LspumpTypeError

__all__ = [
    "check_output_path",
    "check_output_dir",
    "atomic_write",
    "Outputs",
    "json_text",
    "json_safe",
    "dumps_toml",
    "install_signal_cleanup",
    "text_writer",
]

_TEMPS: set[str] = set()
_TEMPS_LOCK = threading.Lock()


def _as_path(path, what: str) -> Path:
    if isinstance(path, (str, os.PathLike)) and str(path) != "":
        return Path(path)
    raise LspumpTypeError(f"{what}: expected a file path, got {path!r}")


def _writable_parent(path: Path, what: str, create: bool) -> None:
    parent = path.parent
    if parent.exists() and not parent.is_dir():
        raise LspumpError(f"{what} {path}: {parent} is not a folder")
    if not parent.is_dir():
        if not (create and parent.parent.is_dir()):
            raise LspumpError(f"{what} {path}: folder {parent} does not exist")
        parent = parent.parent  # created by the command's commit (one level)
    if not os.access(parent, os.W_OK):
        raise LspumpError(f"{what} {path}: folder {parent} is not writable")


def check_output_path(
    path: str | os.PathLike, suffixes: Sequence[str], what: str, *, create: bool = False
) -> Path:
    """Fail early, naming ``what`` (e.g. ``--out``): a wrong suffix, a missing folder, an
    unwritable folder, or an existing folder at the path. ``create``: a missing last folder
    level is allowed (an :class:`Outputs` commit creates it, and removes it on failure)."""
    path = _as_path(path, what)
    if path.suffix.lower() not in suffixes:
        raise LspumpError(f"{what} {path}: use a {' or '.join(suffixes)} suffix")
    if path.is_dir():
        raise LspumpError(f"{what} {path}: is a folder, expected a file name")
    _writable_parent(path, what, create)
    return path


def check_output_dir(path: str | os.PathLike, what: str) -> Path:
    """A folder that output files will go into: it may exist (as a folder) or be created in an
    existing, writable parent folder."""
    path = _as_path(path, what)
    if path.exists() and not path.is_dir():
        raise LspumpError(f"{what} {path}: exists and is not a folder")
    if path.is_dir():
        if not os.access(path, os.W_OK):
            raise LspumpError(f"{what} {path}: folder is not writable")
    else:
        _writable_parent(path / "x", what, True)
    return path


def _new_temp(path: Path) -> str:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    with _TEMPS_LOCK:
        _TEMPS.add(tmp)
    return tmp


def _drop_temp(tmp: str) -> None:
    Path(tmp).unlink(missing_ok=True)
    with _TEMPS_LOCK:
        _TEMPS.discard(tmp)


def _publish(tmp: str, path: Path) -> None:
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # the usual permissions, not mkstemp's private 0600
    os.replace(tmp, path)
    with _TEMPS_LOCK:
        _TEMPS.discard(tmp)


def _write_temp(path: Path, writer: Callable[[str], None]) -> str:
    if not path.parent.is_dir():
        raise LspumpError(f"output file {path}: folder {path.parent} does not exist")
    tmp = _new_temp(path)
    try:
        writer(tmp)
    except LspumpError:
        _drop_temp(tmp)
        raise
    except Exception as e:  # noqa: BLE001 - any writer failure becomes one clear error
        _drop_temp(tmp)
        raise LspumpError(f"could not write {path}: {e}") from None
    except BaseException:  # KeyboardInterrupt, SystemExit (SIGTERM): no leftovers
        _drop_temp(tmp)
        raise
    return tmp


def text_writer(text: str) -> Callable[[str], None]:
    """``writer(tmp)`` that writes ``text`` (UTF-8) to the temporary file."""

    def write(tmp: str) -> None:
        Path(tmp).write_text(text, encoding="utf-8")

    return write


def atomic_write(path: str | os.PathLike, writer: Callable[[str], None]) -> Path:
    """Call ``writer(tmp_name)``, then move the temporary file over ``path``.

    On any failure the temporary file is removed and ``path`` is untouched."""
    path = _as_path(path, "output file")
    tmp = _write_temp(path, writer)
    try:
        _publish(tmp, path)
    except BaseException:
        _drop_temp(tmp)
        raise
    return path


class Outputs:
    """All output files of one command, written together once the work has succeeded.

    >>> out = Outputs()                                      # doctest: +SKIP
    >>> out.add("run.csv", lambda tmp: df.to_csv(tmp))       # doctest: +SKIP
    >>> out.commit()   # every file or none                  # doctest: +SKIP

    ``add`` only records the writer; ``commit`` writes every file to a temporary name first and
    renames them all only when every writer has succeeded. A folder created for the outputs is
    removed again if the commit fails.
    """

    def __init__(self) -> None:
        self._items: list[tuple[Path, Callable[[str], None]]] = []

    def add(self, path: str | os.PathLike, writer: Callable[[str], None]) -> Path:
        p = _as_path(path, "output file")
        self._items.append((p, writer))
        return p

    def __len__(self) -> int:
        return len(self._items)

    @property
    def paths(self) -> list[Path]:
        return [p for p, _ in self._items]

    def commit(self) -> list[Path]:
        made_dirs: list[Path] = []
        temps: list[tuple[str, Path]] = []
        try:
            for p, writer in self._items:
                if not p.parent.exists():
                    p.parent.mkdir()
                    made_dirs.append(p.parent)
                temps.append((_write_temp(p, writer), p))
            for tmp, p in temps:
                _publish(tmp, p)
        except BaseException:
            for tmp, _ in temps:
                _drop_temp(tmp)
            for d in reversed(made_dirs):
                try:
                    d.rmdir()
                except OSError:
                    pass
            raise
        return self.paths


def _cleanup_temps() -> None:
    with _TEMPS_LOCK:
        left = list(_TEMPS)
        _TEMPS.clear()
    for t in left:
        try:
            os.unlink(t)
        except OSError:
            pass


atexit.register(_cleanup_temps)

_SIGNALS_INSTALLED: list[bool] = []


def install_signal_cleanup() -> None:
    """Turn SIGTERM (and SIGHUP) into ``SystemExit`` in the main thread, so an interrupted
    command unwinds: temporary files are removed and no output is published. The CLI calls
    this; a library user's process keeps its own signal handling unless it calls it too."""
    if _SIGNALS_INSTALLED or threading.current_thread() is not threading.main_thread():
        return

    def handler(signum, frame):  # noqa: ARG001
        raise SystemExit(128 + signum)

    for name in ("SIGTERM", "SIGHUP"):
        sig = getattr(signal, name, None)
        if sig is not None and signal.getsignal(sig) in (signal.SIG_DFL, None):
            signal.signal(sig, handler)
    _SIGNALS_INSTALLED.append(True)


# ---------------------------------------------------------------------- JSON and TOML
def json_safe(o: Any) -> Any:
    """``o`` with NumPy scalars/arrays and complex numbers converted, tuples as lists and
    non-finite floats as ``None``: what :func:`json.dumps` accepts and any reader parses."""
    import numpy as np

    if isinstance(o, dict):
        return {str(k): json_safe(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [json_safe(v) for v in o]
    if isinstance(o, np.ndarray):
        return json_safe(o.tolist())
    if isinstance(o, (bool, np.bool_)):
        return bool(o)
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (float, np.floating)):
        v = float(o)
        return v if math.isfinite(v) else None
    if isinstance(o, (complex, np.complexfloating)):
        return [json_safe(float(o.real)), json_safe(float(o.imag))]
    if isinstance(o, Path):
        return str(o)
    if o is None or isinstance(o, (int, str)):
        return o
    raise LspumpTypeError(f"cannot write {type(o).__name__} as JSON")


def json_text(obj: Any, indent: int | None = 2) -> str:
    """The JSON text of ``obj`` (see :func:`json_safe`)."""
    return json.dumps(json_safe(obj), indent=indent, allow_nan=False)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise LspumpError(f"cannot write the non-finite number {v} to TOML")
        return repr(v)
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return json.dumps(str(v))


def _toml_key(k: str) -> str:
    k = str(k)
    return k if k.replace("_", "").replace("-", "").isalnum() else json.dumps(k)


def dumps_toml(doc: dict) -> str:
    """Minimal TOML writer for ``{key: scalar, table: {key: scalar | inline table}}``."""
    out = []
    for k, v in doc.items():
        if not isinstance(v, dict):
            out.append(f"{_toml_key(k)} = {_toml_value(v)}")
    for table, body in doc.items():
        if not isinstance(body, dict):
            continue
        out.append(f"\n[{_toml_key(table)}]")
        for k, v in body.items():
            out.append(f"{_toml_key(k)} = {_toml_value(v)}")
    return "\n".join(out).lstrip("\n") + "\n"
