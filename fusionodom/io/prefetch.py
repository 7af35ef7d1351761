"""Read ahead: produce the next items of an iterator in a background thread.

Decoding a 400 × 3600 PNG takes about a quarter of a classical pipeline step on one
core. OpenCV's decoder (like torch's kernels) releases the GIL, so decoding scan
``k + 1`` in a thread while scan ``k`` is processed uses the machine's second core
instead of waiting for it. Items come out in order; an exception raised by the
source is re-raised at the position where it occurred; closing the consumer (a
``break`` out of the loop) stops the thread after at most ``depth`` extra items.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Iterable, Iterator
from typing import TypeVar

from fusionodom.errors import ConfigError

__all__ = ["prefetch"]

T = TypeVar("T")

_DONE = object()


class _Raised:
    """An exception of the source, carried through the queue to the consumer."""

    def __init__(self, exc: BaseException) -> None:
        self.exc = exc


def prefetch(items: Iterable[T], depth: int = 2) -> Iterator[T]:
    """Yield ``items`` in order, producing up to ``depth`` of them ahead in a thread.

    Args:
        items: any iterable (e.g. a generator that reads and decodes scans). It is
            advanced only by the background thread.
        depth: how many items may wait decoded (memory: ``depth`` scans). ``0`` turns
            read-ahead off (items are produced in the caller's thread).

    Raises:
        ConfigError: ``depth`` is negative or not an integer.
    """
    if not isinstance(depth, int) or isinstance(depth, bool) or depth < 0:
        raise ConfigError(f"prefetch depth must be a non-negative integer, got {depth!r}")
    if depth == 0:
        yield from items
        return
    q: queue.Queue[object] = queue.Queue(maxsize=depth)
    stop = threading.Event()

    def put(obj: object) -> bool:
        while not stop.is_set():
            try:
                q.put(obj, timeout=0.05)
                return True
            except queue.Full:
                continue
        return False

    def produce() -> None:
        try:
            for item in items:
                if not put(item):
                    return
        except BaseException as exc:  # noqa: BLE001 (re-raised in the consumer)
            put(_Raised(exc))
            return
        put(_DONE)

    worker = threading.Thread(target=produce, name="fusionodom-prefetch", daemon=True)
    worker.start()
    try:
        while True:
            obj = q.get()
            if obj is _DONE:
                return
            if isinstance(obj, _Raised):
                raise obj.exc
            yield obj  # type: ignore[misc]
    finally:
        stop.set()
        worker.join()
