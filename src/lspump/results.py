"""The one protocol every lspump result object follows.

Compute, return a result, then look at it::

    res = simulate(p)          # or trim(p), analyze(G, sat), find_orbit(p), ...
    res.summary()              # str: a few lines for a terminal or a log
    res.to_dict()              # JSON-safe dict (lspump.io.json_text writes it)
    res.to_frame()             # pandas DataFrame (the result's main table)
    res.plot()                 # matplotlib Figure (or a dict of them); never touches pyplot state
    res                        # in a notebook: _repr_html_ (summary + table)

States carry the same names everywhere (``x1`` .. ``x8``, Eq. 1), in SI units.
"""

from __future__ import annotations

import html
from typing import Any

__all__ = ["Result"]


class Result:
    """Mixin of the result protocol. Subclasses implement :meth:`to_dict`, :meth:`summary`,
    :meth:`to_frame` and :meth:`plot`; :meth:`to_json` and :meth:`_repr_html_` follow."""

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
