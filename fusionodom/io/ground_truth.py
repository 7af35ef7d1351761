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
        join_columns: the ``(destination, source)`` columns the timestamps came from.
        columns: the file's header.
        skipped_rows: ``(line, reason)`` of rows skipped with ``skip_bad``.

    """

    source: NDArray[np.int64]
    destination: NDArray[np.int64]
    poses: NDArray[np.float64]
    path: str | None = None
    join_columns: tuple[str, str] = ("destination_timestamp", "source_timestamp")
    columns: tuple[str, ...] = ()
    skipped_rows: tuple[tuple[int, str], ...] = ()

    def __len__(self) -> int:
        return int(self.source.size)

    def lookup(self) -> dict[tuple[int, int], NDArray[np.float64]]:
        """``{(destination, source): pose}`` for joining with a log's scans."""
        return {
            (int(d), int(s)): self.poses[i]
            for i, (d, s) in enumerate(zip(self.destination, self.source, strict=True))
        }


#: Timestamps are int64 microseconds (docs/conventions.md).
INT64_RANGE = (-(2**63), 2**63 - 1)


def _parse_int(value: str, path: Path, line: int, col: str) -> int:
    try:
        v = int(value)
    except ValueError:
        f = _parse_float(value, path, line, col)  # "1.6e15" is an integer too
        if f != int(f):
            raise LogFormatError(
                f"{path}:{line}: column {col} is not an integer: {value!r}"
            ) from None
        v = int(f)
    if not INT64_RANGE[0] <= v <= INT64_RANGE[1]:
        raise LogFormatError(
            f"{path}:{line}: column {col} = {value!r} does not fit a 64-bit timestamp (µs)"
        )
    return v


def _parse_float(value: str, path: Path, line: int, col: str) -> float:
    try:
        f = float(value)
    except ValueError:
        raise LogFormatError(f"{path}:{line}: column {col} is not a number: {value!r}") from None
    if not math.isfinite(f):
        raise LogFormatError(f"{path}:{line}: column {col} is not finite: {value!r}")
    return f


def _read_rows(
    path: Path, required: tuple[str, ...], bad: list[tuple[int, str]] | None = None
) -> tuple[list[str], list[tuple[int, list[str]]]]:
    """Header and ``(line, fields)`` rows; short/long rows raise, or go to ``bad``."""
    try:
        # utf-8-sig: spreadsheets often save CSVs with a byte-order mark before the header.
        with path.open(newline="", encoding="utf-8-sig") as fh:
            reader = csv.reader(fh)
            header = [h.strip() for h in next(reader, [])]
            rows = [(reader.line_num, r) for r in reader if r and any(c.strip() for c in r)]
    except OSError as exc:
        raise LogFormatError(f"{path}: cannot read ({exc.strerror})") from exc
    except (UnicodeDecodeError, csv.Error) as exc:
        raise LogFormatError(f"{path}: not a CSV text file ({exc})") from exc
    missing = [c for c in required if c not in header]
    if missing:
        raise LogFormatError(
            f"{path}: missing columns {missing} (found {header}); expected a header with "
            f"{', '.join(required)}"
        )
    kept = []
    for line, r in rows:
        if len(r) != len(header):
            msg = f"{path}:{line}: {len(r)} fields, the header has {len(header)}"
            if bad is None:
                raise LogFormatError(msg)
            bad.append((line, msg))
            continue
        kept.append((line, r))
    return header, kept


def read_odometry_csv(path: str | Path, *, skip_bad: bool = False) -> OdometryTable:
    """Read an Oxford-format odometry CSV.

    Joins on ``source_radar_timestamp``/``destination_radar_timestamp`` when present
    (real Oxford files), else on the first two columns. A UTF-8 byte-order mark is
    accepted; rows repeating a scan pair are dropped when identical and an error when
    they disagree (the later one would otherwise win silently).

    Args:
        path: the CSV file.
        skip_bad: skip (and count in :attr:`OdometryTable.skipped_rows`) rows that are
            short, non-numeric, non-finite or conflicting, instead of raising.

    Raises:
        LogFormatError: a bad row (naming file and line) unless ``skip_bad``.
    """
    p = Path(path)
    bad: list[tuple[int, str]] | None = [] if skip_bad else None
    header, rows = _read_rows(p, _REQUIRED, bad)
    idx = {h: i for i, h in enumerate(header)}
    use_radar = "source_radar_timestamp" in idx and "destination_radar_timestamp" in idx
    scol = "source_radar_timestamp" if use_radar else "source_timestamp"
    dcol = "destination_radar_timestamp" if use_radar else "destination_timestamp"
    seen: dict[tuple[int, int], tuple[int, tuple[float, float, float]]] = {}
    conflicts: set[tuple[int, int]] = set()
    for line, r in rows:
        try:
            s_ = _parse_int(r[idx[scol]], p, line, scol)
            d_ = _parse_int(r[idx[dcol]], p, line, dcol)
            pose = tuple(_parse_float(r[idx[c]], p, line, c) for c in ("x", "y", "yaw"))
        except LogFormatError as exc:
            if bad is None:
                raise
            bad.append((line, str(exc)))
            continue
        key = (d_, s_)
        if key in seen:
            first_line, first_pose = seen[key]
            if first_pose != pose:
                msg = (
                    f"{p}:{line}: scan pair {d_} -> {s_} already has a different pose on line "
                    f"{first_line} ({list(first_pose)} vs {list(pose)}); keep one of the rows"
                )
                if bad is None:
                    raise LogFormatError(msg)
                bad.append((line, msg))
                conflicts.add(key)
            continue
        seen[key] = (line, pose)  # type: ignore[assignment]
    for key in conflicts:  # with skip_bad, a contested pair is dropped altogether
        bad.append((seen.pop(key)[0], f"{p}: scan pair {key[0]} -> {key[1]} is contested"))  # type: ignore[union-attr]
    keys = list(seen)
    return OdometryTable(
        source=np.array([k[1] for k in keys], dtype=np.int64),
        destination=np.array([k[0] for k in keys], dtype=np.int64),
        poses=np.array([seen[k][1] for k in keys], dtype=np.float64).reshape(-1, 3),
        path=str(p),
        join_columns=(dcol, scol),
        columns=tuple(header),
        skipped_rows=tuple(sorted(bad or ())),
    )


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
        [_parse_int(r[idx["timestamp"]], p, line, "timestamp") for line, r in rows],
        dtype=np.int64,
    )
    vel = np.array(
        [[_parse_float(r[idx[c]], p, line, c) for c in VELOCITY_COLUMNS[1:]] for line, r in rows]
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
