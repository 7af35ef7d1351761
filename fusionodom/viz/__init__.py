"""Plots (matplotlib, written as PNG): trajectories, forward-motion signals, scans."""

from fusionodom.viz.plots import plot_forward_signal, plot_scan, plot_trajectories

__all__ = ["plot_forward_signal", "plot_scan", "plot_trajectories"]
