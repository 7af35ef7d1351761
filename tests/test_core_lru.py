"""The one LRU cache behind the scan, replay and remap-table caches."""

from __future__ import annotations

import pytest

from fusionodom.core.lru import LRUCache
from fusionodom.errors import ConfigError


def test_evicts_the_least_recently_used_and_counts():
    cache: LRUCache[str, int] = LRUCache(2)
    made: list[str] = []

    def make(k: str) -> int:
        made.append(k)
        return len(made)

    assert cache.get("a", lambda: make("a")) == 1
    assert cache.get("b", lambda: make("b")) == 2
    assert cache.get("a", lambda: make("a")) == 1  # a is now the most recent
    assert cache.get("c", lambda: make("c")) == 3  # evicts b, not a
    assert "a" in cache and "b" not in cache and len(cache) == 2
    assert cache.get("b", lambda: make("b")) == 4
    assert made == ["a", "b", "c", "b"]
    assert (cache.hits, cache.misses) == (1, 4)


def test_size_zero_stores_nothing_and_invalid_entries_are_recomputed():
    none: LRUCache[int, int] = LRUCache(0)
    assert none.get(1, lambda: 5) == 5 and none.get(1, lambda: 6) == 6 and len(none) == 0
    cache: LRUCache[int, list[int]] = LRUCache(4)
    first = cache.get(1, lambda: [1])
    first.append(99)  # the stored value no longer passes the check below
    second = cache.get(1, lambda: [2], valid=lambda v: len(v) == 1)
    assert second == [2] and cache.get(1, lambda: [3]) is second
    cache.put(1, [4])  # replaces, and counts as neither a hit nor a miss
    assert cache.get(1, lambda: [5]) == [4] and (cache.hits, cache.misses) == (2, 2)
    cache.clear()
    assert len(cache) == 0


@pytest.mark.parametrize("bad", [-1, 2.5, True, "3"])
def test_bad_size_is_a_config_error(bad):
    with pytest.raises(ConfigError, match="cache size"):
        LRUCache(bad)


def test_scan_cache_keys_by_scan_identity(scan_factory):
    from fusionodom.estimators.scan_cache import ScanCache

    cache: ScanCache[int] = ScanCache(2)
    a, b = scan_factory(), scan_factory()  # equal content, distinct objects
    assert cache.get(a, lambda s: 1) == 1
    assert cache.get(b, lambda s: 2) == 2  # another object: computed, not a's value
    assert cache.get(a, lambda s: 3) == 1
    cache.put(b, 7)
    assert cache.get(b, lambda s: 8) == 7 and (cache.hits, cache.misses) == (2, 2)
