"""Evaluate tasks answered by a finished task that scored more rows on the same inputs.

An evaluate task scores its rows one by one (:func:`fusionodom.pipeline.comparison.
compare`: every row equals a plain pipeline run of that row), so a finished evaluate
task on the same log, with the same step, whose rows include every row of a planned
one with the same pipeline, resolved config and trained models, already holds that
task's answer. That happens when a row leaves a task (``no-doppler-400`` left the
learned rows' task of the modulated logs for a task of its own on unmodulated logs):
the smaller task's key is new, its numbers are not. :func:`adopt_subsets` writes such a
task from the larger one (its rows' CSVs, their frames, its results, ``adopted_from``
naming the donor) instead of running it again.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from fusionodom.benchmark.executor import task_spec
from fusionodom.benchmark.graph import Task
from fusionodom.benchmark.store import SPEC, TaskStore, canonical_json
from fusionodom.benchmark.tasks import FRAMES_FILE, row_slug

__all__ = ["find_donors", "adopt_subsets"]

#: Parameters of an evaluate task that hold one entry per row.
_PER_ROW = ("rows", "resolved")


def _plain(value: Any) -> Any:
    return json.loads(canonical_json(value))


def _finished_evaluates(store: TaskStore) -> list[dict[str, Any]]:
    """The specs (``task.json``) of the finished evaluate tasks in ``store``, with their keys."""
    out = []
    if not store.tasks_dir.is_dir():
        return out
    for d in sorted(store.tasks_dir.glob("evaluate-*")):
        if not store.done(d.name):
            continue
        try:
            spec = json.loads((d / SPEC).read_text())
        except (OSError, json.JSONDecodeError):
            continue  # unreadable: never a donor
        out.append({**spec, "key": d.name})
    return out


def _serves(donor: Mapping[str, Any], task: Task) -> bool:
    """Whether finished ``donor`` scored every row of ``task`` on exactly its inputs."""
    params = _plain(task.params)
    dp = donor.get("params", {})
    if {k: v for k, v in params.items() if k not in _PER_ROW} != {
        k: v for k, v in dp.items() if k not in _PER_ROW
    }:
        return False
    deps = donor.get("deps", {})
    if any(deps.get(role) != dep.key for role, dep in task.deps.items()):
        return False
    return all(
        name in dp.get(k, {}) and dp[k][name] == params[k][name]
        for name in params["rows"]
        for k in _PER_ROW
    )


def find_donors(tasks: Iterable[Task], store: TaskStore) -> dict[str, str]:
    """Planned evaluate task key → the key of a finished task that holds its answer.

    Only tasks not done yet; reads ``store``, writes nothing.
    """
    todo = [t for t in tasks if t.kind == "evaluate" and not store.done(t.key)]
    if not todo:
        return {}
    donors = _finished_evaluates(store)
    out = {}
    for t in todo:
        d = next((d for d in donors if d["key"] != t.key and _serves(d, t)), None)
        if d is not None:
            out[t.key] = d["key"]
    return out


def _adopt(task: Task, donor: str, store: TaskStore, spec: Mapping[str, Any]) -> None:
    src = store.path(donor)
    result = store.result(donor)
    names = list(task.params["rows"])
    slugs = {row_slug(n) for n in names}
    workdir = store.begin(task.key, spec)
    shutil.copy2(src / "ground_truth.csv", workdir / "ground_truth.csv")
    (workdir / "rows").mkdir()
    for s in slugs:
        shutil.copy2(src / "rows" / f"{s}.csv", workdir / "rows" / f"{s}.csv")
    with np.load(src / FRAMES_FILE) as z:
        kept = {k: z[k] for k in z.files if "__" not in k or k.split("__", 1)[1] in slugs}
    # No temporary file needed: the task counts as done only once its result is stored.
    np.savez(workdir / FRAMES_FILE, **kept)
    store.finish(task.key, {
        "log": result["log"],
        "rows": {n: result["rows"][n] for n in names},
        "frames": FRAMES_FILE,
        "wall_s": 0.0,
        "adopted_from": donor,
    })


def adopt_subsets(tasks: Iterable[Task], store: TaskStore) -> dict[str, str]:
    """Write every planned evaluate task a finished one already answers (see module doc).

    Returns:
        adopted task key → its donor's key.
    """
    tasks = list(tasks)
    donors = find_donors(tasks, store)
    by_key = {t.key: t for t in tasks}
    for key, donor in donors.items():
        _adopt(by_key[key], donor, store, task_spec(by_key[key]))
    return donors

