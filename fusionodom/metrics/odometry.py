"""One call to score an odometry estimate: KITTI errors, RPE, drift, catastrophic frames."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.errors import CheckedSettings, ConfigError, setting
from fusionodom.geometry import integrate, relative_poses
from fusionodom.metrics.frame_errors import (
    CATASTROPHIC_TX_M,
    FrameErrors,
    end_point_drift,
    frame_errors,
)
from fusionodom.metrics.kitti import (
    DEFAULT_SEGMENT_LENGTHS_M,
    NORMALISATIONS,
    SegmentErrors,
    check_pose_pair,
    path_distances,
    segment_errors,
)

__all__ = [
    "MetricsConfig",
    "OdometryMetrics",
    "METRICS_JSON_KEYS",
    "evaluate_trajectory",
    "evaluate_relative",
]

#: The keys of :meth:`OdometryMetrics.to_dict` (and of ``metrics.json``), in order.
METRICS_JSON_KEYS = (
    "translation_error_pct",
    "rotation_error_deg_per_km",
    "catastrophic_frames",
    "frames",
)


@dataclass(frozen=True, kw_only=True)
class MetricsConfig(CheckedSettings):
    """How trajectories are scored.

    Attributes:
        segment_lengths_m: KITTI segment lengths (m); default 100, 200, …, 800.
        step: a KITTI segment starts every ``step`` frames (devkit 10, pyboreas radar 4,
            Masking-by-Moving 1; default 1).
        normalisation: ``"nominal"`` divides a segment's error by its nominal length
            (devkit); ``"path"`` by its ground-truth path length.
        catastrophic_tx_m: a frame is catastrophic when ``|t_x,est − t_x,gt|`` exceeds
            this (m).

    """

    segment_lengths_m: tuple[float, ...] = DEFAULT_SEGMENT_LENGTHS_M
    step: int = setting(1, above=0, integer=True, note="frames")
    normalisation: str = setting("nominal", choices=NORMALISATIONS)
    catastrophic_tx_m: float = setting(CATASTROPHIC_TX_M, above=0)

    def __post_init__(self) -> None:
        super().__post_init__()
        lengths = tuple(float(x) for x in self.segment_lengths_m)
        if not lengths or not all(x > 0 for x in lengths):
            raise ConfigError(
                f"segment_lengths_m must be positive metres, got {self.segment_lengths_m!r}"
            )
        object.__setattr__(self, "segment_lengths_m", lengths)


@dataclass(frozen=True, kw_only=True)
class OdometryMetrics:
    """The scores of one estimated trajectory against its ground truth.

    Attributes:
        translation_error_pct: KITTI translational error, mean over all segments (%).
        rotation_error_deg_per_km: KITTI rotational error, mean over all segments (°/km).
        catastrophic_frames: frames with ``|t_x error| > catastrophic_tx_m``.
        frames: relative poses (scan pairs) compared.
        segments: KITTI segments averaged (1 for the whole-trajectory fallback).
        segment_lengths_m: the distinct segment lengths that contributed (m).
        path_length_m: ground-truth distance travelled (m).
        end_point_drift_m: translation of the end-point error (m).
        end_point_drift_pct: the same per distance travelled (%).
        end_point_yaw_drift_deg: heading of the end-point error (°).
        rpe_translation_rmse_m: RMS per-frame translation error (m).
        rpe_rotation_rmse_deg: RMS per-frame rotation error (°).
        step: a KITTI segment started every ``step`` frames (1: the Oxford group's and
            the paper's evaluation; the KITTI devkit uses 10, pyboreas 4). Published
            numbers are comparable only at the same step.
        whole_trajectory: ``True`` when the KITTI numbers are the extension for short
            logs (one segment over the whole path, normalised by its length), not the
            standard segments.
        note: empty, or why the KITTI numbers are a fallback (short trajectory) or NaN.

    """

    translation_error_pct: float
    rotation_error_deg_per_km: float
    catastrophic_frames: int
    frames: int
    segments: int
    segment_lengths_m: tuple[float, ...]
    path_length_m: float
    end_point_drift_m: float
    end_point_drift_pct: float
    end_point_yaw_drift_deg: float
    rpe_translation_rmse_m: float
    rpe_rotation_rmse_deg: float
    step: int = 1
    whole_trajectory: bool = False
    note: str = ""

    def to_dict(self) -> dict[str, float | int | None]:
        """The ``metrics.json`` record: exactly :data:`METRICS_JSON_KEYS`; NaN → ``None``."""
        return {k: _json_number(getattr(self, k)) for k in METRICS_JSON_KEYS}

    def details(self) -> dict[str, object]:
        """Every field (NaN → ``None``), for reports and tables."""
        out: dict[str, object] = {}
        for k, v in asdict(self).items():
            if isinstance(v, tuple):
                v = list(v)
            elif not isinstance(v, (str, bool)):
                v = _json_number(v)
            out[k] = v
        return out


def _json_number(v: float | int) -> float | int | None:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def evaluate_trajectory(
    gt_poses: ArrayLike, est_poses: ArrayLike, config: MetricsConfig | None = None
) -> OdometryMetrics:
    """Score ``(N, 3)`` absolute poses ``(x, y, yaw)`` against ground truth of the same frames.

    Each trajectory may be in its own world frame: every score compares poses relative
    to an earlier pose of the same trajectory.

    Raises:
        ConfigError: shapes differ, values are not finite, or the config is invalid.

    """
    gt, est = check_pose_pair(gt_poses, est_poses)
    cfg = config or MetricsConfig()
    rel_gt = relative_poses(gt) if gt.shape[0] else np.zeros((0, 3))
    rel_est = relative_poses(est) if est.shape[0] else np.zeros((0, 3))
    return _evaluate(gt, est, frame_errors(rel_gt, rel_est), cfg)


def evaluate_relative(
    gt_relative: ArrayLike, est_relative: ArrayLike, config: MetricsConfig | None = None
) -> OdometryMetrics:
    """Score ``(N, 3)`` relative poses (scan k in scan k−1's frame, e.g. odometry CSV rows).

    The relative poses are chained into trajectories starting at the identity.

    Raises:
        ConfigError: shapes differ, values are not finite, or the config is invalid.

    """
    gt_rel, est_rel = check_pose_pair(gt_relative, est_relative, "relative poses")
    cfg = config or MetricsConfig()
    return _evaluate(integrate(gt_rel), integrate(est_rel), frame_errors(gt_rel, est_rel), cfg)


def _evaluate(
    gt: NDArray[np.float64], est: NDArray[np.float64], fe: FrameErrors, cfg: MetricsConfig
) -> OdometryMetrics:
    seg: SegmentErrors = segment_errors(
        gt, est, lengths_m=cfg.segment_lengths_m, step=cfg.step, normalisation=cfg.normalisation
    )
    drift = end_point_drift(gt, est)
    path = float(path_distances(gt)[-1]) if gt.shape[0] else 0.0
    lengths = tuple(float(x) for x in np.unique(seg.nominal_length_m))
    if seg.whole_trajectory:
        note = (
            f"ground-truth path ({path:.1f} m) is shorter than the shortest segment "
            f"({min(cfg.segment_lengths_m):g} m): KITTI errors are from one segment spanning "
            "the whole trajectory, normalised by its path length"
        )
    elif seg.count == 0:
        note = "no KITTI segment: the ground truth has fewer than 2 poses or does not move"
    else:
        note = ""
    return OdometryMetrics(
        translation_error_pct=seg.translation_error_pct,
        rotation_error_deg_per_km=seg.rotation_error_deg_per_km,
        catastrophic_frames=int(np.count_nonzero(fe.catastrophic(cfg.catastrophic_tx_m))),
        frames=fe.frames,
        segments=seg.count,
        segment_lengths_m=lengths,
        path_length_m=path,
        end_point_drift_m=drift.translation_m,
        end_point_drift_pct=drift.translation_pct,
        end_point_yaw_drift_deg=float(np.degrees(drift.yaw_rad)),
        rpe_translation_rmse_m=fe.translation_rmse_m(),
        rpe_rotation_rmse_deg=float(np.degrees(fe.rotation_rmse_rad())),
        step=cfg.step,
        whole_trajectory=seg.whole_trajectory,
        note=note,
    )
