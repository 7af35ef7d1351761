"""Tasks and the graph they form: what runs, on what, after what.

A :class:`Task` is plain data (picklable, JSON-able parameters) naming a task
function by its kind; the executor runs the same function in-process or as a Ray task.
Its key (:func:`~fusionodom.benchmark.store.task_key`) hashes its parameters and its
dependencies' keys, so equal tasks planned twice (say the same simulated log asked for
by two commands) are one task.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from fusionodom.benchmark.store import task_key
from fusionodom.errors import ConfigError

__all__ = ["Task", "TaskGraph"]


@dataclass(frozen=True, eq=False)
class Task:
    """One unit of work.

    Attributes:
        kind: the task function (``simulate``, ``train``, ``evaluate``).
        params: its JSON-able parameters; everything that can change its output.
        deps: role → the task it needs (e.g. ``{"log": <simulate task>}``).
        label: a short human name for progress bars and errors.
        cpus: CPU cores the task asks for on a Ray worker.
    """

    kind: str
    params: Mapping[str, Any]
    deps: Mapping[str, Task] = field(default_factory=dict)
    label: str = ""
    cpus: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "params", MappingProxyType(dict(self.params)))
        object.__setattr__(self, "deps", MappingProxyType(dict(self.deps)))
        key = task_key(self.kind, self.params, {r: t.key for r, t in self.deps.items()})
        object.__setattr__(self, "_key", key)

    def __reduce__(self) -> tuple:
        # Read-only mapping views do not pickle (Ray sends tasks to workers).
        return (_rebuild, (self.kind, dict(self.params), dict(self.deps), self.label, self.cpus))

    @property
    def key(self) -> str:
        """The content address of the task (``<kind>-<hash>``)."""
        return self._key  # type: ignore[attr-defined]


def _rebuild(*args: Any) -> Task:
    return Task(*args)


class TaskGraph:
    """Tasks in an order where each comes after its dependencies; duplicates merged.

    Args:
        roots: the tasks wanted; their dependencies are added.
    """

    def __init__(self, roots: Iterable[Task]) -> None:
        self._tasks: dict[str, Task] = {}
        for t in roots:
            self._add(t, ())

    def _add(self, task: Task, path: tuple[str, ...]) -> None:
        if task.key in path:  # cannot happen: keys hash their deps' keys; a guard
            raise ConfigError(f"task {task.label or task.key} depends on itself")
        if task.key in self._tasks:
            return
        for dep in task.deps.values():
            self._add(dep, (*path, task.key))
        self._tasks[task.key] = task

    def __iter__(self):
        return iter(self._tasks.values())

    def __len__(self) -> int:
        return len(self._tasks)

    def __contains__(self, key: object) -> bool:
        return key in self._tasks

    def get(self, key: str) -> Task:
        """The task with ``key``."""
        return self._tasks[key]
