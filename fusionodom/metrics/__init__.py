"""Odometry metrics: KITTI segment errors (2-D), per-frame RPE, drift, catastrophic frames.

Typical use::

    from fusionodom.metrics import evaluate_relative
    m = evaluate_relative(gt_relative, est_relative)   # (N, 3) rows (t_x, t_y, θ)
    json.dump(m.to_dict(), f)   # translation_error_pct, rotation_error_deg_per_km, ...
"""

from fusionodom.metrics.calibration import AxisCalibration, axis_calibration, calibration
from fusionodom.metrics.frame_errors import (
    CATASTROPHIC_TX_M,
    EndPointDrift,
    FrameErrors,
    end_point_drift,
    frame_errors,
)
from fusionodom.metrics.kitti import (
    DEFAULT_SEGMENT_LENGTHS_M,
    NORMALISATIONS,
    SegmentErrors,
    path_distances,
    segment_errors,
)
from fusionodom.metrics.odometry import (
    METRICS_JSON_KEYS,
    MetricsConfig,
    OdometryMetrics,
    evaluate_relative,
    evaluate_trajectory,
)

__all__ = [
    "AxisCalibration",
    "axis_calibration",
    "calibration",
    "CATASTROPHIC_TX_M",
    "DEFAULT_SEGMENT_LENGTHS_M",
    "METRICS_JSON_KEYS",
    "NORMALISATIONS",
    "EndPointDrift",
    "FrameErrors",
    "MetricsConfig",
    "OdometryMetrics",
    "SegmentErrors",
    "end_point_drift",
    "evaluate_relative",
    "evaluate_trajectory",
    "frame_errors",
    "path_distances",
    "segment_errors",
]
