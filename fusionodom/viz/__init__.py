"""Plots (matplotlib, written as PNG): trajectories and forward-motion signals."""

from fusionodom.viz.plots import plot_forward_signal, plot_trajectories

__all__ = ["plot_forward_signal", "plot_trajectories"]
