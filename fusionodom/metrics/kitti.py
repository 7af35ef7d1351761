"""KITTI odometry segment errors in 2-D (x, y, yaw).

The definition is the KITTI devkit's (``evaluate_odometry.cpp``) and pyboreas's
(``pyboreas/utils/odometry.py``, 2-D mode): for every start frame ``f`` (every
``step`` frames) and every segment length ``L`` (100, 200, …, 800 m) the segment ends
at the first frame ``l`` whose distance along the ground-truth path exceeds
``dist[f] + L`` (strictly); the segment error is

    E = (T_gt,f⁻¹ T_gt,l)⁻¹ ∘ (T_est,f⁻¹ T_est,l)

and the segment scores ``‖t(E)‖ / L`` (m/m) and ``|θ(E)| / L`` (rad/m). The metrics are
the means over all segments of all lengths (not a mean of per-length means).

Two documented extensions:

* ``normalisation="path"`` divides by the ground-truth path length of the segment
  (``dist[l] − dist[f]``) instead of the nominal ``L``. The devkit's nominal ``L`` is
  slightly smaller than the distance actually covered (the segment ends *after* ``L``),
  so a pure 2 % scale error scores a little above 2 % with it; with ``"path"`` a
  straight trajectory scores exactly 2 %.
* Trajectories too short for any segment (ground-truth path shorter than the shortest
  length): one segment spanning the whole trajectory, normalised by its path length
  (end-point drift per distance travelled); :attr:`SegmentErrors.whole_trajectory`
  says so. A ground truth that does not move has no segments at all (metrics NaN).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.errors import ConfigError, check_choice
from fusionodom.geometry import between

__all__ = [
    "DEFAULT_SEGMENT_LENGTHS_M",
    "NORMALISATIONS",
    "SegmentErrors",
    "path_distances",
    "segment_errors",
    "check_pose_pair",
]

#: The KITTI segment lengths (m).
DEFAULT_SEGMENT_LENGTHS_M: tuple[float, ...] = tuple(100.0 * k for k in range(1, 9))

#: What a segment's error is divided by: the nominal length (devkit) or its GT path length.
NORMALISATIONS = ("nominal", "path")


@dataclass(frozen=True, kw_only=True)
class SegmentErrors:
    """The errors of every KITTI segment of one trajectory.

    All arrays have one entry per segment, ordered by start frame then length.

    Attributes:
        first_frame: ``(S,)`` index of the segment's first pose.
        last_frame: ``(S,)`` index of its last pose.
        nominal_length_m: ``(S,)`` the segment length ``L`` it was cut for (m); the GT
            path length for the whole-trajectory fallback.
        length_m: ``(S,)`` the normaliser (m): ``nominal_length_m``, or the GT path
            length of the segment with ``normalisation="path"``.
        translation_error: ``(S,)`` ``‖t(E)‖ / length`` (m per m).
        rotation_error_rad_per_m: ``(S,)`` ``|θ(E)| / length`` (rad per m).
        whole_trajectory: ``True`` when no standard segment fitted and the single
            whole-trajectory segment was used instead.

    """

    first_frame: NDArray[np.int64]
    last_frame: NDArray[np.int64]
    nominal_length_m: NDArray[np.float64]
    length_m: NDArray[np.float64]
    translation_error: NDArray[np.float64]
    rotation_error_rad_per_m: NDArray[np.float64]
    whole_trajectory: bool = False

    @property
    def count(self) -> int:
        """Number of segments."""
        return int(self.first_frame.size)

    @property
    def translation_error_pct(self) -> float:
        """Mean translational error over all segments (%); NaN without segments."""
        if self.count == 0:
            return float("nan")
        return float(np.mean(self.translation_error) * 100.0)

    @property
    def rotation_error_deg_per_km(self) -> float:
        """Mean rotational error over all segments (°/km); NaN without segments."""
        if self.count == 0:
            return float("nan")
        return float(np.degrees(np.mean(self.rotation_error_rad_per_m)) * 1000.0)


def check_pose_pair(
    gt: ArrayLike, est: ArrayLike, what: str = "poses"
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Validate two ``(N, 3)`` arrays of ``(x, y, θ)`` that must correspond row by row.

    Raises:
        ConfigError: wrong shapes, different lengths or non-finite values.

    """
    g = np.asarray(gt, dtype=np.float64)
    e = np.asarray(est, dtype=np.float64)
    for name, a in (("ground-truth", g), ("estimated", e)):
        if a.ndim != 2 or a.shape[1] != 3:
            raise ConfigError(f"{name} {what} must have shape (N, 3) = (x, y, yaw); got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ConfigError(f"{name} {what} contain NaN or infinite values")
    if g.shape[0] != e.shape[0]:
        raise ConfigError(
            f"ground truth has {g.shape[0]} {what} but the estimate has {e.shape[0]}; "
            "metrics need one estimated row per ground-truth row (match the timestamps first)"
        )
    return g, e


def path_distances(poses: ArrayLike) -> NDArray[np.float64]:
    """Distance travelled (m) along ``(N, 3)`` absolute poses up to each pose; ``[0] = 0``."""
    p = np.asarray(poses, dtype=np.float64)
    steps = np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))
    return np.concatenate([[0.0], np.cumsum(steps)])


def segment_errors(
    gt_poses: ArrayLike,
    est_poses: ArrayLike,
    *,
    lengths_m: Sequence[float] = DEFAULT_SEGMENT_LENGTHS_M,
    step: int = 1,
    normalisation: str = "nominal",
) -> SegmentErrors:
    """KITTI segment errors of absolute 2-D trajectories.

    Args:
        gt_poses: ``(N, 3)`` ground-truth poses ``(x, y, yaw)`` in any world frame.
        est_poses: ``(N, 3)`` estimated poses of the same frames, in any world frame
            (only poses relative to each segment's first frame are compared).
        lengths_m: segment lengths (m), each positive.
        step: a segment starts every ``step`` frames (devkit: 10; default 1).
        normalisation: ``"nominal"`` (devkit) or ``"path"`` (see the module docstring).

    Returns:
        The errors of every segment that fits; the whole-trajectory segment if none fits
        and the ground truth moves; no segments if it does not.

    Raises:
        ConfigError: bad shapes or options.

    """
    gt, est = check_pose_pair(gt_poses, est_poses)
    lengths = np.asarray(tuple(lengths_m), dtype=np.float64)
    if lengths.ndim != 1 or lengths.size == 0 or not np.all(lengths > 0):
        raise ConfigError(f"segment lengths must be positive metres, got {list(lengths_m)}")
    if isinstance(step, bool) or not isinstance(step, (int, np.integer)) or step < 1:
        raise ConfigError(f"segment step must be a positive integer number of frames, got {step!r}")
    check_choice("normalisation", normalisation, NORMALISATIONS)

    n = gt.shape[0]
    dist = path_distances(gt) if n else np.zeros(0)
    starts = np.arange(0, n, int(step))
    firsts, lasts, norms = [], [], []
    for length in lengths:
        # First frame strictly beyond dist[f] + L (the devkit's lastFrameFromSegmentLength).
        last = np.searchsorted(dist, dist[starts] + length, side="right")
        ok = last < n
        firsts.append(starts[ok])
        lasts.append(last[ok])
        norms.append(np.full(int(ok.sum()), length))
    # Devkit order: by start frame, then by length.
    first = np.concatenate(firsts).astype(np.int64)
    last = np.concatenate(lasts).astype(np.int64)
    norm = np.concatenate(norms)
    order = np.lexsort((norm, first))
    first, last, norm = first[order], last[order], norm[order]
    whole = False
    if first.size == 0 and n >= 2 and dist[-1] > 0:
        # Too short for any standard segment: score the whole trajectory instead.
        first, last, norm, whole = np.array([0]), np.array([n - 1]), np.array([dist[-1]]), True
    nominal = norm
    if normalisation == "path":
        norm = dist[last] - dist[first]

    err = between(between(gt[first], gt[last]), between(est[first], est[last]))
    return SegmentErrors(
        first_frame=first,
        last_frame=last,
        nominal_length_m=nominal,
        length_m=norm,
        translation_error=np.hypot(err[:, 0], err[:, 1]) / norm,
        rotation_error_rad_per_m=np.abs(err[:, 2]) / norm,
        whole_trajectory=whole,
    )
