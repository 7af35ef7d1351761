"""The benchmark's task graph, and the one used by ``make-splits`` and ``simulate``.

Per seed::

    simulate (train, val, test logs) ─┬─> train mask:<variant> ×4, train dave ─┐
                                      │                                        v
                                      ├─> evaluate (training-free rows) per test log
                                      └─────────────> evaluate (learned rows) per test log

Training-free rows are scored in their own task per test log, so they run while the
models train. With the user's own logs the ``log`` tasks only check and identify a
log (path, scan count, first and last timestamp: what its key hashes).

Rows with a sensor variant (``Row.sensor``, e.g. ``no-doppler-400`` on unmodulated
logs) get the same graph of their own: their train, val and test logs are simulated
from the same recipe by the changed sensor (its overrides are in the simulate tasks'
keys, so in every key downstream; the logs are named ``<split>/<route>_s<seed>_<variant>``)
and each of their test logs is scored beside the benchmark's log of the same route and
seed (one :class:`EvalItem`), so the rows stay paired. Every other task is the one the
plan would have without those rows.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fusionodom.benchmark.config import BenchmarkConfig
from fusionodom.benchmark.graph import Task
from fusionodom.benchmark.rows import Row, SensorVariant, model_roles, rows_for, sensor_variants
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

log = logging.getLogger(__name__)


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
    sensor: SensorVariant | None = None,
) -> Task:
    """Training of ``model`` (``mask:<variant>`` or ``dave``) for one seed.

    ``sensor``: the variant the logs were simulated by (for the label only: the logs'
    tasks, hence this task's key, hold it).
    """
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
    train_config, params["resolved"] = resolve_train_config(params)
    if model.startswith("mask:"):
        # The rows give the benchmark's correlative options to the trained mask, which
        # refuses one that contradicts its training images: say so now, not after the
        # training.
        from fusionodom.estimators.correlative.config import adopt_mask_geometry

        adopt_mask_geometry(
            None, dict(config.estimator_options.get("correlative", {})),
            train_config.image_spec(), f"{model} (benchmark estimator_options against "
            "mask_overrides)",
        )
    deps = {f"train:{i}": t for i, t in enumerate(train)}
    deps.update({f"val:{i}": t for i, t in enumerate(val)})
    return Task("train", params, deps, label=f"train {model} seed {seed}{_tag(sensor)}")


def _tag(sensor: SensorVariant | None) -> str:
    return "" if sensor is None else f" ({sensor.name} logs)"


def _suffix(sensor: SensorVariant | None) -> str:
    """What a variant's log names end with (``test/mixed_s13001_nomod``)."""
    return "" if sensor is None else f"_{sensor.name}"


@dataclass(frozen=True)
class EvalItem:
    """One scored test log of one seed.

    Attributes:
        seed: the seed (replicate).
        log: the test log's name (its directory name).
        route: the simulated route, or ``""`` for a user's log.
        tasks: the evaluate tasks scoring it (training-free rows, learned rows), then
            those scoring the same route and seed simulated by each sensor variant.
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
        warnings: ``WARNING:`` lines about rows left out of this plan.
    """

    config: BenchmarkConfig
    rows: tuple[Row, ...]
    items: tuple[EvalItem, ...]
    roots: tuple[Task, ...]
    warnings: tuple[str, ...] = ()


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

    An estimator with a trained model is resolved from its options without the model
    (:func:`_before_checkpoint`): its checkpoint, a dependency, holds what it was
    trained with; its inference-time settings (the correlative covariance's τ_p, DAVE-NN's
    rotation mode) are library defaults like any other.
    """
    out = {}
    for name in pipeline["estimators"]:
        opts = json.dumps(pipeline["estimator_options"].get(name, {}), sort_keys=True)
        if name in row.models:
            out[name] = _before_checkpoint(name, opts)
        else:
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


@functools.lru_cache(maxsize=64)
def _before_checkpoint(name: str, options_json: str) -> Any:
    """The config estimator ``name`` resolves from its options alone, as plain data.

    Built without the trained model: the estimator itself where it runs without one
    (``correlative`` without its mask), else its config class (the ``config`` argument
    of its constructor) with the checkpoint field left as a placeholder.
    """
    import typing

    from fusionodom.core.options import resolve_config
    from fusionodom.estimators.learned.checkpoint import as_plain
    from fusionodom.registry import ESTIMATORS

    opts = json.loads(options_json)
    try:
        return _plain_config("estimator", name, options_json)
    except ConfigError:
        pass  # needs its model to be built (DAVE-NN)
    factory = ESTIMATORS.get(name)
    hint = typing.get_type_hints(factory.__init__).get("config")
    cls = next((a for a in typing.get_args(hint) if dataclasses.is_dataclass(a)), hint)
    if not dataclasses.is_dataclass(cls):
        raise ConfigError(f"estimator {name!r}: no config class to resolve its options with")
    if "checkpoint" in {f.name for f in dataclasses.fields(cls)}:
        opts.setdefault("checkpoint", "(the trained model)")
    return as_plain(resolve_config(cls, None, opts, f"{name} estimator"))


def _sim_logs(
    config: BenchmarkConfig, seed: int, variant: SensorVariant | None = None
) -> dict[str, list[tuple[PlannedLog, Task]]]:
    sensor = config.sensor
    if variant is not None:
        sensor = dataclasses.replace(sensor, **variant.overrides)
    out: dict[str, list[tuple[PlannedLog, Task]]] = {"train": [], "val": [], "test": []}
    for p in plan_splits(config.recipe_for_seed(seed)):
        task = simulate_task(
            route=p.route, seed=p.seed, duration_s=p.duration_s, sensor=sensor,
            label=f"simulate {p.path}{_suffix(variant)}",
        )
        out[p.split].append((p, task))
    return out


@dataclass(frozen=True)
class _Logs:
    """One seed's logs of one sensor: what its rows train on and are scored on."""

    train: list[Task]
    val: list[Task]
    tests: list[tuple[str, str, Task]]  # (name, route, task)


def _seed_logs(
    config: BenchmarkConfig, seed: int, variant: SensorVariant | None,
    ext: Mapping[str, list[Task]],
) -> _Logs:
    if not config.simulated:  # the plan keeps no variant rows for user's logs
        return _Logs(
            ext["train"], ext["val"], [(Path(t.params["path"]).name, "", t) for t in ext["test"]]
        )
    sim = _sim_logs(config, seed, variant)
    return _Logs(
        [t for _, t in sim["train"]],
        [t for _, t in sim["val"]],
        [(Path(p.path).name + _suffix(variant), p.route, t) for p, t in sim["test"]],
    )


def plan_benchmark(config: BenchmarkConfig) -> BenchmarkPlan:
    """The task graph of ``config``.

    Raises:
        ConfigError: no test log, or learned rows without training / validation logs.
    """
    rows = rows_for(config.learned)
    ext: dict[str, list[Task]] = {}
    notes: list[str] = []
    if not config.simulated:
        ext = {
            k: [external_log_task(p) for p in getattr(config, f"{k}_logs")]
            for k in ("train", "val", "test")
        }
        left_out = [r.name for r in rows if r.sensor is not None]
        if left_out:
            notes.append(
                f"WARNING: rows {', '.join(left_out)} are defined on logs simulated by "
                "another sensor; with the user's own logs they are left out"
            )
            log.warning("%s", notes[-1])
        rows = tuple(r for r in rows if r.sensor is None)
    items: list[EvalItem] = []
    roots: list[Task] = []
    for seed in range(config.seeds):
        # Per sensor: its training-free rows, learned rows, trained models and test logs.
        groups = []
        for variant in sensor_variants(rows):
            logs = _seed_logs(config, seed, variant, ext)
            if not logs.tests:
                raise ConfigError("the benchmark has no test log (test split of 0 minutes?)")
            free = tuple(r for r in rows if r.sensor == variant and not r.learned)
            learned = tuple(r for r in rows if r.sensor == variant and r.learned)
            models: dict[str, Task] = {}
            if learned:
                if not logs.train or not logs.val:
                    raise ConfigError("learned rows need training and validation logs")
                models = {
                    m: train_task(model=m, config=config, seed=seed, train=logs.train,
                                  val=logs.val, sensor=variant)
                    for m in model_roles(learned)
                }
            groups.append((free, learned, models, logs.tests))
        # Variants simulate the same recipe: their j-th test log pairs with the first's.
        for j, (name, route, _) in enumerate(groups[0][3]):
            tasks = []
            for free, learned, models, tests in groups:
                lname, _, log_task = tests[j]
                if free:
                    tasks.append(
                        _evaluate_task(free, log_task, {}, config, f"evaluate {lname} s{seed}")
                    )
                if learned:
                    tasks.append(_evaluate_task(
                        learned, log_task, models, config, f"evaluate learned {lname} s{seed}"
                    ))
            items.append(EvalItem(seed, name, route, tuple(tasks)))
            roots.extend(tasks)
    return BenchmarkPlan(config, rows, tuple(items), tuple(roots), tuple(notes))
