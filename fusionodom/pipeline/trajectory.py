"""``Trajectory``: the integrated result of a pipeline run, and its CSV form."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from fusionodom.errors import LogFormatError
from fusionodom.geometry import integrate
from fusionodom.io import OdometryTable, RadarLog, read_odometry_csv, write_odometry_csv

__all__ = ["Trajectory", "align_relative", "ground_truth_trajectory"]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Relative and absolute poses of a sequence of scans.

    Frames follow ``docs/conventions.md``: ``relative[k - 1]`` is the pose of scan k in
    scan k−1's frame, ``poses[k]`` the pose of scan k in scan 0's frame.

    Attributes:
        timestamps: ``(N,)`` int64 scan timestamps (µs).
        relative: ``(N − 1, 3)`` relative poses ``(t_x, t_y, θ)`` (m, rad).
        estimates: per estimator, ``(N − 1, 3)`` its own relative-pose means (NaN where
            it gave no valid answer).
        fused_std: ``(N − 1, 3)`` standard deviations of the fused estimate (NaN where
            the step coasted).
        coasted: ``(N − 1,)`` True where a step used the motion prior for some component.
        skipped: ``(index, reason)`` of scans that could not be read; their poses were
            bridged on the motion prior.
        name: label for tables and plots.
        bridged: ``(N − 1,)`` True where the scan could not be read and was bridged.
        invalid_reasons: per estimator, ``{reason: frames}`` for its invalid estimates
            (one example wording per kind of reason, numbers aside).

    """

    timestamps: NDArray[np.int64]
    relative: NDArray[np.float64]
    estimates: Mapping[str, NDArray[np.float64]] = field(default_factory=dict)
    fused_std: NDArray[np.float64] | None = None
    coasted: NDArray[np.bool_] | None = None
    skipped: tuple[tuple[int, str], ...] = ()
    name: str = "estimate"
    bridged: NDArray[np.bool_] | None = None
    invalid_reasons: Mapping[str, Mapping[str, int]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        ts = np.asarray(self.timestamps, dtype=np.int64).reshape(-1)
        rel = np.asarray(self.relative, dtype=np.float64).reshape(-1, 3)
        if rel.shape[0] != max(ts.size - 1, 0):
            raise LogFormatError(
                f"trajectory {self.name!r}: {rel.shape[0]} relative poses for {ts.size} timestamps"
            )
        if self.bridged is not None:
            bridged = np.asarray(self.bridged, dtype=bool).reshape(-1)
            if bridged.size != rel.shape[0]:
                raise LogFormatError(
                    f"trajectory {self.name!r}: {bridged.size} bridged flags for "
                    f"{rel.shape[0]} relative poses"
                )
            object.__setattr__(self, "bridged", bridged)
        object.__setattr__(self, "timestamps", ts)
        object.__setattr__(self, "relative", rel)
        object.__setattr__(self, "estimates", MappingProxyType(dict(self.estimates)))
        object.__setattr__(
            self,
            "invalid_reasons",
            MappingProxyType({k: dict(v) for k, v in self.invalid_reasons.items()}),
        )

    def __len__(self) -> int:
        return int(self.timestamps.size)

    def __reduce__(self) -> tuple:
        # The read-only mapping view does not pickle; rebuild from a plain dict.
        return (
            _rebuild_trajectory,
            (
                self.timestamps,
                self.relative,
                dict(self.estimates),
                self.fused_std,
                self.coasted,
                self.skipped,
                self.name,
                self.bridged,
                {k: dict(v) for k, v in self.invalid_reasons.items()},
            ),
        )

    @property
    def poses(self) -> NDArray[np.float64]:
        """``(N, 3)`` poses of every scan in the first scan's frame."""
        return integrate(self.relative)

    @property
    def times_s(self) -> NDArray[np.float64]:
        """``(N,)`` seconds since the first scan."""
        return (self.timestamps - self.timestamps[0]) / 1e6

    @property
    def path_length_m(self) -> float:
        """Length of the path (m); pairs without a pose (NaN) count as 0."""
        return float(np.nansum(np.hypot(self.relative[:, 0], self.relative[:, 1])))

    def to_csv(self, path: str | Path) -> Path:
        """Write Oxford-format odometry (same timestamps as the scans)."""
        return write_odometry_csv(path, self.timestamps[:-1], self.timestamps[1:], self.relative)

    @classmethod
    def from_table(cls, table: OdometryTable, name: str = "estimate") -> Trajectory:
        """Chain an odometry table's rows into a trajectory over all their scans.

        Consecutive scans with no row between them (partial ground truth) get NaN
        relative poses; a row that skips over a scan is an error.
        """
        if len(table) == 0:
            raise LogFormatError(f"{table.path}: no odometry rows")
        ts = np.unique(np.concatenate([table.destination, table.source]))
        pos = {int(t): k for k, t in enumerate(ts)}
        rel = np.full((ts.size - 1, 3), np.nan)
        for d, s, pose in zip(table.destination, table.source, table.poses, strict=True):
            k = pos[int(s)]
            if pos[int(d)] != k - 1:
                raise LogFormatError(
                    f"{table.path}: the row from scan {d} to scan {s} skips over other scans; "
                    "odometry rows must join consecutive scans"
                )
            rel[k - 1] = pose
        return cls(timestamps=ts, relative=rel, name=name)

    @classmethod
    def from_csv(cls, path: str | Path, name: str | None = None) -> Trajectory:
        """Read an Oxford-format odometry CSV as a trajectory."""
        return cls.from_table(read_odometry_csv(path), name=name or Path(path).stem)


def _rebuild_trajectory(*args: object) -> Trajectory:
    return Trajectory(*args)  # type: ignore[arg-type]


def align_relative(
    reference: Trajectory, other: Trajectory
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """Relative poses of two trajectories on the scan pairs both have.

    Returns:
        ``(timestamps, reference_relative, other_relative)`` for the consecutive pairs
        ``(t_{k−1}, t_k)`` present (and finite) in both, in time order.

    """
    ra = {
        (int(a), int(b)): reference.relative[i]
        for i, (a, b) in enumerate(
            zip(reference.timestamps[:-1], reference.timestamps[1:], strict=True)
        )
    }
    keys, ref, oth = [], [], []
    for i, (a, b) in enumerate(zip(other.timestamps[:-1], other.timestamps[1:], strict=True)):
        r = ra.get((int(a), int(b)))
        # A pair either side lacks (NaN: a gap in a partial file) is not matched.
        if r is not None and np.all(np.isfinite(r)) and np.all(np.isfinite(other.relative[i])):
            keys.append(int(b))
            ref.append(r)
            oth.append(other.relative[i])
    return (
        np.array(keys, dtype=np.int64),
        np.array(ref).reshape(-1, 3),
        np.array(oth).reshape(-1, 3),
    )


def ground_truth_trajectory(log: RadarLog) -> Trajectory | None:
    """The log's ground-truth relative poses as a trajectory (NaN rows where missing).

    Returns ``None`` when the log has no ground truth, or none of it joins two
    consecutive scans, so callers have one test for "can this log be scored".
    """
    if not log.has_ground_truth:
        return None
    n = len(log)
    rel = np.full((max(n - 1, 0), 3), np.nan)
    for i in range(1, n):
        g = log.gt_relative(i)
        if g is not None:
            rel[i - 1] = g
    if not np.isfinite(rel).any():
        return None
    return Trajectory(timestamps=log.timestamps.copy(), relative=rel, name="ground truth")
