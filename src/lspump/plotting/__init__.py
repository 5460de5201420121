"""Figures of every stage, as matplotlib Figure objects built without pyplot. Result objects'
``plot()`` methods delegate here."""

from .common import FIGURE_FORMATS, fig_to_base64, new_figure, save_figure, save_figures

__all__ = ["new_figure", "save_figure", "save_figures", "fig_to_base64", "FIGURE_FORMATS"]
