"""Navtech radar logs in and out (Oxford Radar RobotCar / Boreas / RDD layout).

Also: dataset presets, ground truth (Oxford and Boreas), trajectory export (TUM, KITTI).
Names are loaded on first access (PEP 562), so importing the package stays cheap;
OpenCV is imported with the PNG codec.
"""

from fusionodom.registry import lazy_exports

_LAZY = {
    ".boreas_poses": ("read_boreas_radar_poses",),
    ".config": ("CHIRP_CONVENTIONS", "RadarConfig"),
    ".datasets": ("PRESETS", "DatasetPreset", "resolve_radar_config"),
    ".ground_truth": (
        "OdometryTable",
        "VelocityTable",
        "read_odometry_csv",
        "read_velocity_csv",
        "write_odometry_csv",
        "write_velocity_csv",
    ),
    ".log": ("RadarLog", "is_log_dir", "scan_from_rows"),
    ".polar_png": (
        "PolarRows",
        "decode_polar_png",
        "encode_polar_png",
        "read_polar_png",
        "write_polar_png",
    ),
    ".trajectory_formats": ("write_kitti", "write_tum"),
    ".writer": ("LogWriter", "rows_of_scan"),
}
__getattr__, __dir__, __all__ = lazy_exports(__name__, _LAZY)
