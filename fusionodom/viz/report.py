"""Everything ``fusionodom run`` leaves in its output directory."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fusionodom.io import RadarLog
from fusionodom.pipeline import PipelineConfig, Trajectory, ground_truth_trajectory
from fusionodom.pipeline.evaluation import evaluate
from fusionodom.pipeline.steps import StepRecorder
from fusionodom.viz.plots import plot_forward_signal, plot_trajectories

__all__ = ["OUTPUT_FILES", "RunReport", "write_report"]

#: Files a run writes (a second run into the same directory needs --force).
OUTPUT_FILES = (
    "odometry.csv",
    "steps.csv",
    "metrics.json",
    "run.json",
    "trajectory.png",
    "forward_signal.png",
)


@dataclass(frozen=True)
class RunReport:
    """What :func:`write_report` wrote.

    Attributes:
        metrics: the metrics written to metrics.json, or ``None`` without ground truth.
        files: paths written.
    """

    metrics: dict[str, float] | None
    files: tuple[Path, ...] = field(default_factory=tuple)


def write_report(
    out: str | Path,
    trajectory: Trajectory,
    log: RadarLog,
    *,
    config: PipelineConfig | None = None,
    wall_s: float | None = None,
    step: int = 1,
    plots: bool = True,
    health: Mapping[str, object] | None = None,
    steps: StepRecorder | None = None,
) -> RunReport:
    """Write odometry.csv, steps.csv, run.json, metrics.json (with ground truth), plots.

    ``health`` (:meth:`fusionodom.pipeline.health.RunHealth.to_dict`) goes into
    run.json, and its ``degraded`` flag and reasons into metrics.json, so a degraded
    run's numbers never travel without the warning.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = [trajectory.to_csv(out / "odometry.csv")]
    if steps is not None:
        files.append(steps.write(out / "steps.csv"))
    metrics = None
    gt = ground_truth_trajectory(log)
    if gt is not None and len(trajectory) >= 2:  # one scan has no pair to score
        metrics = evaluate(gt, trajectory, step=step)
        if health is not None:
            metrics["degraded"] = health["degraded"]
            metrics["degraded_reasons"] = health["reasons"]
        if steps is not None:
            metrics["calibration"] = steps.calibration(gt)
        (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
        files.append(out / "metrics.json")
    run = {
        "log": str(log.path),
        "scans": len(trajectory),
        "skipped": [{"index": i, "reason": r} for i, r in trajectory.skipped],
        "coasted_steps": int(np.sum(trajectory.coasted)) if trajectory.coasted is not None else 0,
        "wall_s": wall_s,
        "config": config.to_dict() if config is not None else None,
    }
    if health is not None:
        run["degraded"] = health["degraded"]
        run["health"] = dict(health)
    (out / "run.json").write_text(json.dumps(run, indent=2) + "\n")
    files.append(out / "run.json")
    if plots:
        files.append(plot_trajectories(out / "trajectory.png", [trajectory], gt))
        signals = {f"{k} t_x": v[:, 0] for k, v in trajectory.estimates.items()}
        signals[f"{trajectory.name} (output) t_x"] = trajectory.relative[:, 0]
        files.append(
            plot_forward_signal(
                out / "forward_signal.png",
                trajectory.times_s[1:],
                signals,
                None if gt is None else _aligned_gt_tx(gt, trajectory),
                weights=None if steps is None else _weights(steps, trajectory),
            )
        )
    return RunReport(metrics=metrics, files=tuple(files))


def _weights(steps: StepRecorder, est: Trajectory) -> dict[str, np.ndarray] | None:
    """The fuser's t_x weight per estimator on the trajectory's frames (softmax only)."""
    by_ts = {int(r["source_radar_timestamp"]): r for r in steps.rows}
    out = {}
    for n in steps.estimators:
        key = f"fuser_w_{n}"
        w = np.array([by_ts.get(int(t), {}).get(key, np.nan) for t in est.timestamps[1:]])
        if np.isfinite(w).any():
            out[n] = w
    return out or None


def _aligned_gt_tx(gt: Trajectory, est: Trajectory) -> np.ndarray:
    lookup = {int(b): gt.relative[i, 0] for i, b in enumerate(gt.timestamps[1:])}
    return np.array([lookup.get(int(t), np.nan) for t in est.timestamps[1:]])
