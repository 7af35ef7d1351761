"""Core result and data types shared by every layer."""

from fusionodom.core.estimate import Estimate, invalid_estimate
from fusionodom.core.grids import (
    ScoreGrid1D,
    ScoreGrid2D,
    gaussian_grid,
    grid_moments,
    resize_linear,
    softmax,
)
from fusionodom.core.scan import RadarScan

__all__ = [
    "Estimate",
    "RadarScan",
    "ScoreGrid1D",
    "ScoreGrid2D",
    "gaussian_grid",
    "grid_moments",
    "invalid_estimate",
    "resize_linear",
    "softmax",
]
