"""``Estimate``: a distribution over the relative motion between two scans."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.core.grids import ScoreGrid1D, ScoreGrid2D
from fusionodom.errors import EstimateError

__all__ = ["Estimate", "invalid_estimate", "UNOBSERVED_THRESHOLD", "UNOBSERVED_VARIANCE"]

#: Variance (units²) given to a component an estimator cannot observe, e.g. θ from Doppler.
UNOBSERVED_VARIANCE = 1e6

#: A variance at or above this (a tenth of ``UNOBSERVED_VARIANCE``) marks a component as
#: unobserved, for fusers and the pipeline alike.
UNOBSERVED_THRESHOLD = 0.1 * UNOBSERVED_VARIANCE


@dataclass(frozen=True, eq=False)
class Estimate:
    """A Gaussian summary (and optional score grids) of a relative pose.

    The pose is that of the current scan expressed in the previous scan's frame
    (``docs/conventions.md``): ``mean = (t_x, t_y, θ)`` in metres and radians, x
    forward, y right, θ clockwise seen from above.

    Attributes:
        mean: ``(3,)`` float64 ``(t_x, t_y, θ)``.
        cov: ``(3, 3)`` symmetric positive-definite covariance (m², m·rad, rad²).
            A component the estimator cannot observe has variance
            :data:`UNOBSERVED_VARIANCE`.
        name: the estimator (or fuser) that produced it.
        valid: ``False`` when the estimator could not answer (first scan, no Doppler
            modulation, degenerate input); ``mean`` and ``cov`` are then placeholders
            that no consumer may use.
        grids: named score grids: ``"tx"``, ``"ty"``, ``"theta"`` (:class:`ScoreGrid1D`)
            and ``"txy"`` (:class:`ScoreGrid2D`, the translation volume), when available;
            a scan matcher may add ``"cx"``, ``"cy"`` (:class:`ScoreGrid1D`, its
            correlation over every shift of the image, max over the other axis).
        info: small diagnostics (floats or strings): e.g. ``"vx"`` (m/s), ``"reason"``.

    """

    mean: NDArray[np.float64]
    cov: NDArray[np.float64]
    name: str
    valid: bool = True
    grids: Mapping[str, ScoreGrid1D | ScoreGrid2D] = field(default_factory=dict)
    info: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        mean = np.array(self.mean, dtype=np.float64).reshape(-1)
        cov = np.array(self.cov, dtype=np.float64)
        if mean.shape != (3,):
            raise EstimateError(f"Estimate.mean must have shape (3,), got {mean.shape}")
        if cov.shape != (3, 3):
            raise EstimateError(f"Estimate.cov must have shape (3, 3), got {cov.shape}")
        if self.valid:
            if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(cov))):
                raise EstimateError(f"valid Estimate from {self.name!r} has non-finite values")
            cov = 0.5 * (cov + cov.T)
            if np.linalg.eigvalsh(cov).min() <= 0:
                raise EstimateError(
                    f"Estimate.cov from {self.name!r} is not positive definite: {cov.tolist()}"
                )
        mean.flags.writeable = False
        cov.flags.writeable = False
        object.__setattr__(self, "mean", mean)
        object.__setattr__(self, "cov", cov)
        object.__setattr__(self, "grids", MappingProxyType(dict(self.grids)))
        object.__setattr__(self, "info", MappingProxyType(dict(self.info)))

    def __reduce__(self) -> tuple:
        # Read-only mapping views do not pickle; rebuild from plain dicts (multiprocessing).
        return (
            type(self),
            (self.mean, self.cov, self.name, self.valid, dict(self.grids), dict(self.info)),
        )

    @property
    def std(self) -> NDArray[np.float64]:
        """``(3,)`` standard deviations of ``(t_x, t_y, θ)``."""
        return np.sqrt(np.diag(self.cov))

    def grid_1d(self, axis: str) -> ScoreGrid1D | None:
        """The 1-D grid for ``axis`` (``"tx"``, ``"ty"``, ``"theta"``), if present."""
        g = self.grids.get(axis)
        return g if isinstance(g, ScoreGrid1D) else None

    @classmethod
    def from_gaussian(
        cls,
        mean: ArrayLike,
        cov: ArrayLike,
        name: str,
        supports: Mapping[str, ArrayLike] | None = None,
        **kwargs: object,
    ) -> Estimate:
        """Build an estimate from a Gaussian, with 1-D grids sampled on ``supports``."""
        from fusionodom.core.grids import gaussian_grid

        m = np.asarray(mean, dtype=np.float64)
        c = np.asarray(cov, dtype=np.float64)
        axes = {"tx": 0, "ty": 1, "theta": 2}
        grids = {
            k: gaussian_grid(float(m[axes[k]]), float(c[axes[k], axes[k]]), s)
            for k, s in (supports or {}).items()
        }
        return cls(mean=m, cov=c, name=name, grids=grids, **kwargs)  # type: ignore[arg-type]


def invalid_estimate(name: str, reason: str) -> Estimate:
    """An estimate that says "no answer", with the reason in ``info["reason"]``."""
    return Estimate(
        mean=np.zeros(3),
        cov=np.eye(3) * UNOBSERVED_VARIANCE,
        name=name,
        valid=False,
        info={"reason": reason},
    )
