"""Odometry metrics: KITTI segment errors (2-D), per-frame RPE, drift, catastrophic frames.

Typical use::

    from fusionodom.metrics import evaluate_relative
    m = evaluate_relative(gt_relative, est_relative)   # (N, 3) rows (t_x, t_y, θ)
    json.dump(m.to_dict(), f)   # translation_error_pct, rotation_error_deg_per_km, ...

Names are loaded on first access (PEP 562, :func:`fusionodom.registry.lazy_exports`), so
each is written once, in the table below.
"""

from fusionodom.registry import lazy_exports

_LAZY = {
    ".calibration": ("AxisCalibration", "axis_calibration", "calibration"),
    ".frame_errors": (
        "CATASTROPHIC_TX_M",
        "EndPointDrift",
        "FrameErrors",
        "end_point_drift",
        "frame_errors",
    ),
    ".kitti": (
        "DEFAULT_SEGMENT_LENGTHS_M",
        "NORMALISATIONS",
        "SegmentErrors",
        "path_distances",
        "segment_errors",
    ),
    ".odometry": (
        "METRICS_JSON_KEYS",
        "MetricsConfig",
        "OdometryMetrics",
        "evaluate_relative",
        "evaluate_trajectory",
    ),
}
__getattr__, __dir__, __all__ = lazy_exports(__name__, _LAZY)
