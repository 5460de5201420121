"""Output files: checked before any work starts, written atomically, never left half-written.

* :func:`check_output_path` / :func:`check_output_dir` validate a destination (suffix, parent
  folder, not a folder where a file is wanted) *before* a computation, so a long run never
  ends with "cannot write".
  A folder counts as writable only when a file can really be created in it (a probe file,
  removed at once): permission bits, a read-only mount, an immutable folder or a pseudo file
  system such as ``/proc`` all fail the probe, also for root (for whom ``os.access`` says
  yes to nearly everything).
* :func:`atomic_write` writes to a hidden temporary file in the destination folder and renames
  it over the target. The temporary file is removed on any failure, including
  ``KeyboardInterrupt`` and (once :func:`install_signal_cleanup` has run, as the CLI does)
  SIGTERM, and at interpreter exit. A process killed outright (SIGKILL, power loss) cannot
  clean up: its temporary files carry its process id and host in their name
  (``.NAME.lspump-PID@HOST-XXXX.tmp``), and the next write of the same target removes
  those of processes of this host that no longer run (and any older than :data:`STALE_SECONDS`).
* :class:`Outputs` groups several outputs of one command into a transaction: nothing is
  written until the computation has succeeded, and if one write fails, the files the command
  had already written are removed again (files that existed before are replaced only by a
  complete new version).
* :func:`json_text` is the one JSON writer (NumPy values converted, non-finite numbers as
  ``null``) and :func:`dumps_toml` a minimal TOML writer.
"""

from __future__ import annotations

import atexit
import errno
import json
import math
import os
import re
import signal
import tempfile
import threading
import time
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
    "clean_stale_temps",
]

_TEMPS: set[str] = set()
_TEMPS_LOCK = threading.Lock()

#: a temporary file of a target older than this [s] is stale whoever wrote it
STALE_SECONDS = 24 * 3600.0


def _as_path(path, what: str) -> Path:
    if isinstance(path, (str, os.PathLike)) and str(path) != "":
        return Path(path)
    raise LspumpTypeError(f"{what}: expected a file path, got {path!r}")


def _probe(folder: Path) -> str | None:
    """``None`` when a file can be created in ``folder`` (tried for real, and removed), else
    the reason in words."""
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".lspump-probe-", suffix=".tmp")
    except OSError as e:
        reason = e.strerror or type(e).__name__
        if e.errno == errno.ENOENT:  # /proc, /sys: the folder exists but takes no new files
            reason = "new files cannot be created there"
        return reason
    os.close(fd)
    try:
        os.unlink(name)
    except OSError:  # pragma: no cover - created but not removable: still writable
        pass
    return None


def _check_writable(folder: Path, shown, what: str) -> None:
    reason = _probe(folder)
    if reason is not None:
        raise LspumpError(
            f"{what} {shown}: folder {folder} is not writable ({reason})",
            argument=what,
            value=str(shown),
            valid="a path in a writable folder",
        )


def _writable_parent(path: Path, what: str, create: bool, shown=None) -> None:
    shown = path if shown is None else shown
    parent = path.parent
    if parent.exists() and not parent.is_dir():
        raise LspumpError(f"{what} {shown}: {parent} is not a folder", argument=what)
    if not parent.is_dir():
        anc = parent.parent
        while not anc.exists() and anc != anc.parent:
            anc = anc.parent
        if anc.exists() and not anc.is_dir():
            raise LspumpError(f"{what} {shown}: {anc} is not a folder", argument=what)
        if not (create and parent.parent.is_dir()):
            missing = parent.parent if create else parent
            raise LspumpError(f"{what} {shown}: folder {missing} does not exist", argument=what)
        parent = parent.parent  # created by the command's commit (one level)
    _check_writable(parent, shown, what)


def check_output_path(
    path: str | os.PathLike, suffixes: Sequence[str], what: str, *, create: bool = False
) -> Path:
    """Fail early, naming ``what`` (e.g. ``--out``): a wrong suffix, a missing folder, an
    unwritable folder, or an existing folder at the path. ``create``: a missing last folder
    level is allowed (an :class:`Outputs` commit creates it, and removes it on failure).

    Parameters
    ----------
    path : str or path-like
        The destination file.
    suffixes : sequence of str
        The allowed suffixes, lower case (``(".csv", ".parquet")``).
    what : str
        What names the path in messages (``"--out"``).
    create : bool
        Allow a missing last folder level.
    """
    path = _as_path(path, what)
    if path.suffix.lower() not in suffixes:
        raise LspumpError(f"{what} {path}: use a {' or '.join(suffixes)} suffix")
    if path.is_dir():
        raise LspumpError(f"{what} {path}: is a folder, expected a file name")
    _writable_parent(path, what, create)
    return path


def check_output_dir(path: str | os.PathLike, what: str) -> Path:
    """A folder that output files will go into: it may exist (as a folder) or be created in an
    existing, writable parent folder.

    Parameters
    ----------
    path : str or path-like
        The folder.
    what : str
        What names it in messages (``"--plot"``).
    """
    path = _as_path(path, what)
    if path.exists() and not path.is_dir():
        raise LspumpError(f"{what} {path}: exists and is not a folder", argument=what)
    if path.is_dir():
        _check_writable(path, path, what)
    else:
        _writable_parent(path / "x", what, True, shown=path)
    return path


def _host() -> str:
    import socket

    return re.sub(r"[^A-Za-z0-9]", "", socket.gethostname())[:16] or "host"


def _temp_prefix(path: Path) -> str:
    return f".{path.name}.lspump-{os.getpid()}@{_host()}-"


def _pid_running(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):  # another user's process
        return True
    return True


def clean_stale_temps(path: str | os.PathLike) -> int:
    """Remove the temporary files of ``path`` that a killed writer left in its folder: those
    of a process that no longer runs, and any older than :data:`STALE_SECONDS` (also from
    versions that did not record a process id). Files being written by a running process,
    this one included, are kept. Returns how many were removed.

    Parameters
    ----------
    path : str or path-like
        The destination file whose temporary files are looked for.
    """
    path = Path(path)
    pat = re.compile(
        r"^\."
        + re.escape(path.name)
        + r"\.(?:lspump-(\d+)(?:@([A-Za-z0-9]+))?-)?[A-Za-z0-9_]+\.tmp$"
    )
    host = _host()
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return 0
    with _TEMPS_LOCK:
        ours = set(_TEMPS)
    now = time.time()
    n = 0
    for e in entries:
        m = pat.match(e.name)
        if m is None or os.path.join(str(path.parent), e.name) in ours:
            continue
        try:
            age = now - e.stat(follow_symlinks=False).st_mtime
            if not e.is_file(follow_symlinks=False):
                continue
        except OSError:
            continue
        pid, where = m.group(1), m.group(2)
        here = where is None or where == host  # another machine's process ids say nothing
        dead = pid is not None and here and not _pid_running(int(pid))
        if dead or age > STALE_SECONDS or (pid is None and age > 3600.0):
            try:
                os.unlink(e.path)
                n += 1
            except OSError:
                pass
    return n


def _new_temp(path: Path) -> str:
    clean_stale_temps(path)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=_temp_prefix(path), suffix=".tmp")
    except OSError as e:
        raise LspumpError(
            f"could not write {path}: folder {path.parent} is not writable "
            f"({e.strerror or type(e).__name__})"
        ) from None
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
    try:
        os.chmod(tmp, 0o666 & ~umask)  # the usual permissions, not mkstemp's private 0600
        os.replace(tmp, path)
    except OSError as e:
        raise LspumpError(f"could not write {path}: {e.strerror or e}") from None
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
    """``writer(tmp)`` that writes ``text`` (UTF-8) to the temporary file.

    Parameters
    ----------
    text : str
        The file's text.
    """

    def write(tmp: str) -> None:
        Path(tmp).write_text(text, encoding="utf-8")

    return write


def atomic_write(path: str | os.PathLike, writer: Callable[[str], None]) -> Path:
    """Call ``writer(tmp_name)``, then move the temporary file over ``path``.

    On any failure the temporary file is removed and ``path`` is untouched.

    Parameters
    ----------
    path : str or path-like
        The destination.
    writer : callable
        ``writer(tmp_name)`` writing the whole file to ``tmp_name``.
    """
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
                    try:
                        p.parent.mkdir()
                    except OSError as e:
                        raise LspumpError(
                            f"could not create the folder {p.parent} for {p.name}: "
                            f"{e.strerror or e}"
                        ) from None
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
    non-finite floats as ``None``: what :func:`json.dumps` accepts and any reader parses.

    Parameters
    ----------
    o : object
        Any value (nested dicts, lists, tuples, NumPy values, complex numbers).
    """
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
    """The JSON text of ``obj`` (see :func:`json_safe`).

    Parameters
    ----------
    obj : object
        Any value (see :func:`json_safe`).
    indent : int or None
        Indentation [characters], >= 0; ``None`` for one line.
    """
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
    """Minimal TOML writer for ``{key: scalar, table: {key: scalar | inline table}}``.

    Parameters
    ----------
    doc : dict
        ``{key: scalar, table: {key: scalar or inline table}}``.
    """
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
