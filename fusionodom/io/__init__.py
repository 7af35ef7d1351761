"""Navtech radar logs in and out (Oxford Radar RobotCar / Boreas / RDD layout).

Also: dataset presets, ground truth (Oxford and Boreas), trajectory export (TUM, KITTI).
"""

from fusionodom.io.boreas_poses import read_boreas_radar_poses
from fusionodom.io.config import CHIRP_CONVENTIONS, RadarConfig
from fusionodom.io.datasets import PRESETS, DatasetPreset, resolve_radar_config
from fusionodom.io.ground_truth import (
    OdometryTable,
    VelocityTable,
    read_odometry_csv,
    read_velocity_csv,
    write_odometry_csv,
    write_velocity_csv,
)
from fusionodom.io.log import RadarLog, is_log_dir, scan_from_rows
from fusionodom.io.polar_png import (
    PolarRows,
    decode_polar_png,
    encode_polar_png,
    read_polar_png,
    write_polar_png,
)
from fusionodom.io.trajectory_formats import write_kitti, write_tum
from fusionodom.io.writer import LogWriter, rows_of_scan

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
