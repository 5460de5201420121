"""One self-contained HTML report of a :class:`~lspump.study.Study` (figures embedded as PNG,
no network). The report reads the result objects; figures are drawn here from them."""

from __future__ import annotations

import html
import math
import os
from pathlib import Path

from ..model import equations as model
from ..study.scenarios import Study
from .html import html_img, html_page, html_table

__all__ = ["render", "write_report"]

def render(study) -> str:
    """HTML text of the report."""
    op = study.op
    parts = [f"<h1>lspump study: {html.escape(study.scenario)} "
             f"({html.escape(study.parameter_set)})</h1>"]
    parts.append("<h2>Operating point</h2>")
    parts.append(f"<p>Branch <b>{op.branch}</b>"
                 + (f", resting on stop {op.on_stop}" if op.on_stop else "")
                 + f"; margin {op.margin_pressure:.6g} Pa; linearly "
                 + ("<span class=ok>stable</span>" if op.stable else "<span class=bad>unstable"
                                                                     "</span>") + "</p>")
    parts.append(html_table([{"state": n, "value": v, "unit": model.STATE_UNITS[n],
                          "description": model.STATE_LABELS[n]}
                         for n, v in op.as_dict().items()]))
    parts += [f"<p>note: {html.escape(n)}</p>" for n in op.notes]
    parts.append("<h3>Eigenvalues of the exact Jacobian [rad/s]</h3>")
    parts.append(html_table([{"re": float(e.real), "im": float(e.imag),
                          "f [Hz]": abs(e.imag) / (2 * math.pi)}
                         for e in op.eigenvalues]))
    if study.linear_check is not None:
        parts.append("<h2>Linear against nonlinear (Ch. 4.2, Figs. 34-37)</h2>")
        parts.append("<p>Both models from the operating point perturbed by 1/1000 of each "
                     "state; the linear model uses the exact Jacobian.</p>")
        parts.append(html_table(study.linear_check.rows()))
        parts.append(html_img(study.linear_check.plot()))
    for c in study.cases:
        parts.append(f"<h2>{c.case.capitalize()} saturation case</h2>")
        parts.append(f"<p><b>Thesis (Ch. 6):</b> {html.escape(study.thesis.get(c.case, ''))}</p>")
        if c.analysis is None:
            parts.append(f"<p class=bad>Not analysed: {html.escape(c.reason or '')}</p>")
            continue
        a = c.analysis
        parts.append(f"<p>G(s) = <code>{html.escape(a.G.zpk_string())}</code></p>")
        parts.append(f"<p>Routed entries: {', '.join(a.to_dict()['routed_entries'])}; "
                     f"{html.escape(a.nonlinearity.label)}; open-loop RHP poles "
                     f"{a.open_loop_rhp_poles}; unsaturated closed loop (Nyquist) "
                     f"{'stable' if a.closed_loop_stable else 'unstable'} (eigenvalues agree: "
                     f"{a.closed_loop_stable == a.closed_loop_stable_eig})</p>")
        parts.append("<h3>Intersections of G(jω) with 1/N(A)</h3>")
        parts.append(html_table([i.to_dict() for i in a.intersections]))
        f = a.filtering
        parts.append("<h3>Filtering hypothesis</h3>")
        parts.append(html_table([{k: v for k, v in f.items()}]))
        parts.append("".join(html_img(f) for f in a.plot().values()))
        if c.verification is not None:
            parts.append("<h3>Verification by simulation</h3>")
            parts.append(html_table(c.verification.rows()))
            parts.append(html_img(c.verification.plot()))
    parts.append("<h2>Nonlinear simulation from rest</h2>")
    parts.append(f"<p><b>Thesis:</b> {html.escape(study.thesis.get('simulation', ''))}</p>")
    m = study.simulation.metrics(["x1", "x4", "x6", "swash_angle", "margin_pressure"])
    parts.append(html_table([{"signal": k, **v} for k, v in m.items()]))
    for fig in study.simulation.plot().values():
        parts.append(html_img(fig))
    return html_page(f"lspump {study.scenario}", "\n".join(parts))


def write_report(study: Study, path: str | os.PathLike) -> Path:
    """Write the report atomically (no half-written file on failure)."""
    from ..io import atomic_write, check_output_path, text_writer

    path = check_output_path(path, (".html", ".htm"), "report")
    text = render(study)
    return atomic_write(path, text_writer(text))
