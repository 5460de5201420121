"""The report stage: self-contained HTML reports of studies and validations.

The names are loaded on first use (PEP 562), so that a command needing one report does not
import the analyses behind the others (``lspump validate`` never imports the study chain)."""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["render", "write_report", "render_validation", "write_validation_report"]

_WHERE = {
    "render": ".study",
    "write_report": ".study",
    "render_validation": ".validation",
    "write_validation_report": ".validation",
}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(_WHERE[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(list(globals()) + __all__)
