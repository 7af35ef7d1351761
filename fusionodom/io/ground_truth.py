"""Oxford-format odometry CSVs (``gt/radar_odometry.csv``) and velocity CSVs.

Columns: ``source_timestamp,destination_timestamp,x,y,z,roll,pitch,yaw,
source_radar_timestamp,destination_radar_timestamp``. Each row is the pose of the
*source* (later) scan in the *destination* (earlier) scan's frame: x forward, y
right, yaw clockwise seen from above. In real Oxford files the scan file names are
the ``*_radar_timestamp`` columns, not the first two, so joins use those when present.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from fusionodom.errors import LogFormatError

__all__ = [
    "ODOMETRY_COLUMNS",
    "VELOCITY_COLUMNS",
    "OdometryTable",
    "read_odometry_csv",
    "write_odometry_csv",
    "VelocityTable",
    "read_velocity_csv",
    "write_velocity_csv",
]

ODOMETRY_COLUMNS = (
    "source_timestamp",
    "destination_timestamp",
    "x",
    "y",
    "z",
    "roll",
    "pitch",
    "yaw",
    "source_radar_timestamp",
    "destination_radar_timestamp",
)
_REQUIRED = ("source_timestamp", "destination_timestamp", "x", "y", "yaw")

VELOCITY_COLUMNS = ("timestamp", "vx", "vy", "yaw_rate")


@dataclass(frozen=True, eq=False)
class OdometryTable:
    """Relative poses keyed by the scans they join.

    Attributes:
        source: ``(N,)`` int64 timestamps of the later scans (µs), as used for joining.
        destination: ``(N,)`` int64 timestamps of the earlier scans (µs).
        poses: ``(N, 3)`` float64 ``(x, y, yaw)`` of source in destination (m, rad).
        path: the file it came from.

    """

    source: NDArray[np.int64]
    destination: NDArray[np.int64]
    poses: NDArray[np.float64]
    path: str | None = None

    def __len__(self) -> int:
        return int(self.source.size)

    def lookup(self) -> dict[tuple[int, int], NDArray[np.float64]]:
        """``{(destination, source): pose}`` for joining with a log's scans."""
        return {
            (int(d), int(s)): self.poses[i]
            for i, (d, s) in enumerate(zip(self.destination, self.source, strict=True))
        }


def _parse_int(value: str, path: Path, line: int, col: str) -> int:
    try:
        return int(value)
    except ValueError:
        pass
    try:
        f = float(value)
    except ValueError:
        raise LogFormatError(f"{path}:{line}: column {col} is not a number: {value!r}") from None
    if not math.isfinite(f) or f != int(f):
        raise LogFormatError(f"{path}:{line}: column {col} is not an integer: {value!r}")
    return int(f)


def _parse_float(value: str, path: Path, line: int, col: str) -> float:
    try:
        f = float(value)
    except ValueError:
        raise LogFormatError(f"{path}:{line}: column {col} is not a number: {value!r}") from None
    if not math.isfinite(f):
        raise LogFormatError(f"{path}:{line}: column {col} is not finite: {value!r}")
    return f


def _read_rows(path: Path, required: tuple[str, ...]) -> tuple[list[str], list[list[str]]]:
    try:
        with path.open(newline="") as fh:
            reader = csv.reader(fh)
            header = [h.strip() for h in next(reader, [])]
            rows = [r for r in reader if r and any(c.strip() for c in r)]
    except OSError as exc:
        raise LogFormatError(f"{path}: cannot read ({exc.strerror})") from exc
    except (UnicodeDecodeError, csv.Error) as exc:
        raise LogFormatError(f"{path}: not a CSV text file ({exc})") from exc
    missing = [c for c in required if c not in header]
    if missing:
        raise LogFormatError(
            f"{path}: missing columns {missing}; expected a header with {', '.join(required)}"
        )
    for i, r in enumerate(rows):
        if len(r) != len(header):
            raise LogFormatError(f"{path}:{i + 2}: {len(r)} fields, the header has {len(header)}")
    return header, rows


def read_odometry_csv(path: str | Path) -> OdometryTable:
    """Read an Oxford-format odometry CSV.

    Joins on ``source_radar_timestamp``/``destination_radar_timestamp`` when present
    (real Oxford files), else on the first two columns.
    """
    p = Path(path)
    header, rows = _read_rows(p, _REQUIRED)
    idx = {h: i for i, h in enumerate(header)}
    use_radar = "source_radar_timestamp" in idx and "destination_radar_timestamp" in idx
    scol = "source_radar_timestamp" if use_radar else "source_timestamp"
    dcol = "destination_radar_timestamp" if use_radar else "destination_timestamp"
    n = len(rows)
    src = np.empty(n, dtype=np.int64)
    dst = np.empty(n, dtype=np.int64)
    poses = np.empty((n, 3))
    for i, r in enumerate(rows):
        line = i + 2
        src[i] = _parse_int(r[idx[scol]], p, line, scol)
        dst[i] = _parse_int(r[idx[dcol]], p, line, dcol)
        poses[i] = [_parse_float(r[idx[c]], p, line, c) for c in ("x", "y", "yaw")]
    return OdometryTable(source=src, destination=dst, poses=poses, path=str(p))


def write_odometry_csv(
    path: str | Path,
    destination: NDArray[np.int64],
    source: NDArray[np.int64],
    poses: NDArray[np.float64],
) -> Path:
    """Write relative poses (source in destination) in Oxford's columns.

    The radar timestamp columns repeat the scan timestamps, so the file joins the same
    way whichever pair of columns a reader uses.
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    with p.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(ODOMETRY_COLUMNS)
        for d, s, (x, y, yaw) in zip(destination, source, poses, strict=True):
            w.writerow(
                [
                    int(s),
                    int(d),
                    repr(float(x)),
                    repr(float(y)),
                    0.0,
                    0.0,
                    0.0,
                    repr(float(yaw)),
                    int(s),
                    int(d),
                ]
            )
    return p


@dataclass(frozen=True, eq=False)
class VelocityTable:
    """Ego body velocity per scan (``gt/velocity.csv``).

    Attributes:
        timestamps: ``(N,)`` int64 scan timestamps (µs).
        velocity: ``(N, 3)`` ``(v_x, v_y, yaw_rate)`` in the body frame (m/s, m/s, rad/s),
            at the middle of the scan's own sweep (the simulator writes the instantaneous
            velocity at that instant).

    """

    timestamps: NDArray[np.int64]
    velocity: NDArray[np.float64]
    path: str | None = None

    def lookup(self) -> dict[int, NDArray[np.float64]]:
        """``{timestamp: (v_x, v_y, yaw_rate)}``."""
        return {int(t): self.velocity[i] for i, t in enumerate(self.timestamps)}


def read_velocity_csv(path: str | Path) -> VelocityTable:
    """Read a ``timestamp,vx,vy,yaw_rate`` CSV."""
    p = Path(path)
    header, rows = _read_rows(p, VELOCITY_COLUMNS)
    idx = {h: i for i, h in enumerate(header)}
    ts = np.array(
        [_parse_int(r[idx["timestamp"]], p, i + 2, "timestamp") for i, r in enumerate(rows)],
        dtype=np.int64,
    )
    vel = np.array(
        [
            [_parse_float(r[idx[c]], p, i + 2, c) for c in VELOCITY_COLUMNS[1:]]
            for i, r in enumerate(rows)
        ]
    ).reshape(-1, 3)
    return VelocityTable(timestamps=ts, velocity=vel, path=str(p))


def write_velocity_csv(
    path: str | Path, timestamps: NDArray[np.int64], velocity: NDArray[np.float64]
) -> Path:
    """Write a ``timestamp,vx,vy,yaw_rate`` CSV."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(VELOCITY_COLUMNS)
        for t, v in zip(timestamps, np.asarray(velocity).reshape(-1, 3), strict=True):
            w.writerow([int(t)] + [repr(float(x)) for x in v])
    return p
