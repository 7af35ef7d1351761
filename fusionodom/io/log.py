"""``RadarLog``: a lazy reader of a Navtech log directory.

Layout (Oxford Radar RobotCar, with RDD-style extras)::

    LOG_DIR/
      radar.timestamps          "<timestamp_us> <valid>" per line
      radar/<timestamp_us>.png  one polar scan per file
      radar_config.json         optional sensor settings (RadarConfig)
      gt/radar_odometry.csv     optional relative poses (Oxford columns)
      applanix/radar_poses.csv  optional Boreas poses per scan (used without gt/)
      gt/velocity.csv           optional ego body velocity per scan

Scans are read one at a time, so iterating an hour-long log keeps memory flat.
"""

from __future__ import annotations

import logging
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from fusionodom.core import RadarScan
from fusionodom.errors import LogFormatError
from fusionodom.io.boreas_poses import BOREAS_POSES_FILE, read_boreas_radar_poses
from fusionodom.io.config import RadarConfig
from fusionodom.io.datasets import PRESETS, resolve_radar_config
from fusionodom.io.ground_truth import (
    OdometryTable,
    VelocityTable,
    read_odometry_csv,
    read_velocity_csv,
)
from fusionodom.io.polar_png import PolarRows, read_polar_png
from fusionodom.io.scan_rows import chirp_from_convention, flags_alternate, scan_from_rows

__all__ = [
    "RadarLog",
    "ChirpCheck",
    "scan_from_rows",
    "chirp_from_convention",
    "is_log_dir",
    "INCOMPLETE_MARKER",
]

log = logging.getLogger(__name__)

TIMESTAMPS_FILE = "radar.timestamps"
RADAR_DIR = "radar"
ODOMETRY_FILE = "gt/radar_odometry.csv"
VELOCITY_FILE = "gt/velocity.csv"
#: Present while a :class:`~fusionodom.io.LogWriter` is writing; left behind if it stops.
INCOMPLETE_MARKER = ".fusionodom-incomplete"
#: How many leading scans vote on the log's scan shape.
SHAPE_VOTERS = 5
#: How many leading scans are searched for a zig-zag to check a declared parity.
PARITY_PROBES = 5
#: t-statistic of the zig-zag's cosine term above which a probe decides a declared parity.
#: Lower than detection's 8: the modulation is declared, only its sign is asked, and a
#: t of 3.5 gets the sign wrong with probability ~2e-4. Interference streaks and dense
#: clutter (real scans, and simulated ones with artefacts) hold t near 4–7 on small scans.
PARITY_MIN_T = 3.5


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


@dataclass(frozen=True)
class ChirpCheck:
    """A declared chirp parity compared with what the zig-zag detector sees.

    Attributes:
        declared: the parity the config declares (``even_up``/``odd_up``/``byte10``
            resolved to a parity).
        detected: the detector's parity on the first moving scan, or ``"none"``.
        scan: index of the scan that decided, or ``None`` when no scan showed motion.
        t_stat: the detector's t statistic.

    """

    declared: str
    detected: str
    scan: int | None
    t_stat: float

    @property
    def agrees(self) -> bool:
        """False only when the detector found the opposite parity."""
        return self.detected == "none" or self.detected == self.declared


class RadarLog:
    """A lazy, indexable view of a log directory.

    ``len(log)`` is the number of valid scans listed, ``log[i]`` reads scan ``i``,
    iteration reads one scan at a time. Ground truth is joined by timestamps; scans
    without it are reported by :meth:`gt_relative` returning ``None``, never invented.

    Args:
        path: the log directory.
        config: overrides ``radar_config.json`` when given.

    """

    def __init__(
        self,
        path: str | Path,
        *,
        config: RadarConfig | None = None,
        dataset: str | None = None,
        skip_bad_gt: bool = False,
    ) -> None:
        self.path = Path(path)
        #: The decoded rows of the first SHAPE_VOTERS scans, kept once read: opening a log
        #: (shape vote, parity check, first scan) reads them up to three times.
        self._first_rows: dict[int, PolarRows] = {}
        if not self.path.exists():
            raise LogFormatError(f"{self.path}: does not exist; give the path of a radar log")
        if not self.path.is_dir():
            raise LogFormatError(f"{self.path}: not a directory; give the path of a radar log")
        if (self.path / INCOMPLETE_MARKER).exists():
            raise LogFormatError(
                f"{self.path}: incomplete log (writing it was interrupted, {INCOMPLETE_MARKER} "
                "is still there); write it again (e.g. fusionodom simulate ... --force)"
            )
        if not is_log_dir(self.path):
            raise LogFormatError(
                f"{self.path}: not a radar log (no {TIMESTAMPS_FILE} and no {RADAR_DIR}/*.png)"
            )
        self.timestamps, self.invalid_listed = self._read_timestamps()
        if self.timestamps.size == 0:
            raise LogFormatError(f"{self.path}: the log lists no valid scans")
        #: Messages about the log a user must see (e.g. "defaults were used").
        self.warnings: list[str] = []
        if config is not None:
            self.config = config
            self.config_sources = dict.fromkeys(config.__dataclass_fields__, "given in code")
            self.dataset = dataset
        else:
            res = resolve_radar_config(
                self.path, dataset=dataset, first_timestamp_us=int(self.timestamps[0])
            )
            self.config, self.config_sources, self.dataset = (
                res.config,
                dict(res.sources),
                res.dataset,
            )
            hint = self._preset_hint() if res.warnings else None
            self.warnings.extend(f"{w}{hint or ''}" for w in res.warnings)
            for w in self.warnings:  # the CLI prints these as WARNING: lines
                log.info("%s", w)
        self.skip_bad_gt = skip_bad_gt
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
                    stems.append(-1)
                if not 0 <= stems[-1] < 2**63:
                    raise LogFormatError(f"{f}: scan files must be named <timestamp_us>.png")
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
                t, valid = -1, -1
            if len(parts) > 2 or valid not in (0, 1) or not 0 <= t < 2**63:
                raise LogFormatError(
                    f"{tfile}:{n}: expected '<timestamp_us> <valid>' (a non-negative 64-bit "
                    f"integer, then 0 or 1), got {line!r}"
                )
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
            return ChirpResolution(conf, conf, f"set by {self.config_sources['chirp']}")
        first = next(self._readable_rows(SHAPE_VOTERS), None)  # a corrupt scan 0 is skipped
        if first is not None and flags_alternate(first.flags):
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
        rows = self._first_rows.get(i)
        if rows is not None:
            return rows
        path = self.scan_path(i)
        if not path.is_file():
            raise LogFormatError(f"{path}: listed in {TIMESTAMPS_FILE} but missing")
        rows = read_polar_png(path)
        if i < SHAPE_VOTERS:
            self._first_rows[i] = rows
        return rows

    def _preset_hint(self) -> str | None:
        """A guess of the dataset from the log's layout, for the "defaults used" warning."""
        if (self.path / BOREAS_POSES_FILE).is_file():
            return f" ({BOREAS_POSES_FILE} is there: a Boreas sequence? --dataset boreas)"
        for name, preset in PRESETS.items():
            if preset.shape is not None and preset.shape == self.shape and name != "sim":
                shape = f"{self.shape[0]} × {self.shape[1]}"
                return f" ({shape} scans, as in {preset.title}: --dataset {name}?)"
        return None

    def _readable_rows(self, n: int) -> Iterator[PolarRows]:
        """The rows of those of the first ``n`` scans that can be read."""
        for i in range(min(n, len(self))):
            try:
                yield self._read_rows(i)
            except LogFormatError:
                continue

    @cached_property
    def shape(self) -> tuple[int, int] | None:
        """``(azimuths, bins)`` of this log's scans: the majority of the first few.

        One odd first scan (a wrong-width PNG) must not make every good scan "corrupt",
        so the first :data:`SHAPE_VOTERS` readable scans vote; ties go to the earliest.
        ``None`` when none of them can be read.
        """
        shapes = [tuple(r.power.shape) for r in self._readable_rows(SHAPE_VOTERS)]
        if not shapes:
            return None
        votes = Counter(shapes)
        return max(votes, key=lambda k: (votes[k], -shapes.index(k)))  # type: ignore[return-value]

    def __getitem__(self, i: int) -> RadarScan:
        n = len(self)
        if not -n <= i < n:
            raise IndexError(f"scan index {i} out of range for a log of {n} scans")
        i = i % n
        rows = self._read_rows(i)
        path = self.scan_path(i)
        shape = rows.power.shape
        expected = self.shape
        if expected is not None and shape != expected:
            raise LogFormatError(
                f"{path}: {shape[0]} azimuths × {shape[1]} bins, but this log's scans are "
                f"{expected[0]} × {expected[1]}; the file is corrupt or from another sensor"
            )
        resolved = self.chirp.resolved
        return scan_from_rows(rows, self.config, int(self.timestamps[i]), str(path), resolved)

    def __iter__(self) -> Iterator[RadarScan]:
        for i in range(len(self)):
            yield self[i]

    def items(self, *, skip_corrupt: bool = True) -> Iterator[tuple[int, RadarScan | None, str]]:
        """Yield ``(index, scan, "")``, or ``(index, None, reason)`` for an unreadable scan.

        Changes nothing on the log (several readers may iterate it); :meth:`scans` is
        the variant that records skips in :attr:`skipped`.

        Args:
            skip_corrupt: when ``False`` a corrupt scan raises :class:`LogFormatError`.

        """
        for i in range(len(self)):
            try:
                scan = self[i]
            except LogFormatError as exc:
                if not skip_corrupt:
                    raise
                yield i, None, str(exc)
                continue
            yield i, scan, ""

    def scans(self, *, skip_corrupt: bool = True) -> Iterator[tuple[int, RadarScan]]:
        """Yield ``(index, scan)``; corrupt scans are logged, counted in :attr:`skipped`.

        Args:
            skip_corrupt: when ``False`` a corrupt scan raises :class:`LogFormatError`.

        """
        for i, scan, reason in self.items(skip_corrupt=skip_corrupt):
            if scan is None:
                self.skipped.append((i, reason))
                log.warning("skipping scan %d: %s", i, reason)
                continue
            yield i, scan

    # ------------------------------------------------------------- ground truth
    @cached_property
    def odometry(self) -> OdometryTable | None:
        """The ground-truth table, or ``None`` when the log has none.

        Oxford's ``gt/radar_odometry.csv`` when present, else Boreas's
        ``applanix/radar_poses.csv`` turned into relative poses. Bad rows raise a
        :class:`LogFormatError` naming file and line, unless the log was opened with
        ``skip_bad_gt=True`` (then they are counted in ``odometry.skipped_rows``).
        """
        p = self.path / ODOMETRY_FILE
        if p.is_file():
            return read_odometry_csv(p, skip_bad=self.skip_bad_gt)
        b = self.path / BOREAS_POSES_FILE
        if b.is_file():
            return read_boreas_radar_poses(b, skip_bad=self.skip_bad_gt)
        return None

    @property
    def gt_problem(self) -> str | None:
        """Why a ground-truth file that exists scores nothing, or ``None``."""
        table = self.odometry
        if table is None or self.gt_count > 0 or len(self) < 2:
            return None
        return (
            f"{table.path}: {len(table)} rows, but none joins two consecutive scans of this "
            f"log (joined on columns {table.join_columns[0]} -> {table.join_columns[1]}; the "
            f"file has columns {list(table.columns)}); scan names are the radar timestamps, "
            "so Oxford files need source_radar_timestamp and destination_radar_timestamp"
        )

    @cached_property
    def chirp_check(self) -> ChirpCheck | None:
        """A declared parity checked against the zig-zag detector on the first scans.

        The first of the first :data:`PARITY_PROBES` scans whose zig-zag is significant
        decides. ``None`` when nothing was declared (``auto`` or ``none``). A declared parity that
        contradicts the data reverses every Doppler velocity (the car drives backwards),
        so callers warn, or refuse under ``--strict``, when :attr:`ChirpCheck.agrees` is
        false.
        """
        conf = self.config.chirp
        if conf in ("auto", "none"):
            return None
        from fusionodom.radar.zigzag import detect_chirp

        declared = conf
        for i in range(min(PARITY_PROBES, len(self))):
            try:
                rows = self._read_rows(i)
                scan = scan_from_rows(
                    rows, self.config, int(self.timestamps[i]), str(self.scan_path(i)), "none"
                )
            except LogFormatError:
                continue
            if conf == "byte10":
                up = np.flatnonzero(rows.flags == 255)
                declared = "none" if up.size == 0 else ("even_up" if up[0] % 2 == 0 else "odd_up")
            det = detect_chirp(scan, min_t_stat=PARITY_MIN_T)
            # The first scan with a significant zig-zag decides (detection costs ~1 s on a
            # full-size scan, so a moving log is checked on one or two scans).
            if det.convention != "none":
                return ChirpCheck(declared, det.convention, i, float(det.t_stat))
        return ChirpCheck(declared, "none", None, 0.0)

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
