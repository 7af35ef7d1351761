"""The benchmark's task graph, and the one used by ``make-splits`` and ``simulate``.

Per seed::

    simulate (train, val, test logs) ─┬─> train mask:<variant> ×4, train dave ─┐
                                      │                                        v
                                      ├─> evaluate (training-free rows) per test log
                                      └─────────────> evaluate (learned rows) per test log

Training-free rows are scored in their own task per test log, so they run while the
models train. With the user's own logs the ``log`` tasks only check and identify a
log (path, scan count, first and last timestamp: what its key hashes).
"""

from __future__ import annotations

import dataclasses
import functools
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fusionodom.benchmark.config import BenchmarkConfig
from fusionodom.benchmark.graph import Task
from fusionodom.benchmark.rows import Row, model_roles, rows_for
from fusionodom.errors import ConfigError
from fusionodom.io import RadarLog
from fusionodom.sim.sensor import SensorConfig
from fusionodom.sim.splits import PlannedLog, plan_splits

__all__ = [
    "BenchmarkPlan",
    "EvalItem",
    "plan_benchmark",
    "simulate_task",
    "simulate_calls",
    "external_log_task",
    "train_task",
]


def simulate_task(
    *,
    route: str,
    seed: int,
    duration_s: float,
    sensor: SensorConfig,
    label: str = "",
    options: Mapping[str, Any] | None = None,
) -> Task:
    """The task that writes one simulated log (``result["log"]``, relative to its dir)."""
    return Task(
        "simulate",
        {
            "route": route,
            "seed": int(seed),
            "duration_s": float(duration_s),
            "sensor": dataclasses.asdict(sensor),
            "options": dict(options or {}),
        },
        label=label or f"simulate {route} s{seed}",
    )


def simulate_calls(
    logs: Sequence[tuple[str, int, float, Path]],
    sensor: SensorConfig,
    *,
    force: bool,
    options: Mapping[str, Any] | None = None,
) -> list[tuple[str, dict[str, Any], Path]]:
    """:meth:`Executor.map` calls writing ``(route, seed, duration_s, log_dir)`` logs.

    Each log goes straight into its ``log_dir`` (``make-splits`` and ``simulate`` keep
    their own layouts); ``force`` replaces logs already there.
    """
    return [
        (
            "simulate",
            {
                **simulate_task(route=r, seed=s, duration_s=d, sensor=sensor,
                                options=options).params,
                "subdir": ".",
                "force": force,
            },
            Path(path),
        )
        for r, s, d, path in logs
    ]


def external_log_task(path: str | Path) -> Task:
    """A user's log: checked once; its identity (not its bytes) goes into the key."""
    p = Path(path).resolve()
    log = RadarLog(p)
    ts = log.timestamps
    return Task(
        "log",
        {
            "path": str(p),
            "scans": len(log),
            "first_us": int(ts[0]) if len(ts) else 0,
            "last_us": int(ts[-1]) if len(ts) else 0,
        },
        label=f"log {p.name}",
    )


def train_task(
    *,
    model: str,
    config: BenchmarkConfig,
    seed: int,
    train: Sequence[Task],
    val: Sequence[Task],
) -> Task:
    """Training of ``model`` (``mask:<variant>`` or ``dave``) for one seed."""
    from fusionodom.benchmark.tasks import resolve_train_config

    params: dict[str, Any] = {
        "model": model,
        "profile": config.profile,
        "overrides": dict(
            config.dave_overrides if model == "dave" else config.mask_overrides
        ),
        "seed": int(seed),
        "minutes": config.train_minutes,
        "steps": config.train_steps,
    }
    # The resolved config is hashed too: a changed profile default is another task.
    params["resolved"] = resolve_train_config(params)[1]
    deps = {f"train:{i}": t for i, t in enumerate(train)}
    deps.update({f"val:{i}": t for i, t in enumerate(val)})
    return Task("train", params, deps, label=f"train {model} seed {seed}")


@dataclass(frozen=True)
class EvalItem:
    """One scored test log of one seed.

    Attributes:
        seed: the seed (replicate).
        log: the test log's name (its directory name).
        route: the simulated route, or ``""`` for a user's log.
        tasks: the evaluate tasks scoring it (training-free rows, learned rows).
    """

    seed: int
    log: str
    route: str
    tasks: tuple[Task, ...]


@dataclass(frozen=True)
class BenchmarkPlan:
    """Every task of a benchmark and how the results fit together.

    Attributes:
        config: the benchmark.
        rows: the rows scored.
        items: per seed and test log, the tasks that score it.
        roots: the tasks to run (their dependencies come with them).
    """

    config: BenchmarkConfig
    rows: tuple[Row, ...]
    items: tuple[EvalItem, ...]
    roots: tuple[Task, ...]


def _evaluate_task(
    rows: Sequence[Row], log: Task, models: Mapping[str, Task], config: BenchmarkConfig,
    label: str,
) -> Task:
    params = {
        "rows": {
            r.name: {
                "pipeline": r.pipeline_dict(config.estimator_options),
                "models": dict(r.models),
            }
            for r in rows
        },
        "step": config.step,
    }
    # The resolved configs are hashed too: a changed library default (a Doppler fit
    # setting, say) is another task, not a stale result under the same key.
    params["resolved"] = {r.name: _resolved(params["rows"][r.name]["pipeline"], r) for r in rows}
    deps = {"log": log, **{role: models[role] for r in rows for role in r.models.values()}}
    return Task("evaluate", params, deps, label=label, cpus=1.0)


def _resolved(pipeline: Mapping[str, Any], row: Row) -> dict[str, Any]:
    """A row's estimator and fuser configs with every default filled in, as plain data.

    Estimators with a trained model are left out: their training task's key holds
    their config.
    """
    out = {}
    for name in pipeline["estimators"]:
        if name not in row.models:
            opts = json.dumps(pipeline["estimator_options"].get(name, {}), sort_keys=True)
            out[name] = _plain_config("estimator", name, opts)
    out["fuser"] = _plain_config(
        "fuser", pipeline["fuser"], json.dumps(pipeline["fuser_options"], sort_keys=True)
    )
    return out


@functools.lru_cache(maxsize=64)
def _plain_config(kind: str, name: str, options_json: str) -> Any:
    from fusionodom.estimators.learned.checkpoint import as_plain
    from fusionodom.registry import create_estimator, create_fuser

    make = create_estimator if kind == "estimator" else create_fuser
    return as_plain(make(name, **json.loads(options_json)).config)


def _sim_logs(config: BenchmarkConfig, seed: int) -> dict[str, list[tuple[PlannedLog, Task]]]:
    out: dict[str, list[tuple[PlannedLog, Task]]] = {"train": [], "val": [], "test": []}
    for p in plan_splits(config.recipe_for_seed(seed)):
        task = simulate_task(
            route=p.route, seed=p.seed, duration_s=p.duration_s, sensor=config.sensor,
            label=f"simulate {p.path}",
        )
        out[p.split].append((p, task))
    return out


def plan_benchmark(config: BenchmarkConfig) -> BenchmarkPlan:
    """The task graph of ``config``.

    Raises:
        ConfigError: no test log, or learned rows without training / validation logs.
    """
    rows = rows_for(config.learned)
    if not config.simulated:
        ext = {
            k: [external_log_task(p) for p in getattr(config, f"{k}_logs")]
            for k in ("train", "val", "test")
        }
    items: list[EvalItem] = []
    roots: list[Task] = []
    for seed in range(config.seeds):
        if config.simulated:
            sim = _sim_logs(config, seed)
            train = [t for _, t in sim["train"]]
            val = [t for _, t in sim["val"]]
            tests = [(Path(p.path).name, p.route, t) for p, t in sim["test"]]
        else:
            train, val = ext["train"], ext["val"]
            tests = [(Path(t.params["path"]).name, "", t) for t in ext["test"]]
        if not tests:
            raise ConfigError("the benchmark has no test log (test split of 0 minutes?)")
        free = tuple(r for r in rows if not r.learned)
        learned = tuple(r for r in rows if r.learned)
        models: dict[str, Task] = {}
        if learned:
            if not train or not val:
                raise ConfigError("learned rows need training and validation logs")
            models = {
                m: train_task(model=m, config=config, seed=seed, train=train, val=val)
                for m in model_roles(learned)
            }
        for name, route, log in tests:
            tasks = [_evaluate_task(free, log, {}, config, f"evaluate {name} s{seed}")]
            if learned:
                tasks.append(
                    _evaluate_task(learned, log, models, config, f"evaluate learned {name} s{seed}")
                )
            items.append(EvalItem(seed, name, route, tuple(tasks)))
            roots.extend(tasks)
    return BenchmarkPlan(config, rows, tuple(items), tuple(roots))
