"""``LogWriter``: writes scans and ground truth in the real on-disk layout."""

from __future__ import annotations

import shutil
from pathlib import Path
from types import TracebackType

import numpy as np
from numpy.typing import ArrayLike

from fusionodom.core import RadarScan
from fusionodom.errors import OutputExistsError
from fusionodom.io.config import CONFIG_FILENAME, RadarConfig
from fusionodom.io.ground_truth import write_odometry_csv, write_velocity_csv
from fusionodom.io.log import (
    INCOMPLETE_MARKER,
    ODOMETRY_FILE,
    RADAR_DIR,
    TIMESTAMPS_FILE,
    VELOCITY_FILE,
)
from fusionodom.io.polar_png import PolarRows, write_polar_png

__all__ = ["LogWriter", "rows_of_scan"]

_LOG_ENTRIES = (RADAR_DIR, TIMESTAMPS_FILE, CONFIG_FILENAME, "gt", INCOMPLETE_MARKER)


def rows_of_scan(scan: RadarScan) -> PolarRows:
    """The raw PNG rows of a scan (encoder counts and flags as stored, or derived)."""
    if scan.encoder is not None:
        enc = scan.encoder
    else:
        enc = np.round(np.mod(scan.azimuths, 2 * np.pi) / (2 * np.pi) * scan.encoder_size)
        enc = np.mod(enc, scan.encoder_size).astype(np.uint16)
    flags = scan.flags if scan.flags is not None else np.full(scan.num_azimuths, 255, np.uint8)
    return PolarRows(timestamps=scan.timestamps, encoder=enc, flags=flags, power=scan.power)


class LogWriter:
    """Write a log directory scan by scan.

    Refuses a directory that already holds a log unless ``force=True``, in which case
    only the log's own entries (radar/, radar.timestamps, radar_config.json, gt/) are
    replaced; other files in the directory are left alone.

    Until the writer is closed without an error, the directory holds a marker file
    (:data:`~fusionodom.io.log.INCOMPLETE_MARKER`), and :class:`RadarLog` refuses it as
    an incomplete log: an interrupted simulation (Ctrl-C, a crash, a killed process)
    never looks like a normal, shorter log.

    Args:
        path: the log directory to create.
        config: sensor settings written to radar_config.json.
        force: replace an existing log.

    """

    def __init__(self, path: str | Path, *, config: RadarConfig, force: bool = False) -> None:
        self.path = Path(path)
        self.config = config
        existing = [e for e in _LOG_ENTRIES if (self.path / e).exists()]
        if existing and not force:
            raise OutputExistsError(
                f"{self.path} already holds a log ({', '.join(existing)}); choose another "
                "directory or pass force=True (--force) to replace it"
            )
        for e in existing:
            target = self.path / e
            shutil.rmtree(target) if target.is_dir() else target.unlink()
        (self.path / RADAR_DIR).mkdir(parents=True, exist_ok=True)
        self._marker = self.path / INCOMPLETE_MARKER
        self._marker.write_text("a LogWriter is writing this log (or was interrupted)\n")
        config.save(self.path)
        self._ts = (self.path / TIMESTAMPS_FILE).open("w")
        self._last: int | None = None
        self.count = 0

    def write(self, scan: RadarScan) -> Path:
        """Append one scan (its timestamp must be later than the previous one's)."""
        if self._last is not None and scan.timestamp <= self._last:
            raise OutputExistsError(
                f"scan timestamp {scan.timestamp} is not after the previous {self._last}"
            )
        p = write_polar_png(self.path / RADAR_DIR / f"{scan.timestamp}.png", rows_of_scan(scan))
        self._ts.write(f"{scan.timestamp} 1\n")
        self._last = scan.timestamp
        self.count += 1
        return p

    def write_odometry(self, destination: ArrayLike, source: ArrayLike, poses: ArrayLike) -> Path:
        """Write gt/radar_odometry.csv (pose of each source scan in its destination)."""
        return write_odometry_csv(
            self.path / ODOMETRY_FILE,
            np.asarray(destination),
            np.asarray(source),
            np.asarray(poses),
        )

    def write_velocity(self, timestamps: ArrayLike, velocity: ArrayLike) -> Path:
        """Write gt/velocity.csv."""
        return write_velocity_csv(
            self.path / VELOCITY_FILE, np.asarray(timestamps), np.asarray(velocity)
        )

    def close(self, *, complete: bool = True) -> None:
        """Flush radar.timestamps; with ``complete`` the log is marked finished.

        Args:
            complete: remove the "incomplete" marker (``False`` when writing failed).
        """
        if not self._ts.closed:
            self._ts.close()
        if complete:
            self._marker.unlink(missing_ok=True)

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        # An exception (KeyboardInterrupt included) leaves the marker: the log is partial.
        self.close(complete=exc_type is None)
