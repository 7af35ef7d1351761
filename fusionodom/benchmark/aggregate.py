"""The table: each row's metrics pooled over a seed's test logs, then mean ± std over seeds.

Within a seed the test logs are pooled as the KITTI devkit pools sequences: the
translational and rotational errors are means over *all* segments of all logs (each
log's mean weighted by its segment count); catastrophic frames and frames are summed.
Over seeds: the mean and the sample standard deviation (``ddof = 1``; none for a
single seed), with every seed's value kept.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

from fusionodom.benchmark.plan import BenchmarkPlan, EvalItem
from fusionodom.benchmark.rows import Row
from fusionodom.benchmark.store import TaskStore

__all__ = [
    "Stat",
    "TableRow",
    "build_table",
    "pool_logs",
    "degraded_runs",
    "undertrained_models",
    "METRICS",
]

#: The metrics of the table, in column order.
METRICS = ("translation_error_pct", "rotation_error_deg_per_km", "catastrophic_frames", "frames")


@dataclass(frozen=True)
class Stat:
    """A metric over seeds.

    Attributes:
        mean: the mean over seeds with a value (``None`` if none has one).
        std: the sample standard deviation (``None`` with fewer than two values).
        values: each seed's value (``None`` where it had none), by seed.
    """

    mean: float | None
    std: float | None
    values: tuple[float | None, ...]

    @classmethod
    def of(cls, values: Sequence[float | None]) -> Stat:
        """Mean and sample std of the values that are not ``None``."""
        xs = [float(v) for v in values if v is not None and math.isfinite(float(v))]
        mean = sum(xs) / len(xs) if xs else None
        std = (
            math.sqrt(sum((x - mean) ** 2 for x in xs) / (len(xs) - 1))
            if len(xs) > 1 and mean is not None
            else None
        )
        return cls(mean, std, tuple(values))


@dataclass(frozen=True)
class TableRow:
    """One row of the table.

    Attributes:
        name: the row's label.
        description: what it is.
        group: ``paper`` or ``project``.
        scope: ``all`` (every test log) or a route name.
        paper: Table II's ``(translational %, rotational °/km)`` on the real RDD.
        stats: metric name → :class:`Stat` over seeds.
        sensor: the row's logs when not the benchmark's own: ``{"name", "overrides",
            "description"}`` of its :class:`~fusionodom.benchmark.rows.SensorVariant`.
    """

    name: str
    description: str
    group: str
    scope: str
    paper: tuple[float, float] | None
    stats: Mapping[str, Stat]
    sensor: Mapping[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain data for ``results.json``."""
        return {
            "name": self.name,
            "description": self.description,
            "group": self.group,
            "scope": self.scope,
            "paper_rdd": None
            if self.paper is None
            else {
                "translation_error_pct": self.paper[0],
                "rotation_error_deg_per_km": self.paper[1],
            },
            "sensor": None if self.sensor is None else dict(self.sensor),
            **{k: asdict(v) for k, v in self.stats.items()},
        }


def pool_logs(per_log: Sequence[Mapping[str, Any]]) -> dict[str, float | int | None]:
    """One seed's metrics over its test logs (segment-weighted means, summed counts)."""
    out: dict[str, float | int | None] = {}
    for key in ("translation_error_pct", "rotation_error_deg_per_km"):
        num = den = 0.0
        for m in per_log:
            v, n = m.get(key), m.get("segments") or 0
            if v is not None and n:
                num += float(v) * n
                den += n
        out[key] = num / den if den else None
    for key in ("catastrophic_frames", "frames"):
        vals = [m.get(key) for m in per_log]
        out[key] = None if any(v is None for v in vals) else int(sum(vals))
    return out


def _row_metrics(
    item: EvalItem, store: TaskStore, row: str
) -> Mapping[str, Any] | None:
    for t in item.tasks:
        if row in t.params["rows"] and store.done(t.key):
            return store.result(t.key)["rows"].get(row)
    return None


def build_table(
    plan: BenchmarkPlan,
    store: TaskStore,
    scope: Callable[[EvalItem], bool] | None = None,
    scope_name: str = "all",
) -> list[TableRow]:
    """Every row of ``plan`` from the finished tasks in ``store``.

    Args:
        plan: the benchmark.
        store: where its tasks' results are.
        scope: which test logs count (default: all).
        scope_name: the label of that choice (``all`` or a route).
    """
    items = [i for i in plan.items if scope is None or scope(i)]
    seeds = sorted({i.seed for i in items})
    table = []
    for row in plan.rows:
        per_seed = []
        for s in seeds:
            logs = [_row_metrics(i, store, row.name) for i in items if i.seed == s]
            got = [m for m in logs if m is not None]
            per_seed.append(pool_logs(got) if got and len(got) == len(logs) else {})
        stats = {k: Stat.of([p.get(k) for p in per_seed]) for k in METRICS}
        table.append(_table_row(row, scope_name, stats))
    return table


def _table_row(row: Row, scope: str, stats: Mapping[str, Stat]) -> TableRow:
    v = row.sensor
    sensor = None if v is None else {
        "name": v.name, "overrides": dict(v.overrides), "description": v.description
    }
    return TableRow(row.name, row.description, row.group, scope, row.paper, stats, sensor)


def degraded_runs(plan: BenchmarkPlan, store: TaskStore) -> list[str]:
    """One ``WARNING:`` sentence per row and test log whose run was degraded.

    A degraded run (an estimator without answers for many frames, frames on the motion
    prior, unreadable scans; :mod:`fusionodom.pipeline.health`) still has numbers in
    the table; these lines say which ones rest on such runs.
    """
    out = []
    for item in plan.items:
        for row in plan.rows:
            m = _row_metrics(item, store, row.name) or {}
            health = m.get("health") or {}
            if health.get("degraded"):
                out.append(
                    f"WARNING: `{row.name}` on {item.log} (seed {item.seed}) is degraded: "
                    + "; ".join(health.get("reasons", []))
                )
    return out


def undertrained_models(plan: BenchmarkPlan, store: TaskStore) -> list[str]:
    """One ``WARNING:`` sentence per trained model that stopped inside its first epoch.

    With a budget in wall-clock minutes (``--train-minutes``) a model on a machine
    busy with other work may get a fraction of one epoch and its rows score an
    untrained network (the profiles' own budgets are epochs). The numbers stay in
    the table; these lines say which models they rest on, with the throughput the
    training got.
    """
    trainings: dict[str, str] = {}
    for item in plan.items:
        for t in item.tasks:
            for dep in t.deps.values():
                if dep.kind == "train" and store.done(dep.key):
                    trainings.setdefault(dep.key, dep.label)
    out = []
    for key, label in trainings.items():
        history = store.result(key).get("history") or []
        if len(history) > 1 or (history and not history[0].get("partial")):
            continue
        first = history[0] if history else {}
        out.append(
            f"WARNING: {label} stopped inside its first epoch "
            f"({first.get('scans_per_s', float('nan')):.1f} scans/s within its budget; "
            f"validation t_x RMS {first.get('val_tx_rms_m', float('nan')):.3f} m): the rows "
            "using it score an undertrained model; rerun on a quieter machine, with more "
            "--train-minutes or with --train-steps"
        )
    return out
