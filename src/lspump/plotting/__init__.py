"""Figures of every stage, as matplotlib Figure objects built without pyplot. Result objects'
``plot()`` methods delegate here."""

from .common import FIGURE_FORMATS, save_figure, save_figures

__all__ = ["save_figure", "save_figures", "FIGURE_FORMATS"]
