"""Score grids: discrete distributions over motion, and their moments.

Estimators describe their belief about a motion component as *logits* over a fixed
support (a 1-D grid per axis, e.g. t_x in metres), or as a 2-D translation
correlation volume ``C_xy``. ``softmax(logits / τ)`` turns logits into probabilities.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.errors import ConfigError

__all__ = [
    "ScoreGrid1D",
    "ScoreGrid2D",
    "softmax",
    "grid_moments",
    "gaussian_grid",
    "resize_linear",
]


def softmax(x: ArrayLike, temperature: float = 1.0, axis: int = -1) -> NDArray[np.float64]:
    """Numerically stable ``softmax(x / temperature)`` along ``axis`` (scipy's, on float64)."""
    if not temperature > 0:
        raise ConfigError(f"softmax temperature must be positive, got {temperature}")
    import scipy.special  # here, not at the top: ~0.3 s that reading a log never needs

    return scipy.special.softmax(np.asarray(x, dtype=np.float64) / temperature, axis=axis)


def resize_linear(values: ArrayLike, bins: int) -> NDArray[np.float64]:
    """Resize a 1-D array to ``bins`` samples by linear interpolation of its *indices*.

    Pixel-centre alignment, as image resizing does it (OpenCV's ``INTER_LINEAR``,
    ``torch.nn.functional.interpolate(mode="linear", align_corners=False)``): output
    sample ``j`` reads input position ``(j + 0.5) · n / bins − 0.5``, clamped to the ends.
    What the values stand for (metres, radians) plays no part.
    """
    v = np.asarray(values, dtype=np.float64).reshape(-1)
    if v.size == 0 or int(bins) < 1:
        raise ConfigError(f"cannot resize {v.size} values to {bins} bins")
    pos = (np.arange(int(bins)) + 0.5) * (v.size / int(bins)) - 0.5
    return np.interp(np.clip(pos, 0.0, v.size - 1.0), np.arange(v.size), v)


def _check_support(support: NDArray[np.float64], name: str) -> None:
    if support.ndim != 1 or support.size < 2:
        raise ConfigError(f"{name} must be a 1-D array of at least 2 values")
    if not np.all(np.diff(support) > 0):
        raise ConfigError(f"{name} must be strictly increasing")


@dataclass(frozen=True, eq=False)
class ScoreGrid1D:
    """Logits over a 1-D support of one motion component.

    Attributes:
        support: ``(n,)`` strictly increasing support values (m for t_x/t_y, rad for θ).
        logits: ``(n,)`` unnormalised log-scores; ``softmax(logits)`` is the distribution.

    """

    support: NDArray[np.float64]
    logits: NDArray[np.float64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "support", np.asarray(self.support, dtype=np.float64))
        object.__setattr__(self, "logits", np.asarray(self.logits, dtype=np.float64))
        _check_support(self.support, "support")
        if self.logits.shape != self.support.shape:
            raise ConfigError(
                f"logits shape {self.logits.shape} != support shape {self.support.shape}"
            )

    def probabilities(self, temperature: float = 1.0) -> NDArray[np.float64]:
        """``softmax(logits / temperature)``."""
        return softmax(self.logits, temperature)

    def moments(self, temperature: float = 1.0) -> tuple[float, float]:
        """Mean and variance of the distribution (support units and units²)."""
        return grid_moments(self.support, self.logits, temperature)

    def resample(self, support: ArrayLike) -> ScoreGrid1D:
        """Linearly interpolate the logits onto another support (clamped at the ends)."""
        s = np.asarray(support, dtype=np.float64)
        return ScoreGrid1D(s, np.interp(s, self.support, self.logits))


@dataclass(frozen=True, eq=False)
class ScoreGrid2D:
    """A 2-D translation score volume, e.g. the correlation volume ``C_xy``.

    Attributes:
        support_x: ``(nx,)`` t_x values (m), strictly increasing.
        support_y: ``(ny,)`` t_y values (m), strictly increasing.
        scores: ``(nx, ny)`` scores, ``scores[i, j]`` for ``(support_x[i], support_y[j])``.
            Larger is better; treated as logits where a distribution is needed.

    """

    support_x: NDArray[np.float64]
    support_y: NDArray[np.float64]
    scores: NDArray[np.float64]

    def __post_init__(self) -> None:
        for name in ("support_x", "support_y", "scores"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=np.float64))
        _check_support(self.support_x, "support_x")
        _check_support(self.support_y, "support_y")
        if self.scores.shape != (self.support_x.size, self.support_y.size):
            raise ConfigError(
                f"scores shape {self.scores.shape} != "
                f"({self.support_x.size}, {self.support_y.size})"
            )

    def max_over_y(self) -> ScoreGrid1D:
        """Reduce over t_y with a max: the paper's C_x before interpolation."""
        return ScoreGrid1D(self.support_x, self.scores.max(axis=1))

    def max_over_x(self) -> ScoreGrid1D:
        """Reduce over t_x with a max: a score grid over t_y."""
        return ScoreGrid1D(self.support_y, self.scores.max(axis=0))


def grid_moments(
    support: ArrayLike, logits: ArrayLike, temperature: float = 1.0
) -> tuple[float, float]:
    """Mean and variance of ``softmax(logits / temperature)`` over ``support``.

    The variance includes the quantisation of the support (``Δ²/12`` for spacing
    ``Δ``), so a grid that puts all its mass on one bin still has a positive variance.
    """
    s = np.asarray(support, dtype=np.float64)
    p = softmax(logits, temperature)
    mean = float(np.sum(p * s))
    var = float(np.sum(p * (s - mean) ** 2))
    step = float(np.median(np.diff(s))) if s.size > 1 else 0.0
    return mean, var + step * step / 12.0


def gaussian_grid(
    mean: float, variance: float, support: ArrayLike, outlier: float = 0.0
) -> ScoreGrid1D:
    """The logits of a Gaussian ``N(mean, variance)`` sampled on ``support``.

    With ``outlier = 0`` the logits are the Gaussian's log-density up to a constant,
    ``−(s − mean)² / (2·variance)``: the inverse of :func:`grid_moments` up to
    quantisation (for a variance well above the spacing and a mean well inside the
    support the grid's moments come back).

    With ``0 < outlier < 1`` they are the log-probabilities of a mixture
    ``(1 − outlier)·N + outlier·uniform`` over the bins, the shape of a classifier's
    output (a peak on a floor). Unlike pure quadratic logits, whose shape after
    standardisation is the same for every variance, such a grid stays sharp or flat
    after zero-mean unit-variance normalisation as the estimate is confident or not,
    which is what the paper's softmax fuser reads.
    """
    if not variance > 0:
        raise ConfigError(f"variance must be positive, got {variance}")
    if not 0.0 <= outlier < 1.0:
        raise ConfigError(f"outlier probability must be in [0, 1), got {outlier}")
    s = np.asarray(support, dtype=np.float64)
    logits = -0.5 * (s - mean) ** 2 / variance
    if outlier > 0:
        p = softmax(logits)
        logits = np.log((1.0 - outlier) * p + outlier / s.size)
    return ScoreGrid1D(s, logits)
