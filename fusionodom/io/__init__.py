"""Navtech radar logs in and out (Oxford Radar RobotCar / Boreas / RDD layout).

Also: dataset presets, ground truth (Oxford and Boreas), trajectory export (TUM, KITTI).
Names are loaded on first access (PEP 562), so importing the package stays cheap;
OpenCV is imported with the PNG codec.
"""

from fusionodom.registry import lazy_attributes

_LAZY = {
    "read_boreas_radar_poses": ".boreas_poses",
    "CHIRP_CONVENTIONS": ".config",
    "RadarConfig": ".config",
    "PRESETS": ".datasets",
    "DatasetPreset": ".datasets",
    "resolve_radar_config": ".datasets",
    "OdometryTable": ".ground_truth",
    "VelocityTable": ".ground_truth",
    "read_odometry_csv": ".ground_truth",
    "read_velocity_csv": ".ground_truth",
    "write_odometry_csv": ".ground_truth",
    "write_velocity_csv": ".ground_truth",
    "RadarLog": ".log",
    "is_log_dir": ".log",
    "scan_from_rows": ".log",
    "PolarRows": ".polar_png",
    "decode_polar_png": ".polar_png",
    "encode_polar_png": ".polar_png",
    "read_polar_png": ".polar_png",
    "write_polar_png": ".polar_png",
    "write_kitti": ".trajectory_formats",
    "write_tum": ".trajectory_formats",
    "LogWriter": ".writer",
    "rows_of_scan": ".writer",
}
__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)

__all__ = [
    "CHIRP_CONVENTIONS",
    "PRESETS",
    "DatasetPreset",
    "LogWriter",
    "OdometryTable",
    "PolarRows",
    "RadarConfig",
    "RadarLog",
    "VelocityTable",
    "decode_polar_png",
    "encode_polar_png",
    "is_log_dir",
    "read_boreas_radar_poses",
    "read_odometry_csv",
    "read_polar_png",
    "read_velocity_csv",
    "resolve_radar_config",
    "rows_of_scan",
    "scan_from_rows",
    "write_kitti",
    "write_odometry_csv",
    "write_polar_png",
    "write_tum",
    "write_velocity_csv",
]
