"""Output files: checked before any work starts, written atomically (temp file + rename), so a
failure never leaves a half-written file behind."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Callable, Sequence

from .errors import LspumpError


def check_output_path(path: str | os.PathLike, suffixes: Sequence[str], what: str) -> Path:
    """Fail early, naming ``what`` (e.g. ``--out``), on a wrong suffix or a missing folder."""
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        raise LspumpError(f"{what} {path}: use a {' or '.join(suffixes)} suffix")
    if not path.parent.exists():
        raise LspumpError(f"{what} {path}: folder {path.parent} does not exist")
    return path


def atomic_write(path: str | os.PathLike, writer: Callable[[str], None]) -> Path:
    """Call ``writer(tmp_name)`` then move the temp file over ``path``; clean up on failure.

    The file gets the usual permissions (0666 less the umask), not mkstemp's private 0600."""
    path = Path(path)
    if not path.parent.exists():
        raise LspumpError(f"output file {path}: folder {path.parent} does not exist")
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        writer(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except LspumpError:
        Path(tmp).unlink(missing_ok=True)
        raise
    except Exception as e:  # noqa: BLE001 - any writer failure becomes one clear error
        Path(tmp).unlink(missing_ok=True)
        raise LspumpError(f"could not write {path}: {e}") from None
    return path
