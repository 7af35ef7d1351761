"""A small least-recently-used cache of per-scan results, keyed by scan identity.

Estimators compute per-scan quantities (a Cartesian image and its spectrum, a fitted
velocity) once, and reuse them when the same scan object comes back as ``previous``
in the next call. The key is the scan object's identity together with its timestamp;
the cache holds a reference to the scan, so an identity cannot be recycled by a new
object while its entry lives.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from typing import Generic, TypeVar

from fusionodom.core import RadarScan
from fusionodom.errors import ConfigError

__all__ = ["ScanCache"]

V = TypeVar("V")


class ScanCache(Generic[V]):
    """LRU cache ``scan → value`` of at most ``maxsize`` entries (0 disables caching)."""

    def __init__(self, maxsize: int) -> None:
        if not (isinstance(maxsize, int) and maxsize >= 0):
            raise ConfigError(f"cache size must be a non-negative integer, got {maxsize!r}")
        self.maxsize = maxsize
        self._entries: OrderedDict[tuple[int, int], tuple[RadarScan, V]] = OrderedDict()
        self.hits = 0
        self.misses = 0

    def get(self, scan: RadarScan, compute: Callable[[RadarScan], V]) -> V:
        """The cached value for ``scan``, computing (and storing) it on a miss."""
        key = (id(scan), int(scan.timestamp))
        entry = self._entries.get(key)
        if entry is not None and entry[0] is scan:
            self._entries.move_to_end(key)
            self.hits += 1
            return entry[1]
        self.misses += 1
        value = compute(scan)
        if self.maxsize > 0:
            self._entries[key] = (scan, value)
            self._entries.move_to_end(key)
            while len(self._entries) > self.maxsize:
                self._entries.popitem(last=False)
        return value

    def clear(self) -> None:
        """Drop every entry."""
        self._entries.clear()

    def __len__(self) -> int:
        return len(self._entries)
