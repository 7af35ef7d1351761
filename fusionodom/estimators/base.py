"""The estimator contract."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from fusionodom.core import Estimate, RadarScan
from fusionodom.errors import ConfigError

__all__ = ["Estimator", "estimate_pair", "lookahead_of"]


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

    Lookahead (optional): an estimator that can use the scan *after* ``current`` (a
    fixed-lag smoother: the correlative de-skew with ``deskew.lookahead=1`` reads each
    scan's own sweep motion from the pair that starts at it) has an attribute
    ``lookahead`` (int, scans ahead; 0 or absent: none) and accepts
    ``estimate(previous, current, upcoming=next_scan)``. Callers that replay a log pass
    ``upcoming`` exactly when ``lookahead`` asks for it (:func:`estimate_pair`);
    streaming callers and the last pair of a log pass none, and the estimator then
    answers causally and says so in its ``info``.
    """

    name: str

    def estimate(self, previous: RadarScan | None, current: RadarScan) -> Estimate:
        """Estimate the motion from ``previous`` to ``current``."""
        ...


def lookahead_of(estimator: object) -> int:
    """How many scans after ``current`` ``estimator`` uses (its ``lookahead``; 0 if none).

    Raises:
        ConfigError: a ``lookahead`` that is not 0 or 1 (the callers hold one scan).
    """
    k = getattr(estimator, "lookahead", 0)
    if k not in (0, 1) or isinstance(k, bool):
        raise ConfigError(
            f"estimator {getattr(estimator, 'name', estimator)!r} asks for lookahead {k!r}; "
            "fusionodom callers provide 0 or 1 scans ahead"
        )
    return int(k)


def estimate_pair(
    estimator: Estimator,
    previous: RadarScan | None,
    current: RadarScan,
    upcoming: RadarScan | None = None,
) -> Estimate:
    """``estimator.estimate(previous, current)``, with ``upcoming`` when it asks for it.

    An estimator without :func:`lookahead_of` never sees ``upcoming`` (its ``estimate``
    may not accept the keyword).
    """
    if lookahead_of(estimator):
        return estimator.estimate(previous, current, upcoming=upcoming)  # type: ignore[call-arg]
    return estimator.estimate(previous, current)
