"""Building blocks of lspump's self-contained HTML reports (inline CSS, figures as base64 PNG,
no external resources)."""

from __future__ import annotations

import html

from ..plotting.common import fig_to_base64

__all__ = ["html_table", "html_img", "html_page"]

_CSS = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:0.6em 0}td,th{border:1px solid #bbb;padding:3px 7px;
font-size:13px;text-align:right}th{background:#eee}td.l,th.l{text-align:left}
img{max-width:100%}.bad{color:#b00}.ok{color:#070}code{font-size:12px}"""


def html_table(rows: list[dict], cols: list[str] | None = None) -> str:
    if not rows:
        return "<p>(none)</p>"
    cols = cols or list(rows[0])
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = []
    for r in rows:
        cells = []
        for c in cols:
            v = r.get(c)
            if isinstance(v, float):
                s = f"{v:.5g}"
                cls = ""
            else:
                s = "-" if v is None else str(v)
                cls = ' class="l"'
            cells.append(f"<td{cls}>{html.escape(s)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def html_img(fig) -> str:
    """A figure as an inline PNG image."""
    return f'<img src="data:image/png;base64,{fig_to_base64(fig)}"/>'


def html_page(title: str, body: str) -> str:
    """A complete, self-contained HTML document (inline CSS, no external resources)."""
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
            f"</title><style>{_CSS}</style></head><body>{body}</body></html>")


