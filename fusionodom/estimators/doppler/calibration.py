"""Calibrating Doppler velocities against ground truth: the constant β, a linear fix.

A Doppler shift is read as ``u = −Δr / (2β + δt)`` with the β the log's config states.
If the sensor's true constant is ``β* = k β`` every speed comes out ``k`` times too
large (to a relative ``(δt / 2β)² ≈ 4·10⁻⁵``: the neighbouring pairs' ``δt = ±Δt_row``
alternate in sign and cancel to first order), so the slope of fitted against true
forward speed is ``k`` and ``β* = k β``. Lisus et al. (2024) instead correct the
velocity itself, ``v ← a v̂ + b``; :func:`linear_correction` fits ``(a, b)``.

Both are Cauchy-weighted least squares (moving objects and bad fits are outliers)
with standard errors from the weighted residuals.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from fusionodom.errors import ConfigError

__all__ = ["LinearFit", "linear_correction", "speed_scale"]


@dataclass(frozen=True, kw_only=True)
class LinearFit:
    """``y ≈ slope · x + intercept`` with standard errors.

    Attributes:
        slope, intercept: the fit (intercept in m/s; 0 when fitted through the origin).
        slope_se, intercept_se: their standard errors.
        used: points with weight above one half (not outliers).
        total: points offered.
    """

    slope: float
    intercept: float
    slope_se: float
    intercept_se: float
    used: int
    total: int


def _irls(x: np.ndarray, y: np.ndarray, with_intercept: bool, scale: float) -> LinearFit:
    a = np.column_stack([x, np.ones_like(x)]) if with_intercept else x[:, None]
    w = np.ones_like(x)
    for _ in range(20):
        aw = a * w[:, None]
        coef = np.linalg.solve(aw.T @ a, aw.T @ y)
        r = y - a @ coef
        w = 1.0 / (1.0 + (r / scale) ** 2)
    aw = a * w[:, None]
    normal = aw.T @ a
    coef = np.linalg.solve(normal, aw.T @ y)
    r = y - a @ coef
    dof = max(float(w.sum()) - a.shape[1], 1.0)
    cov = float(np.sum(w * r * r) / dof) * np.linalg.inv(normal)
    se = np.sqrt(np.diag(cov))
    return LinearFit(
        slope=float(coef[0]),
        intercept=float(coef[1]) if with_intercept else 0.0,
        slope_se=float(se[0]),
        intercept_se=float(se[1]) if with_intercept else 0.0,
        used=int(np.sum(w > 0.5)),
        total=int(x.size),
    )


def _pairs(estimated: ArrayLike, true: ArrayLike, min_speed: float) -> tuple[np.ndarray, ...]:
    e = np.asarray(estimated, dtype=np.float64).reshape(-1)
    t = np.asarray(true, dtype=np.float64).reshape(-1)
    if e.shape != t.shape:
        raise ConfigError(f"{e.size} estimated speeds but {t.size} true ones")
    ok = np.isfinite(e) & np.isfinite(t) & (np.abs(t) > min_speed)
    if ok.sum() < 3:
        raise ConfigError(
            f"only {int(ok.sum())} scans with a valid Doppler fit and ground-truth speed above "
            f"{min_speed} m/s; calibration needs a log where the vehicle drives"
        )
    return e[ok], t[ok]


def speed_scale(
    estimated: ArrayLike, true: ArrayLike, *, min_speed: float = 1.0, scale_m_s: float = 0.1
) -> LinearFit:
    """Slope ``k`` of ``v̂ = k v`` through the origin (β* = k β; module docstring)."""
    e, t = _pairs(estimated, true, min_speed)
    return _irls(t, e, False, scale_m_s)


def linear_correction(
    estimated: ArrayLike, true: ArrayLike, *, min_speed: float = 1.0, scale_m_s: float = 0.1
) -> LinearFit:
    """Lisus et al.'s correction ``v = a v̂ + b`` (slope ``a``, intercept ``b`` in m/s)."""
    e, t = _pairs(estimated, true, min_speed)
    return _irls(e, t, True, scale_m_s)
