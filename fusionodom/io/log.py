"""``RadarLog``: a lazy reader of a Navtech log directory.

Layout (Oxford Radar RobotCar, with RDD-style extras)::

    LOG_DIR/
      radar.timestamps          "<timestamp_us> <valid>" per line
      radar/<timestamp_us>.png  one polar scan per file
      radar_config.json         optional sensor settings (RadarConfig)
      gt/radar_odometry.csv     optional relative poses (Oxford columns)
      gt/velocity.csv           optional ego body velocity per scan

Scans are read one at a time, so iterating an hour-long log keeps memory flat.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from fusionodom.core import RadarScan
from fusionodom.core.scan import CHIRP_DOWN, CHIRP_UP
from fusionodom.errors import LogFormatError
from fusionodom.io.config import RadarConfig
from fusionodom.io.ground_truth import (
    OdometryTable,
    VelocityTable,
    read_odometry_csv,
    read_velocity_csv,
)
from fusionodom.io.polar_png import PolarRows, read_polar_png

__all__ = ["RadarLog", "scan_from_rows", "chirp_from_convention", "is_log_dir"]

log = logging.getLogger(__name__)

TIMESTAMPS_FILE = "radar.timestamps"
RADAR_DIR = "radar"
ODOMETRY_FILE = "gt/radar_odometry.csv"
VELOCITY_FILE = "gt/velocity.csv"


def chirp_from_convention(convention: str, flags: NDArray[np.uint8]) -> NDArray[np.int8]:
    """Per-row chirp (+1 up, −1 down, 0 unknown) for a resolved convention."""
    n = flags.size
    rows = np.arange(n)
    if convention == "even_up":
        return np.where(rows % 2 == 0, CHIRP_UP, CHIRP_DOWN).astype(np.int8)
    if convention == "odd_up":
        return np.where(rows % 2 == 1, CHIRP_UP, CHIRP_DOWN).astype(np.int8)
    if convention == "byte10":
        return np.where(flags == 255, CHIRP_UP, CHIRP_DOWN).astype(np.int8)
    return np.zeros(n, dtype=np.int8)


def _flags_alternate(flags: NDArray[np.uint8]) -> bool:
    """Whether byte 10 alternates 0/255 row by row (a chirp flag, not a valid flag)."""
    f = np.asarray(flags)
    return bool(f.size >= 2 and np.all(np.isin(f, (0, 255))) and np.all(f[1:] != f[:-1]))


def scan_from_rows(
    rows: PolarRows,
    config: RadarConfig,
    timestamp: int,
    source: str | None = None,
    chirp_convention: str | None = None,
) -> RadarScan:
    """Build a :class:`RadarScan` from raw PNG rows and a log's config.

    Args:
        rows: the decoded PNG.
        config: the log's sensor settings.
        timestamp: the scan's timestamp (µs), i.e. its file name.
        source: where the rows came from (for messages).
        chirp_convention: the resolved convention when ``config.chirp`` is ``auto``;
            ``None`` resolves ``auto`` from byte 10 only (alternating → byte10, else none).

    """
    where = source or str(timestamp)
    d = np.diff(rows.timestamps)
    if np.any(d < 0):
        k = int(np.flatnonzero(d < 0)[0])
        raise LogFormatError(
            f"{where}: azimuth timestamps go backwards at row {k + 1} "
            f"({rows.timestamps[k]} → {rows.timestamps[k + 1]}); the file is corrupt"
        )
    if np.any(rows.encoder >= config.encoder_size):
        raise LogFormatError(
            f"{where}: encoder counts up to {int(rows.encoder.max())} exceed encoder_size "
            f"{config.encoder_size}; set encoder_size in radar_config.json"
        )
    conv = config.chirp
    if conv == "auto":
        conv = chirp_convention or ("byte10" if _flags_alternate(rows.flags) else "none")
    azimuths = rows.encoder.astype(np.float64) / config.encoder_size * 2.0 * np.pi
    return RadarScan(
        power=rows.power,
        azimuths=azimuths,
        timestamps=rows.timestamps,
        chirp=chirp_from_convention(conv, rows.flags),
        bin_size_m=float(config.bin_size_m),
        range_offset_m=float(config.range_offset_m),
        doppler_beta_s=float(config.doppler_beta_s),
        timestamp=int(timestamp),
        source=source,
        encoder=rows.encoder,
        flags=rows.flags,
        encoder_size=config.encoder_size,
    )


def is_log_dir(path: str | Path) -> bool:
    """Whether ``path`` looks like a radar log (has radar.timestamps or radar/*.png)."""
    p = Path(path)
    return (p / TIMESTAMPS_FILE).is_file() or (
        (p / RADAR_DIR).is_dir() and any((p / RADAR_DIR).glob("*.png"))
    )


@dataclass(frozen=True)
class ChirpResolution:
    """How a log's ``chirp`` setting was resolved.

    Attributes:
        configured: the value in radar_config.json (or the default ``auto``).
        resolved: ``even_up``, ``odd_up``, ``byte10`` or ``none``.
        how: a sentence saying how it was decided.

    """

    configured: str
    resolved: str
    how: str


class RadarLog:
    """A lazy, indexable view of a log directory.

    ``len(log)`` is the number of valid scans listed, ``log[i]`` reads scan ``i``,
    iteration reads one scan at a time. Ground truth is joined by timestamps; scans
    without it are reported by :meth:`gt_relative` returning ``None``, never invented.

    Args:
        path: the log directory.
        config: overrides ``radar_config.json`` when given.

    """

    def __init__(self, path: str | Path, *, config: RadarConfig | None = None) -> None:
        self.path = Path(path)
        if not self.path.is_dir():
            raise LogFormatError(f"{self.path}: not a directory; give the path of a radar log")
        if not is_log_dir(self.path):
            raise LogFormatError(
                f"{self.path}: not a radar log (no {TIMESTAMPS_FILE} and no {RADAR_DIR}/*.png)"
            )
        self.config = config if config is not None else RadarConfig.load(self.path)
        self.timestamps, self.invalid_listed = self._read_timestamps()
        if self.timestamps.size == 0:
            raise LogFormatError(f"{self.path}: the log lists no valid scans")
        self._shape: tuple[int, int] | None = None
        self.skipped: list[tuple[int, str]] = []

    # ----------------------------------------------------------------- listing
    def _read_timestamps(self) -> tuple[NDArray[np.int64], int]:
        tfile = self.path / TIMESTAMPS_FILE
        if not tfile.is_file():
            stems = []
            for f in sorted((self.path / RADAR_DIR).glob("*.png")):
                try:
                    stems.append(int(f.stem))
                except ValueError:
                    raise LogFormatError(
                        f"{f}: scan files must be named <timestamp_us>.png"
                    ) from None
            return np.array(sorted(stems), dtype=np.int64), 0
        ts: list[int] = []
        invalid = 0
        try:
            lines = tfile.read_text().splitlines()
        except (OSError, UnicodeDecodeError) as exc:
            raise LogFormatError(f"{tfile}: cannot read ({exc})") from exc
        for n, line in enumerate(lines, start=1):
            parts = line.split()
            if not parts:
                continue
            try:
                t = int(parts[0])
                valid = int(parts[1]) if len(parts) > 1 else 1
            except ValueError:
                raise LogFormatError(
                    f"{tfile}:{n}: expected '<timestamp_us> <valid>', got {line!r}"
                ) from None
            if valid == 0:
                invalid += 1
                continue
            if ts and t <= ts[-1]:
                raise LogFormatError(
                    f"{tfile}:{n}: timestamps must increase ({ts[-1]} then {t}); "
                    "sort the file or remove the duplicate line"
                )
            ts.append(t)
        if invalid:
            log.info(
                "%s: %d scans marked invalid in %s are skipped", self.path, invalid, TIMESTAMPS_FILE
            )
        return np.array(ts, dtype=np.int64), invalid

    def __len__(self) -> int:
        return int(self.timestamps.size)

    def scan_path(self, i: int) -> Path:
        """Path of scan ``i``'s PNG."""
        return self.path / RADAR_DIR / f"{int(self.timestamps[i])}.png"

    # ------------------------------------------------------------------ chirp
    @cached_property
    def chirp(self) -> ChirpResolution:
        """How this log's per-row modulation is known (``auto`` is detected once)."""
        conf = self.config.chirp
        if conf != "auto":
            return ChirpResolution(conf, conf, "set in radar_config.json")
        first = self._read_rows(0)
        if _flags_alternate(first.flags):
            return ChirpResolution("auto", "byte10", "byte 10 alternates 0/255: a chirp flag")
        from fusionodom.radar.zigzag import detect_chirp

        # Look at a few scans spread over the log: the vehicle may stand still at the start.
        n = len(self)
        probes = sorted({min(n - 1, int(f * n)) for f in (0.5, 0.25, 0.75, 0.1, 0.9)})
        best = None
        for i in probes:
            try:
                scan = scan_from_rows(
                    self._read_rows(i),
                    self.config,
                    int(self.timestamps[i]),
                    str(self.scan_path(i)),
                    chirp_convention="none",
                )
            except LogFormatError:
                continue
            det = detect_chirp(scan)
            if det.convention != "none" and (best is None or det.t_stat > best.t_stat):
                best = det
        if best is None:
            return ChirpResolution(
                "auto",
                "none",
                "no alternating zig-zag found in the data (no modulation, or the vehicle "
                "never moved); set chirp in radar_config.json if the sensor alternates",
            )
        return ChirpResolution(
            "auto",
            best.convention,
            f"zig-zag detected (t = {best.t_stat:.0f}, implied forward speed "
            f"{best.forward_speed_m_s:.1f} m/s, forward driving assumed)",
        )

    # ------------------------------------------------------------------ reading
    def _read_rows(self, i: int) -> PolarRows:
        path = self.scan_path(i)
        if not path.is_file():
            raise LogFormatError(f"{path}: listed in {TIMESTAMPS_FILE} but missing")
        return read_polar_png(path)

    def __getitem__(self, i: int) -> RadarScan:
        n = len(self)
        if not -n <= i < n:
            raise IndexError(f"scan index {i} out of range for a log of {n} scans")
        i = i % n
        rows = self._read_rows(i)
        path = self.scan_path(i)
        shape = rows.power.shape
        if self._shape is None:
            self._shape = shape
        elif shape != self._shape:
            raise LogFormatError(
                f"{path}: {shape[0]} azimuths × {shape[1]} bins, but this log's scans are "
                f"{self._shape[0]} × {self._shape[1]}; the file is corrupt or from another sensor"
            )
        resolved = self.chirp.resolved
        return scan_from_rows(rows, self.config, int(self.timestamps[i]), str(path), resolved)

    def __iter__(self) -> Iterator[RadarScan]:
        for i in range(len(self)):
            yield self[i]

    def scans(self, *, skip_corrupt: bool = True) -> Iterator[tuple[int, RadarScan]]:
        """Yield ``(index, scan)``; corrupt scans are logged, counted in :attr:`skipped`.

        Args:
            skip_corrupt: when ``False`` a corrupt scan raises :class:`LogFormatError`.

        """
        for i in range(len(self)):
            try:
                scan = self[i]
            except LogFormatError as exc:
                if not skip_corrupt:
                    raise
                self.skipped.append((i, str(exc)))
                log.warning("skipping scan %d: %s", i, exc)
                continue
            yield i, scan

    # ------------------------------------------------------------- ground truth
    @cached_property
    def odometry(self) -> OdometryTable | None:
        """The ground-truth table, or ``None`` when the log has none."""
        p = self.path / ODOMETRY_FILE
        return read_odometry_csv(p) if p.is_file() else None

    @cached_property
    def velocity(self) -> VelocityTable | None:
        """The ground-truth velocity table, or ``None``."""
        p = self.path / VELOCITY_FILE
        return read_velocity_csv(p) if p.is_file() else None

    @cached_property
    def _gt_lookup(self) -> dict[tuple[int, int], NDArray[np.float64]]:
        return self.odometry.lookup() if self.odometry is not None else {}

    @property
    def has_ground_truth(self) -> bool:
        """Whether the log has a ground-truth odometry file."""
        return self.odometry is not None

    def gt_between(self, t_prev: int, t_cur: int) -> NDArray[np.float64] | None:
        """Ground-truth pose of scan ``t_cur`` in scan ``t_prev``'s frame, if recorded."""
        pose = self._gt_lookup.get((int(t_prev), int(t_cur)))
        return None if pose is None else pose.copy()

    def gt_relative(self, i: int) -> NDArray[np.float64] | None:
        """Ground-truth pose of scan ``i`` in scan ``i − 1``'s frame, or ``None``."""
        if i <= 0 or i >= len(self):
            return None
        return self.gt_between(int(self.timestamps[i - 1]), int(self.timestamps[i]))

    def gt_velocity(self, i: int) -> NDArray[np.float64] | None:
        """Ground-truth ``(v_x, v_y, yaw_rate)`` of scan ``i``, or ``None``."""
        if self.velocity is None:
            return None
        v = self.velocity.lookup().get(int(self.timestamps[i]))
        return None if v is None else v.copy()

    @property
    def gt_count(self) -> int:
        """Number of consecutive scan pairs with a ground-truth relative pose."""
        if not self._gt_lookup:
            return 0
        t = self.timestamps
        return sum((int(a), int(b)) in self._gt_lookup for a, b in zip(t[:-1], t[1:], strict=True))

    def __repr__(self) -> str:
        return f"RadarLog({str(self.path)!r}, scans={len(self)})"
