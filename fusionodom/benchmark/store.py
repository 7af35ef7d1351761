"""A content-addressed, resumable store of benchmark tasks.

Every task has a key: its kind and a hash of its full configuration *and* of the keys
of the tasks it depends on (a Merkle hash), so two configurations never share a task
unless every input of that task is the same, and a changed upstream task (another
seed, another training budget) changes every key downstream of it. Layout::

    DIR/tasks/<kind>-<hash>/task.json     what the task is (written when it starts)
    DIR/tasks/<kind>-<hash>/result.json   what it produced (written last, atomically)
    DIR/tasks/<kind>-<hash>/...           its artefacts (a log, a checkpoint, CSVs)

A task is *done* exactly when its ``result.json`` exists; a directory without one is
what an interrupted run left, and the task is run again from a clean directory.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from fusionodom.errors import LogFormatError
from fusionodom.io.atomic import atomic_path

__all__ = ["TaskStore", "task_key", "write_atomic", "write_json_atomic", "canonical_json"]

#: Bumped when a task's meaning changes in a way its parameters do not show.
STORE_FORMAT = 1
RESULT = "result.json"
SPEC = "task.json"


def canonical_json(value: Any) -> str:
    """JSON with sorted keys and no whitespace: the same data gives the same text."""
    return json.dumps(
        value, sort_keys=True, separators=(",", ":"), allow_nan=False, default=_plain
    )


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):  # read-only mapping views
        return dict(value)
    raise TypeError(f"task parameters must be JSON data, got {type(value).__name__}")


def task_key(kind: str, params: Mapping[str, Any], deps: Mapping[str, str]) -> str:
    """``<kind>-<16 hex digits>``: a hash of the kind, the parameters and the deps' keys."""
    text = canonical_json(
        {"format": STORE_FORMAT, "kind": kind, "params": params, "deps": dict(deps)}
    )
    return f"{kind}-{hashlib.sha256(text.encode()).hexdigest()[:16]}"


def write_atomic(path: str | Path, data: bytes | str) -> Path:
    """Write ``data`` to a temporary file beside ``path``, then rename it over ``path``.

    A reader (or a run interrupted at any moment) sees the old file or the new one,
    never a truncated one.
    """
    p = Path(path)
    raw = data.encode() if isinstance(data, str) else data
    with atomic_path(p) as tmp:
        tmp.write_bytes(raw)
    return p


def write_json_atomic(path: str | Path, value: Any) -> Path:
    """:func:`write_atomic` of ``value`` as indented JSON (NaN refused: use ``None``)."""
    return write_atomic(path, json.dumps(value, indent=2, allow_nan=False) + "\n")


class TaskStore:
    """The task directories under ``root/tasks``.

    Args:
        root: the benchmark's output directory (``--out``).
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.tasks_dir = self.root / "tasks"

    def path(self, key: str) -> Path:
        """The directory of task ``key``."""
        return self.tasks_dir / key

    def done(self, key: str) -> bool:
        """Whether task ``key`` finished (its ``result.json`` exists)."""
        return (self.path(key) / RESULT).is_file()

    def result(self, key: str) -> dict[str, Any]:
        """The stored result of a finished task.

        Raises:
            LogFormatError: the task is not done, or its result is unreadable.
        """
        p = self.path(key) / RESULT
        try:
            return json.loads(p.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise LogFormatError(
                f"{p}: cannot read a finished task's result ({exc}); delete {p.parent} "
                "to run the task again"
            ) from exc

    def begin(self, key: str, spec: Mapping[str, Any]) -> Path:
        """Start (or restart) task ``key``: a clean directory holding its ``task.json``."""
        d = self.path(key)
        if d.exists():  # what an interrupted run left behind
            shutil.rmtree(d)
        d.mkdir(parents=True)
        write_json_atomic(d / SPEC, dict(spec))
        return d

    def finish(self, key: str, result: Mapping[str, Any]) -> None:
        """Mark task ``key`` done with ``result`` (atomically: the task is done or not)."""
        write_json_atomic(self.path(key) / RESULT, dict(result))
