"""Running a task graph: in this process, on a local Ray instance, or on a Ray cluster.

Both paths call the same task function (:func:`execute`) with the same arguments; only
who calls it differs. ``workers=1`` without an address runs every task here, in graph
order, without importing Ray. Otherwise each task whose dependencies are done is
submitted as a Ray task asking for ``task.cpus`` cores (``ray.init(num_cpus=workers)``
locally, ``ray.init(address=...)`` for a cluster, whose workers must see ``--out`` on a
shared file system). Results are stored by this process as tasks finish, so an
interrupted run keeps every task that finished, and a rerun skips them.

Ray runs each task in a worker with ``OMP_NUM_THREADS`` set to its CPUs (1), so torch
uses one thread there; ``threads`` does the same in-process, which is what makes the two
paths give bit-identical numbers.
"""

from __future__ import annotations

import contextlib
import logging
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from fusionodom.benchmark.graph import Task, TaskGraph
from fusionodom.benchmark.store import TaskStore
from fusionodom.errors import ConfigError, FusionOdomError, MissingDependencyError

__all__ = ["Executor", "RunSummary", "execute", "task_spec", "TaskFunction"]

log = logging.getLogger(__name__)

#: ``fn(params, deps, workdir) -> result``: ``deps`` maps each role to
#: ``{"dir": <the dependency's directory>, "result": <its result>}``.
TaskFunction = Callable[[Mapping[str, Any], Mapping[str, Mapping[str, Any]], Path], dict]


def execute(
    kind: str,
    params: Mapping[str, Any],
    deps: Mapping[str, Mapping[str, Any]],
    workdir: str,
    threads: int | None = None,
) -> dict[str, Any]:
    """Run one task function (in this process or in a Ray worker); returns its result."""
    from fusionodom.benchmark.tasks import TASK_FUNCTIONS

    if threads is not None:
        import torch

        torch.set_num_threads(int(threads))
    fn = TASK_FUNCTIONS.get(kind)
    if fn is None:
        raise ConfigError(f"unknown task kind {kind!r}; known: {sorted(TASK_FUNCTIONS)}")
    t0 = time.perf_counter()
    result = dict(fn(params, deps, Path(workdir)))
    result["wall_s"] = time.perf_counter() - t0
    return result


@dataclass(frozen=True)
class RunSummary:
    """What :meth:`Executor.run` did.

    Attributes:
        executed: keys of the tasks run this time, in the order they finished.
        reused: keys of the tasks found finished in the store (not run again).
        wall_s: seconds the run took.
        backend: ``in-process`` or ``ray`` (with the address).
    """

    executed: tuple[str, ...]
    reused: tuple[str, ...]
    wall_s: float
    backend: str


class Executor:
    """Runs task graphs against a :class:`TaskStore`.

    Args:
        workers: parallel tasks; 1 (without ``address``) runs in-process.
        address: a Ray cluster (``ray://HOST:PORT`` or ``auto``); ``None``: local.
        threads: torch threads per in-process task (``None``: torch's default). Ray
            tasks use one thread per CPU they ask for.
        progress: show a tqdm bar over tasks.
        after_task: called as ``after_task(task, executed_so_far)`` after each task
            is stored (a hook for tests and for callers that report progress).
    """

    def __init__(
        self,
        *,
        workers: int = 1,
        address: str | None = None,
        threads: int | None = None,
        progress: bool = True,
        after_task: Callable[[Task, int], None] | None = None,
    ) -> None:
        if not (isinstance(workers, int) and workers >= 1):
            raise ConfigError(f"workers (--workers) must be a positive integer, got {workers!r}")
        self.workers = workers
        self.address = address
        self.threads = threads
        self.progress = progress
        self.after_task = after_task

    @property
    def uses_ray(self) -> bool:
        """Whether tasks go to Ray (more than one worker, or a cluster address)."""
        return self.workers > 1 or self.address is not None

    def run(self, graph: TaskGraph, store: TaskStore, desc: str = "tasks") -> RunSummary:
        """Run every task of ``graph`` that is not done in ``store``."""
        t0 = time.perf_counter()
        reused = tuple(t.key for t in graph if store.done(t.key))
        todo = [t for t in graph if not store.done(t.key)]
        executed: list[str] = []
        bar = tqdm(
            total=len(graph), initial=len(reused), unit="task", desc=desc,
            disable=not self.progress,
        )
        try:
            if todo and self.uses_ray:
                self._run_ray(todo, store, executed, bar)
                backend = f"ray ({self.address or f'local, {self.workers} CPUs'})"
            else:
                for task in todo:
                    bar.set_postfix_str(task.label, refresh=True)
                    workdir = store.begin(task.key, task_spec(task))
                    result = execute(
                        task.kind, dict(task.params), _deps(task, store), str(workdir),
                        self.threads,
                    )
                    self._stored(task, result, store, executed, bar)
                backend = "in-process"
        finally:
            bar.close()
        return RunSummary(tuple(executed), reused, time.perf_counter() - t0, backend)

    def _stored(
        self, task: Task, result: dict, store: TaskStore, executed: list[str], bar: tqdm
    ) -> None:
        store.finish(task.key, result)
        executed.append(task.key)
        bar.update(1)
        log.info("task %s (%s) done in %.1f s", task.label, task.key, result.get("wall_s", 0))
        if self.after_task is not None:
            self.after_task(task, len(executed))

    @contextlib.contextmanager
    def ray_session(self):
        """Ray, initialised for this executor (and shut down after, if started here).

        The executor's Ray calls open it themselves; hold it open around several of
        them (``with executor.ray_session(): ...``) to keep one Ray instance, and its
        started workers, for all of them.
        """
        try:
            import ray
        except ImportError as exc:  # pragma: no cover - ray is a declared dependency
            raise MissingDependencyError(
                "--workers > 1 and --address need Ray: pip install 'fusionodom[ray]'"
            ) from exc
        started = False
        if not ray.is_initialized():
            pkg_root = str(Path(__file__).resolve().parents[2])
            if self.address is None:
                # Local workers import fusionodom from the same tree as this process.
                path = os.pathsep.join(p for p in (pkg_root, os.environ.get("PYTHONPATH")) if p)
                ray.init(
                    num_cpus=self.workers,
                    # A local instance talks over loopback only, never the host's interfaces.
                    _node_ip_address="127.0.0.1",
                    include_dashboard=False,
                    log_to_driver=False,
                    runtime_env={"env_vars": {"PYTHONPATH": path}},
                )
            else:
                # Ship this version of the package to the cluster's workers.
                ray.init(
                    address=self.address,
                    runtime_env={"py_modules": [str(Path(pkg_root) / "fusionodom")]},
                )
            started = True
        try:
            yield ray
        finally:
            if started:
                ray.shutdown()

    @staticmethod
    def _get(ray, ref) -> dict[str, Any]:
        try:
            return ray.get(ref)
        except ray.exceptions.RayTaskError as exc:
            cause = getattr(exc, "cause", None)
            if isinstance(cause, FusionOdomError):
                raise cause from exc
            raise

    def map(
        self, calls: Sequence[tuple[str, Mapping[str, Any], Path]], desc: str = "tasks"
    ) -> list[dict[str, Any]]:
        """Run independent task functions ``(kind, params, workdir)``; results in order.

        No store: the caller owns the directories (``make-splits`` writes its logs
        straight into its own layout this way).
        """
        bar = tqdm(total=len(calls), unit="task", desc=desc, disable=not self.progress)
        try:
            if not (calls and self.uses_ray):
                out = []
                for kind, params, workdir in calls:
                    out.append(execute(kind, dict(params), {}, str(workdir), self.threads))
                    bar.update(1)
                return out
            with self.ray_session() as ray:
                remote = ray.remote(execute)
                refs = [
                    remote.options(num_cpus=1, max_retries=0).remote(
                        kind, dict(params), {}, str(workdir), 1
                    )
                    for kind, params, workdir in calls
                ]
                left = list(refs)
                try:
                    while left:
                        done, left = ray.wait(left, num_returns=1)
                        for ref in done:
                            self._get(ray, ref)
                            bar.update(1)
                finally:
                    for ref in left:
                        ray.cancel(ref, force=True)
                return [self._get(ray, r) for r in refs]
        finally:
            bar.close()

    def _run_ray(self, todo: list[Task], store: TaskStore, executed: list[str], bar: tqdm) -> None:
        with self.ray_session() as ray:
            remote = ray.remote(execute)
            pending = {t.key: t for t in todo}
            running: dict[Any, Task] = {}
            try:
                while pending or running:
                    ready = [
                        t for t in pending.values()
                        if all(store.done(d.key) for d in t.deps.values())
                    ]
                    for task in ready:
                        del pending[task.key]
                        workdir = store.begin(task.key, task_spec(task))
                        ref = remote.options(num_cpus=task.cpus, max_retries=0).remote(
                            task.kind, dict(task.params), _deps(task, store), str(workdir),
                            max(1, int(task.cpus)),
                        )
                        running[ref] = task
                    if not running:
                        raise ConfigError(
                            "tasks wait on dependencies that are not planned: "
                            + ", ".join(t.label or t.key for t in pending.values())
                        )
                    done, _ = ray.wait(list(running), num_returns=1)
                    for ref in done:
                        task = running.pop(ref)
                        result = self._get(ray, ref)
                        bar.set_postfix_str(task.label, refresh=True)
                        self._stored(task, result, store, executed, bar)
            finally:
                for ref in running:
                    ray.cancel(ref, force=True)


def task_spec(task: Task) -> dict[str, Any]:
    """What ``task.json`` records of a task (its kind, label, params and deps' keys)."""
    return {
        "kind": task.kind,
        "label": task.label,
        "params": dict(task.params),
        "deps": {r: t.key for r, t in task.deps.items()},
    }


def _deps(task: Task, store: TaskStore) -> dict[str, dict[str, Any]]:
    return {
        role: {"dir": str(store.path(dep.key)), "result": store.result(dep.key)}
        for role, dep in task.deps.items()
    }
