"""Plots of respiratory volume over time (matplotlib, the ``plot`` extra):
:mod:`respira.plot.volume`."""

from .volume import describe, describe_layer, plot_all, plot_figure1, plot_grid, plot_timelines

__all__ = ["describe", "describe_layer", "plot_all", "plot_figure1", "plot_grid", "plot_timelines"]
