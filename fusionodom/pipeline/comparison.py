"""Compare several pipelines on one log, computing each estimator only once.

Methods that share an estimator (say ``correlative`` under the softmax, Kalman and
pose-graph fusers) see the very same estimates: the first pipeline that needs an
estimator runs it and records its answers, later ones replay them. So a comparison
costs one pass of each estimator plus one cheap pass per fuser, and differences
between rows come from the fusers alone. The recorded estimates (correlation volumes
included, about 30 kB a scan pair at the defaults) stay in memory for the whole
comparison: fine for demo- and benchmark-sized logs, about 0.4 GB for an hour.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from fusionodom.core import Estimate, RadarScan
from fusionodom.estimators.base import Estimator, estimate_pair, lookahead_of
from fusionodom.fusers.base import Fuser
from fusionodom.io import RadarLog
from fusionodom.pipeline.config import PipelineConfig
from fusionodom.pipeline.evaluation import evaluate
from fusionodom.pipeline.pipeline import Pipeline
from fusionodom.pipeline.trajectory import Trajectory, ground_truth_trajectory
from fusionodom.registry import create_estimator, create_fuser

__all__ = ["MethodResult", "compare", "format_table"]


class _Recorded:
    """Runs an estimator once per scan pair and replays the answer afterwards."""

    def __init__(self, inner: Estimator, store: dict[tuple[int | None, int], Estimate]) -> None:
        self.inner = inner
        self.name = getattr(inner, "name", "estimator")
        self.store = store
        #: the inner estimator's: the pipeline then passes the next scan through
        self.lookahead = lookahead_of(inner)

    def estimate(
        self, previous: RadarScan | None, current: RadarScan, *, upcoming: RadarScan | None = None
    ) -> Estimate:
        # Every method replays the same log, so the pair's upcoming scan is the same too.
        key = (None if previous is None else previous.timestamp, current.timestamp)
        if key not in self.store:
            self.store[key] = estimate_pair(self.inner, previous, current, upcoming)
        return self.store[key]


class _FuserLog:
    """Passes every call to a fuser and keeps the scalar diagnostics of each answer."""

    def __init__(self, inner: Fuser) -> None:
        self.inner = inner
        self.name = inner.name
        self.info: list[dict[str, float]] = []

    @property
    def inputs(self) -> tuple[str, ...]:
        return self.inner.inputs

    def reset(self) -> None:
        self.inner.reset()
        self.info = []

    def update(self, estimates: Mapping[str, Estimate], dt: float) -> Estimate:
        fused = self.inner.update(estimates, dt)
        self.info.append(
            {k: float(v) for k, v in fused.info.items() if isinstance(v, (int, float))}
        )
        return fused


@dataclass(frozen=True)
class MethodResult:
    """One row of a comparison.

    Attributes:
        name: the method's label.
        config: its pipeline configuration.
        trajectory: its trajectory.
        metrics: :func:`~fusionodom.pipeline.evaluation.evaluate` output, or ``None``
            without ground truth.
        fuser_info: per fused step, the fuser's numeric diagnostics (e.g. the softmax
            weights ``w_S``, ``w_D``), in the order of the trajectory's scan pairs.
    """

    name: str
    config: PipelineConfig
    trajectory: Trajectory
    metrics: dict[str, object] | None
    fuser_info: tuple[dict[str, float], ...] = ()


def compare(
    log: RadarLog,
    methods: Mapping[str, PipelineConfig],
    *,
    progress: bool = True,
    step: int = 1,
    max_scans: int | None = None,
) -> list[MethodResult]:
    """Run every method on ``log`` and score it against the log's ground truth.

    Estimators are shared between methods when their name and options agree, except
    one whose estimates depend on the fused output (``uses_fused_feedback``, e.g.
    ``correlative`` with ``deskew.fused_prior``): each method gets its own instance,
    which hears that method's fused poses, so every row equals a plain pipeline run.
    """
    stores: dict[tuple[str, str], dict] = {}
    instances: dict[tuple[str, str], _Recorded] = {}
    gt = ground_truth_trajectory(log)
    results = []
    for label, cfg in methods.items():
        ests = {}
        for n in cfg.estimators:
            opts = dict(cfg.estimator_options.get(n, {}))
            key = (n, repr(sorted(opts.items())))
            if key not in instances:
                est = create_estimator(n, **opts)
                if getattr(est, "uses_fused_feedback", False):
                    ests[n] = est  # not shared: its estimates follow this method's fuser
                    continue
                stores[key] = {}
                instances[key] = _Recorded(est, stores[key])
            ests[n] = instances[key]
        fuser = _FuserLog(create_fuser(cfg.fuser, **dict(cfg.fuser_options)))
        pipe = Pipeline(
            estimators=ests,
            fuser=fuser,
            prior=cfg.prior,
            name=label,
        )
        traj = pipe.run(log, progress=progress, max_scans=max_scans)
        metrics = evaluate(gt, traj, step=step) if gt is not None else None
        results.append(MethodResult(label, cfg, traj, metrics, tuple(fuser.info)))
    return results


def format_table(results: list[MethodResult]) -> str:
    """A fixed-width table like the paper's Table II (one row per method)."""
    w = max([30, *(len(r.name) for r in results)])
    head = (
        f"{'method':{w}s} {'trans. err %':>12s} {'rot. err deg/km':>16s} "
        f"{'catastrophic':>12s} {'frames':>7s}"
    )
    lines = [head, "-" * len(head)]

    def num(v: object, fmt: str) -> str:
        return (
            "n/a"
            if v is None or (isinstance(v, float) and not math.isfinite(v))
            else format(v, fmt)
        )

    for r in results:
        m = r.metrics or {}
        lines.append(
            f"{r.name:{w}s} {num(m.get('translation_error_pct'), '.2f'):>12s} "
            f"{num(m.get('rotation_error_deg_per_km'), '.2f'):>16s} "
            f"{num(m.get('catastrophic_frames'), 'd'):>12s} {num(m.get('frames'), 'd'):>7s}"
        )
    return "\n".join(lines)
