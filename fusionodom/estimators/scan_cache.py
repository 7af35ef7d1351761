"""A small least-recently-used cache of per-scan results, keyed by scan identity.

Estimators compute per-scan quantities (a Cartesian image and its spectrum, a fitted
velocity) once, and reuse them when the same scan object comes back as ``previous``
in the next call. The key is the scan object's identity together with its timestamp;
the cache holds a reference to the scan, so an identity cannot be recycled by a new
object while its entry lives.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Generic, TypeVar

from fusionodom.core import RadarScan
from fusionodom.core.lru import LRUCache

__all__ = ["ScanCache", "shared_scan_value"]

V = TypeVar("V")


class ScanCache(Generic[V]):
    """LRU cache ``scan → value`` of at most ``maxsize`` entries (0 disables caching).

    Raises:
        ConfigError: ``maxsize`` is not a non-negative integer.
    """

    def __init__(self, maxsize: int) -> None:
        self._lru: LRUCache[tuple[int, int], tuple[RadarScan, V]] = LRUCache(maxsize)
        self.maxsize = maxsize

    @property
    def hits(self) -> int:
        """Lookups answered from the cache so far."""
        return self._lru.hits

    @property
    def misses(self) -> int:
        """Lookups that had to compute."""
        return self._lru.misses

    def get(self, scan: RadarScan, compute: Callable[[RadarScan], V]) -> V:
        """The cached value for ``scan``, computing (and storing) it on a miss."""
        return self._lru.get(
            (id(scan), int(scan.timestamp)),
            lambda: (scan, compute(scan)),
            valid=lambda entry: entry[0] is scan,
        )[1]

    def put(self, scan: RadarScan, value: V) -> None:
        """Store (or replace) the value for ``scan``."""
        self._lru.put((id(scan), int(scan.timestamp)), (scan, value))

    def clear(self) -> None:
        """Drop every entry."""
        self._lru.clear()

    def __len__(self) -> int:
        return len(self._lru)


_SHARED: ScanCache = ScanCache(16)


def shared_scan_value(scan: RadarScan, key: object, compute: Callable[[RadarScan], V]) -> V:
    """A per-scan value shared by every estimator in the process, e.g. a Doppler fit.

    Two estimators that need the same quantity of the same scan (the ``doppler``
    estimator's velocity fit and the ``correlative`` de-skew's) compute it once:
    values are stored per scan object and ``key`` (hashable: what is computed and
    with which configuration), for the last few scans.
    """
    values: dict = _SHARED.get(scan, lambda s: {})
    if key not in values:
        values[key] = compute(scan)
    return values[key]
