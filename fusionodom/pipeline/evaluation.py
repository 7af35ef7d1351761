"""Scoring a trajectory against ground truth on the scan pairs both have."""

from __future__ import annotations

import numpy as np

from fusionodom.errors import ConfigError
from fusionodom.metrics import MetricsConfig, evaluate_relative
from fusionodom.pipeline.trajectory import Trajectory, align_relative

__all__ = ["evaluate"]


def evaluate(
    ground_truth: Trajectory,
    estimate: Trajectory,
    *,
    step: int = 1,
    catastrophic_m: float = 1.0,
) -> dict[str, object]:
    """KITTI metrics (and more) of ``estimate`` against ``ground_truth``.

    Relative poses are matched by their scan timestamps. When the matched pairs are
    not one unbroken chain (partial ground truth), the longest unbroken run is scored
    and ``note`` says so: chaining across a gap would invent motion.

    Returns:
        :meth:`fusionodom.metrics.OdometryMetrics.details`: the ``metrics.json`` keys
        (``translation_error_pct``, ``rotation_error_deg_per_km``,
        ``catastrophic_frames``, ``frames``) first, then drift, RPE and a ``note``, then
        ``matched_frames`` (pairs both have), ``ground_truth_frames`` and
        ``scored_frames`` (the longest unbroken run of matched pairs).
    """
    ts_est = estimate.timestamps
    keys, ref, oth = align_relative(ground_truth, estimate)
    if keys.size == 0:
        raise ConfigError(
            f"no scan pair of {estimate.name!r} has ground truth (timestamps do not match); "
            "check that both files come from the same log"
        )
    # Break the matched pairs into unbroken runs of consecutive estimate scans.
    pos = np.searchsorted(ts_est, keys)
    breaks = np.flatnonzero(np.diff(pos) != 1) + 1
    runs = np.split(np.arange(keys.size), breaks)
    best = max(runs, key=len)
    cfg = MetricsConfig(step=step, catastrophic_tx_m=catastrophic_m)
    out = evaluate_relative(ref[best], oth[best], cfg).details()
    # How much of the ground truth the estimate covered (a partial estimate is scored,
    # never silently taken for the whole).
    out["matched_frames"] = int(keys.size)
    out["ground_truth_frames"] = int(np.sum(np.all(np.isfinite(ground_truth.relative), axis=1)))
    out["scored_frames"] = int(best.size)
    if len(runs) > 1:
        extra = (
            f"ground truth covers {keys.size} pairs in {len(runs)} unbroken runs; "
            f"scored the longest ({best.size} pairs)"
        )
        out["note"] = f"{out['note']}; {extra}" if out.get("note") else extra
    return out
