"""Building blocks of lspump's self-contained HTML reports (inline CSS, figures as base64 PNG,
no external resources): tables with units in the column heads, a table of contents built from
the page's headings, and the provenance block (version, date, solver, parameter table with
sources, synthetic-data flag) that every report carries."""

from __future__ import annotations

import html
import re
from collections.abc import Mapping
from typing import Any

from ..io import json_text
from ..plotting.common import fig_to_base64
from ..provenance import HTML_ID

__all__ = ["html_table", "html_img", "html_page", "html_provenance", "heading_id"]

_CSS = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:0.6em 0}td,th{border:1px solid #bbb;padding:3px 7px;
font-size:13px;text-align:right}th{background:#eee}td.l,th.l{text-align:left}
img{max-width:100%}.bad{color:#b00}.ok{color:#070}code{font-size:12px}
nav.toc{background:#f6f6f6;border:1px solid #ddd;padding:0.4em 1.2em;margin:1em 0}
nav.toc ol{margin:0.2em 0;padding-left:1.4em}nav.toc li{margin:0.1em 0}
.synthetic{background:#fde8e8;border:2px solid #b00;color:#800;padding:0.5em 1em;
font-weight:bold}.prov{font-size:12px;color:#555}"""


def _head(c: str, units: Mapping[str, str] | None) -> str:
    u = (units or {}).get(c)
    return f"{c} [{u}]" if u else c


def html_table(
    rows: list[dict], cols: list[str] | None = None, units: Mapping[str, str] | None = None
) -> str:
    """``rows`` as a table; ``units`` maps a column to its unit, shown in the column head
    (``"re [rad/s]"``).

    Parameters
    ----------
    rows : list of dict
        One dict per row.
    cols : list of str, optional
        The columns, in order; default the keys of the first row.
    units : mapping of str to str, optional
        The unit of each column, shown in its head.
    """
    if not rows:
        return "<p>(none)</p>"
    cols = cols or list(rows[0])
    head = "".join(f"<th>{html.escape(_head(c, units))}</th>" for c in cols)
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
    """A figure as an inline PNG image.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    """
    return f'<img src="data:image/png;base64,{fig_to_base64(fig)}"/>'


def heading_id(text: str, taken: set[str]) -> str:
    """A unique ``id`` for a heading: its text in lower case, words joined by ``-``.

    Parameters
    ----------
    text : str
        The heading's text.
    taken : set of str
        The ids already used on the page (the new one is added).
    """
    plain = re.sub(r"<[^>]+>", "", html.unescape(text)).lower()
    base = re.sub(r"[^a-z0-9]+", "-", plain).strip("-") or "section"
    hid, k = base, 2
    while hid in taken:
        hid, k = f"{base}-{k}", k + 1
    taken.add(hid)
    return hid


_HEADING = re.compile(r"<h([23])>(.*?)</h\1>", re.S)


def _toc(body: str) -> tuple[str, str]:
    """``(body with ids on its h2/h3 headings, the table of contents)``."""
    taken: set[str] = set()
    items: list[tuple[int, str, str]] = []

    def add_id(m: re.Match) -> str:
        level, inner = int(m.group(1)), m.group(2)
        hid = heading_id(inner, taken)
        items.append((level, hid, re.sub(r"<[^>]+>", "", inner)))
        return f'<h{level} id="{hid}">{inner}</h{level}>'

    body = _HEADING.sub(add_id, body)
    out = ["<nav class=toc><b>Contents</b><ol>"]
    open_sub = False
    for level, hid, text in items:
        if level == 2:
            if open_sub:
                out.append("</ol></li>")
                open_sub = False
            elif len(out) > 1:
                out.append("</li>")
            out.append(f'<li><a href="#{hid}">{text}</a>')
        else:
            if not open_sub:
                out.append("<ol>")
                open_sub = True
            out.append(f'<li><a href="#{hid}">{text}</a></li>')
    if open_sub:
        out.append("</ol>")
    if items:
        out.append("</li>")
    out.append("</ol></nav>")
    return body, "".join(out)


def html_provenance(prov: Mapping[str, Any]) -> str:
    """The "Provenance" section: version, date, command, parameter set and the source of every
    value, solver settings, input data (synthetic or measured).

    Parameters
    ----------
    prov : mapping
        A provenance record (:func:`lspump.provenance.provenance`).
    """
    rows = [
        {"item": "lspump version", "value": prov.get("lspump_version")},
        {"item": "created (UTC)", "value": prov.get("created_utc")},
        {"item": "Python", "value": prov.get("python")},
        {"item": "platform", "value": prov.get("platform")},
    ]
    if prov.get("command"):
        rows.append({"item": "command", "value": prov["command"]})
    parts = ["<h2>Provenance</h2>", html_table(rows)]
    opts = prov.get("options")
    if opts:
        parts.append("<h3>Command options</h3>")
        parts.append(
            html_table([{"option": k, "value": json_text(v, indent=None)} for k, v in opts.items()])
        )
    data = prov.get("data") or []
    if data:
        parts.append("<h3>Input data</h3>")
        parts.append(
            html_table(
                [
                    {
                        "source": d.get("source"),
                        "synthetic": "SYNTHETIC (generated by a model, not measured)"
                        if d.get("synthetic")
                        else "measured",
                    }
                    for d in data
                ]
            )
        )
    s = prov.get("solver")
    if s:
        parts.append("<h3>Solver</h3>")
        parts.append(
            html_table(
                [
                    {"setting": k, "value": v if not isinstance(v, float) else f"{v:.6g}"}
                    for k, v in s.items()
                ]
            )
        )
    ps = prov.get("parameter_set")
    if ps:
        parts.append("<h3>Parameter set</h3>")
        ov = ps.get("overrides") or {}
        parts.append(
            f"<p><b>{html.escape(str(ps.get('name')))}</b>"
            + (f" (file {html.escape(str(ps['path']))})" if ps.get("path") else "")
            + (f", base {html.escape(str(ps['base']))}" if ps.get("base") else "")
            + (f"; source: {html.escape(str(ps['source']))}" if ps.get("source") else "")
            + (
                f"; overrides: {html.escape(', '.join(f'{k}={v}' for k, v in ov.items()))}"
                if ov
                else ""
            )
            + "</p>"
        )
        parts.append(
            html_table(
                [
                    {
                        "key": r["key"],
                        "value": r["value"],
                        "unit": r["unit"] or "-",
                        "source": r.get("source"),
                    }
                    for r in ps.get("values", [])
                ]
            )
        )
    return "\n".join(parts)


def html_page(
    title: str, body: str, provenance: Mapping[str, Any] | None = None, *, toc: bool = True
) -> str:
    """A complete, self-contained HTML document (inline CSS, no external resources).

    With ``provenance`` (:func:`lspump.provenance.provenance`) the page gets a one-line origin
    under its title, a banner when the data is synthetic, the "Provenance" section at the end
    and the record as JSON (``<script type="application/json" id="lspump-provenance">``).
    ``toc``: a table of contents of the ``<h2>``/``<h3>`` headings after the title.

    Parameters
    ----------
    title : str
        The page title.
    body : str
        The HTML body (headings, tables, figures).
    provenance : mapping, optional
        Provenance record (:func:`lspump.provenance.provenance`).
    toc : bool
        Add a table of contents.
    """
    top = ""
    if provenance is not None:
        from ..provenance import provenance_line

        if provenance.get("synthetic_data"):
            top += (
                "<p class=synthetic>SYNTHETIC DATA: the input data of this report was "
                "generated by a model (lspump.testbed.synthetic), not measured on a test "
                "bed.</p>"
            )
        top += f"<p class=prov>{html.escape(provenance_line(provenance))}</p>"
        body = body + "\n" + html_provenance(provenance)
    nav = ""
    if toc:
        body, nav = _toc(body)
    m = re.search(r"</h1>", body)
    cut = m.end() if m else 0
    body = body[:cut] + top + nav + body[cut:]
    script = ""
    if provenance is not None:
        js = json_text(provenance, indent=None).replace("</", "<\\/")
        script = f'<script type="application/json" id="{HTML_ID}">{js}</script>'
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
        f"</title><style>{_CSS}</style>{script}</head><body>{body}</body></html>"
    )
