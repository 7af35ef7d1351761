"""One least-recently-used cache for every layer that keeps a few recent results.

Scan features in the estimators (:class:`fusionodom.estimators.scan_cache.ScanCache`),
decoded scans in the replay environment and polar → Cartesian remap tables
(:func:`fusionodom.radar.cartesian.remap_table`) all keep the last few values they
computed; they share this class. It is thread-safe (the simulator and the pipeline
read logs from worker threads) and counts hits and misses so callers can report them.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

from fusionodom.errors import ConfigError

__all__ = ["LRUCache"]

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


class LRUCache(Generic[K, V]):
    """A mapping of at most ``maxsize`` entries that forgets the least recently used.

    Args:
        maxsize: how many entries to keep; 0 keeps none (every lookup computes).

    Attributes:
        maxsize: the capacity.
        hits: lookups answered from the cache so far.
        misses: lookups that had to compute.

    Raises:
        ConfigError: ``maxsize`` is not a non-negative integer.
    """

    def __init__(self, maxsize: int) -> None:
        if isinstance(maxsize, bool) or not (isinstance(maxsize, int) and maxsize >= 0):
            raise ConfigError(f"cache size must be a non-negative integer, got {maxsize!r}")
        self.maxsize = maxsize
        self.hits = 0
        self.misses = 0
        self._entries: OrderedDict[K, V] = OrderedDict()
        self._lock = threading.Lock()

    def get(
        self,
        key: K,
        compute: Callable[[], V],
        *,
        valid: Callable[[V], bool] | None = None,
    ) -> V:
        """The value stored under ``key``, or ``compute()`` stored there on a miss.

        Args:
            key: what the value is stored under.
            compute: makes the value on a miss (called without the lock held, so two
                threads missing the same key may both compute; the later one is kept).
            valid: optional check of a stored value (e.g. that it still belongs to
                the same object); a stored value failing it counts as a miss.
        """
        with self._lock:
            if key in self._entries:
                value = self._entries[key]
                if valid is None or valid(value):
                    self._entries.move_to_end(key)
                    self.hits += 1
                    return value
            self.misses += 1
        value = compute()
        self.put(key, value)
        return value

    def put(self, key: K, value: V) -> None:
        """Store (or replace) ``value`` under ``key`` as the most recently used entry."""
        if self.maxsize == 0:
            return
        with self._lock:
            self._entries[key] = value
            self._entries.move_to_end(key)
            while len(self._entries) > self.maxsize:
                self._entries.popitem(last=False)

    def clear(self) -> None:
        """Drop every entry (the hit and miss counts stay)."""
        with self._lock:
            self._entries.clear()

    def __len__(self) -> int:
        return len(self._entries)

    def __contains__(self, key: object) -> bool:
        return key in self._entries
