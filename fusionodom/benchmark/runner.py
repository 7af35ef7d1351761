"""One call for a whole benchmark: plan, run (resumably), aggregate, write."""

from __future__ import annotations

import json
import logging
import os
import platform
import time
from dataclasses import dataclass
from pathlib import Path

from fusionodom.benchmark.adopt import adopt_subsets
from fusionodom.benchmark.aggregate import (
    TableRow,
    build_table,
    degraded_runs,
    undertrained_models,
)
from fusionodom.benchmark.config import BenchmarkConfig
from fusionodom.benchmark.executor import Executor, RunSummary
from fusionodom.benchmark.figures import write_figures
from fusionodom.benchmark.graph import TaskGraph
from fusionodom.benchmark.plan import BenchmarkPlan, plan_benchmark
from fusionodom.benchmark.report import write_results
from fusionodom.benchmark.store import TaskStore, write_json_atomic
from fusionodom.benchmark.tasks import resolve_train_config
from fusionodom.errors import ConfigError, OutputExistsError

__all__ = ["BenchmarkOutcome", "run_benchmark", "RUN_RECORD"]

log = logging.getLogger(__name__)

#: The configuration of the latest run in an output directory.
RUN_RECORD = "benchmark.json"


@dataclass(frozen=True)
class BenchmarkOutcome:
    """What :func:`run_benchmark` did and found.

    Attributes:
        plan: the benchmark's plan.
        summary: which tasks ran and which were reused.
        table: the rows over every test log.
        by_route: the rows per simulated route.
        results_md: path of ``results.md``.
        results_json: path of ``results.json``.
        warnings: ``WARNING:`` lines about degraded runs behind the numbers.
    """

    plan: BenchmarkPlan
    summary: RunSummary
    table: list[TableRow]
    by_route: dict[str, list[TableRow]]
    results_md: Path
    results_json: Path
    warnings: tuple[str, ...] = ()


def _budget(config: BenchmarkConfig) -> str:
    if not config.learned:
        return "none (training-free rows only)"
    parts = [_epochs(config)]
    if config.train_minutes is not None:
        parts.append(f"{config.train_minutes:g} min of wall clock")
    if config.train_steps is not None:
        parts.append(f"{config.train_steps} optimiser steps")
    return " or ".join(parts) + (" (whichever comes first)" if len(parts) > 1 else "")


def _epochs(config: BenchmarkConfig) -> str:
    def epochs(model: str, overrides: dict) -> int:
        cfg, _ = resolve_train_config({"model": model, "profile": config.profile,
                                       "overrides": overrides, "seed": 0})
        return cfg.optim.epochs

    mask = epochs("mask:2-channel-doppler", config.mask_overrides)
    return f"{mask} epochs per mask, {epochs('dave', config.dave_overrides)} for DAVE-NN"


def run_benchmark(
    config: BenchmarkConfig,
    out: str | Path,
    *,
    executor: Executor | None = None,
    resume: bool = False,
    command: str = "",
) -> BenchmarkOutcome:
    """Run the benchmark ``config`` into ``out``.

    Args:
        config: what to run.
        out: the output directory (tasks, results, figures).
        executor: how to run the tasks (default: in-process).
        resume: continue in a directory that holds an earlier run: finished tasks are
            reused, unfinished ones run again. Tasks are content-addressed, so tasks
            of another configuration in the same directory are never mixed in.
        command: the command line, recorded in the results.

    Raises:
        OutputExistsError: ``out`` holds an earlier run and ``resume`` is false.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out} is a file; give a directory for the benchmark")
    record = out / RUN_RECORD
    if record.exists() and not resume:
        raise OutputExistsError(
            f"{out} holds a benchmark already ({record}); pass --resume to continue it "
            "(finished tasks are kept) or choose another --out"
        )
    if record.exists():
        try:
            before = json.loads(record.read_text()).get("config")
        except (OSError, json.JSONDecodeError):
            before = None
        if before is not None and before != json.loads(json.dumps(config.to_dict())):
            log.warning(
                "WARNING: %s was run with another configuration; only tasks whose inputs "
                "are identical are reused, the rest run now", out
            )
    executor = executor or Executor()
    plan = plan_benchmark(config)
    graph = TaskGraph(plan.roots)
    store = TaskStore(out)
    write_json_atomic(record, {"config": config.to_dict(), "tasks": [t.key for t in graph]})
    t0 = time.perf_counter()
    # Evaluate tasks whose rows a finished task scored already (a row moved out of it).
    adopted = adopt_subsets(graph, store)
    for key, donor in adopted.items():
        log.info("task %s (%s): its rows' results taken from %s", graph.get(key).label,
                 key, donor)
    summary = executor.run(graph, store, desc="benchmark")
    table = build_table(plan, store)
    routes = sorted({i.route for i in plan.items if i.route})
    by_route = {
        r: build_table(plan, store, scope=lambda i, r=r: i.route == r, scope_name=r)
        for r in routes
    }
    figures = write_figures(plan, store, out / "figures")
    logs = (
        f"simulated per seed: {config.recipe.train.minutes:g} min train, "
        f"{config.recipe.val.minutes:g} min val, {config.recipe.test.minutes:g} min test "
        f"({', '.join(config.recipe.test.routes)}), sensor {config.sensor.num_azimuths} x "
        f"{config.sensor.num_bins} bins"
        if config.simulated
        else f"{len(config.train_logs)} train, {len(config.val_logs)} val, "
        f"{len(config.test_logs)} test logs of the user's"
    )
    meta = {
        "command": command,
        "machine": f"{platform.machine()}, {os.cpu_count()} CPU cores, "
        f"{platform.system()} {platform.release()}",
        "wall_s": time.perf_counter() - t0,
        "executed": len(summary.executed),
        "reused": len(summary.reused),
        "adopted": len(adopted),
        "plan_warnings": list(plan.warnings),
        "backend": summary.backend,
        "budget": _budget(config),
        "logs": logs,
        "config": config.to_dict(),
    }
    warnings = degraded_runs(plan, store) + undertrained_models(plan, store)
    md, js = write_results(
        out, overall=table, by_route=by_route, meta=meta, figures=figures, warnings=warnings
    )
    return BenchmarkOutcome(plan, summary, table, by_route, md, js, tuple(warnings))
