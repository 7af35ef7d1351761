"""The estimator contract."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from fusionodom.core import Estimate, RadarScan

__all__ = ["Estimator"]


@runtime_checkable
class Estimator(Protocol):
    """Turns radar scans into a distribution over the relative motion.

    ``estimate(previous, current)`` returns the pose of ``current`` in ``previous``'s
    frame as an :class:`~fusionodom.core.Estimate`. ``previous`` is ``None`` for the
    first scan of a sequence; estimators that need two scans then return an invalid
    estimate. Estimators keep no state between calls except caches (a scan's Cartesian
    image or FFT is computed once and reused when that scan is ``previous`` next time),
    so the result depends only on the two scans and the configuration.

    Time order (one rule for estimators, fusers and the pipeline): ``current`` must be
    strictly later than ``previous``; otherwise raise
    :class:`~fusionodom.errors.ScanOrderError` through
    :func:`fusionodom.core.order.check_scan_order`, never an invalid estimate.
    An estimator that cannot work without up/down chirp modulation sets the class
    attribute ``needs_modulation = True``; a pipeline of only such estimators is
    refused on a log without modulation before the run starts.
    """

    name: str

    def estimate(self, previous: RadarScan | None, current: RadarScan) -> Estimate:
        """Estimate the motion from ``previous`` to ``current``."""
        ...
