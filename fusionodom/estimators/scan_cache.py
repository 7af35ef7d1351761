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

__all__ = ["ScanCache"]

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
