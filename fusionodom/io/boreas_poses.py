"""Boreas ground truth: ``applanix/radar_poses.csv`` → relative poses in our convention.

Boreas (its DATA_REFERENCE.md) gives one row per radar scan: ``GPSTime`` (UTC µs,
equal to the scan's file name), the sensor position ``(easting, northing, altitude)``
in a fixed East-North-Up frame, velocities, and ``(roll, pitch, heading)`` with the
sensor's rotation ``C = roll(r) · pitch(p) · yaw(heading)`` built from the elementary
*frame* rotations (UTIAS/Barfoot convention, e.g. ``yaw(y) = [[cos y, sin y, 0],
[−sin y, cos y, 0], [0, 0, 1]]``), so ``C`` maps ENU coordinates into sensor
coordinates. Boreas sensor frames are x forward, y left, z up.

The relative pose of scan k in scan k−1's frame is, in that frame,
``R = C_{k−1} C_kᵀ`` and ``t = C_{k−1} (r_k − r_{k−1})``. This project's frame is x
forward, y right, z down (``docs/conventions.md``), i.e. ``D = diag(1, −1, −1)`` applied
on both sides: ``t' = D t``, ``R' = D R D``; the planar ``(x, y, yaw)`` is read from
``t'`` and ``R'``. A left turn has a positive Boreas heading change and a negative yaw
here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from fusionodom.errors import LogFormatError
from fusionodom.io.ground_truth import OdometryTable, _parse_float, _parse_int, _read_rows

__all__ = ["BOREAS_POSES_FILE", "BOREAS_POSE_COLUMNS", "read_boreas_radar_poses", "frame_rotation"]

BOREAS_POSES_FILE = "applanix/radar_poses.csv"
BOREAS_POSE_COLUMNS = (
    "GPSTime",
    "easting",
    "northing",
    "altitude",
    "vel_east",
    "vel_north",
    "vel_up",
    "roll",
    "pitch",
    "heading",
    "angvel_z",
    "angvel_y",
    "angvel_x",
)
_REQUIRED = ("GPSTime", "easting", "northing", "altitude", "roll", "pitch", "heading")
_FLIP = np.diag([1.0, -1.0, -1.0])  # Boreas (x fwd, y left, z up) <-> ours (x fwd, y right, z down)


def frame_rotation(roll: float, pitch: float, heading: float) -> NDArray[np.float64]:
    """``C = roll(r) · pitch(p) · yaw(h)``: ENU coordinates → Boreas sensor coordinates."""
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(heading), np.sin(heading)
    c1 = np.array([[1.0, 0.0, 0.0], [0.0, cr, sr], [0.0, -sr, cr]])
    c2 = np.array([[cp, 0.0, -sp], [0.0, 1.0, 0.0], [sp, 0.0, cp]])
    c3 = np.array([[cy, sy, 0.0], [-sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return c1 @ c2 @ c3


def read_boreas_radar_poses(path: str | Path, *, skip_bad: bool = False) -> OdometryTable:
    """Relative poses of consecutive scans from a Boreas ``radar_poses.csv``.

    Args:
        path: the CSV file.
        skip_bad: skip (and count) malformed rows instead of raising.

    Returns:
        An :class:`OdometryTable` whose rows join consecutive ``GPSTime`` values (the
        scan file names): the pose of each later scan in the earlier one's frame, in
        this project's convention.

    Raises:
        LogFormatError: a malformed row (file and line named) unless ``skip_bad``, or
            two rows for the same scan.
    """
    p = Path(path)
    bad: list[tuple[int, str]] | None = [] if skip_bad else None
    header, rows = _read_rows(p, _REQUIRED, bad)
    idx = {h: i for i, h in enumerate(header)}
    ts: list[int] = []
    rot: list[NDArray[np.float64]] = []
    pos: list[NDArray[np.float64]] = []
    lines: dict[int, int] = {}
    for line, r in rows:
        try:
            t = _parse_int(r[idx["GPSTime"]], p, line, "GPSTime")
            e, n, a, roll, pitch, head = (
                _parse_float(r[idx[c]], p, line, c)
                for c in ("easting", "northing", "altitude", "roll", "pitch", "heading")
            )
            if t in lines:
                raise LogFormatError(
                    f"{p}:{line}: GPSTime {t} repeats line {lines[t]}; one pose per scan"
                )
        except LogFormatError as exc:
            if bad is None:
                raise
            bad.append((line, str(exc)))
            continue
        lines[t] = line
        ts.append(t)
        rot.append(frame_rotation(roll, pitch, head))
        pos.append(np.array([e, n, a]))
    order = np.argsort(ts, kind="stable")
    t_arr = np.asarray(ts, dtype=np.int64)[order]
    rel = np.zeros((max(t_arr.size - 1, 0), 3))
    for k in range(1, t_arr.size):
        c0, c1 = rot[order[k - 1]], rot[order[k]]
        dt_enu = pos[order[k]] - pos[order[k - 1]]
        t_ours = _FLIP @ (c0 @ dt_enu)
        r_ours = _FLIP @ (c0 @ c1.T) @ _FLIP
        rel[k - 1] = (t_ours[0], t_ours[1], np.arctan2(r_ours[1, 0], r_ours[0, 0]))
    return OdometryTable(
        source=t_arr[1:],
        destination=t_arr[:-1],
        poses=rel,
        path=str(p),
        join_columns=("GPSTime", "GPSTime"),
        columns=tuple(header),
        skipped_rows=tuple(sorted(bad or ())),
    )
