"""The interactive design page (``lspump app``): a local Bokeh server page with sliders for the
design parameters and, live on each change, the operating point and verdict, the eigenvalue
map, the Nyquist picture with −1/N(A) and its intersections, a simulated response and the exact
orbit (docs/app.md)."""

from .design import KNOBS, DesignPoint, evaluate, exact_orbit
from .server import serve

__all__ = ["serve", "evaluate", "exact_orbit", "DesignPoint", "KNOBS"]
