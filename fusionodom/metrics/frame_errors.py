"""Per-frame relative-pose errors (RPE), catastrophic frames and end-point drift."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.errors import ConfigError
from fusionodom.geometry import between
from fusionodom.metrics.kitti import check_pose_pair

__all__ = ["CATASTROPHIC_TX_M", "FrameErrors", "EndPointDrift", "frame_errors", "end_point_drift"]

#: Default |t_x error| (m) above which a frame counts as a catastrophic failure.
CATASTROPHIC_TX_M = 1.0


@dataclass(frozen=True, kw_only=True)
class FrameErrors:
    """Errors of each relative pose (scan k−1 → k) of an estimate against ground truth.

    Attributes:
        error: ``(N, 3)`` error poses ``E_k = T_gt,k⁻¹ ∘ T_est,k`` (m, m, rad), each in
            the later scan's ground-truth frame.
        translation_m: ``(N,)`` ``‖t(E_k)‖`` (m): the RPE at a one-frame delta.
        rotation_rad: ``(N,)`` ``|θ(E_k)|`` (rad).
        tx_error_m: ``(N,)`` ``t_x,est − t_x,gt`` (m): the error of the forward-motion
            signal (the paper's Fig. 5), which defines catastrophic frames.

    """

    error: NDArray[np.float64]
    translation_m: NDArray[np.float64]
    rotation_rad: NDArray[np.float64]
    tx_error_m: NDArray[np.float64]

    @property
    def frames(self) -> int:
        """Number of relative poses compared."""
        return int(self.tx_error_m.size)

    def catastrophic(self, threshold_m: float = CATASTROPHIC_TX_M) -> NDArray[np.bool_]:
        """``(N,)`` mask of frames with ``|t_x error| > threshold_m``."""
        if not threshold_m > 0:
            raise ConfigError(f"catastrophic threshold must be positive metres, got {threshold_m}")
        return np.abs(self.tx_error_m) > threshold_m

    def translation_rmse_m(self) -> float:
        """Root-mean-square of :attr:`translation_m` (m); NaN without frames."""
        return float(np.sqrt(np.mean(self.translation_m**2))) if self.frames else float("nan")

    def rotation_rmse_rad(self) -> float:
        """Root-mean-square of :attr:`rotation_rad` (rad); NaN without frames."""
        return float(np.sqrt(np.mean(self.rotation_rad**2))) if self.frames else float("nan")


@dataclass(frozen=True, kw_only=True)
class EndPointDrift:
    """Where the estimate ends up relative to the ground truth, both started together.

    Attributes:
        translation_m: ``‖t(E)‖`` with ``E = (T_gt,0⁻¹ T_gt,N)⁻¹ ∘ (T_est,0⁻¹ T_est,N)`` (m).
        yaw_rad: ``|θ(E)|`` (rad).
        path_length_m: ground-truth distance travelled (m).

    """

    translation_m: float
    yaw_rad: float
    path_length_m: float

    @property
    def translation_pct(self) -> float:
        """Translation drift per distance travelled (%); NaN if the GT does not move."""
        if self.path_length_m <= 0:
            return float("nan")
        return 100.0 * self.translation_m / self.path_length_m


def frame_errors(gt_relative: ArrayLike, est_relative: ArrayLike) -> FrameErrors:
    """Per-frame errors of ``(N, 3)`` relative poses (each the later scan in the earlier's frame).

    Raises:
        ConfigError: shapes differ or values are not finite.

    """
    gt, est = check_pose_pair(gt_relative, est_relative, "relative poses")
    err = between(gt, est)
    return FrameErrors(
        error=err,
        translation_m=np.hypot(err[:, 0], err[:, 1]),
        rotation_rad=np.abs(err[:, 2]),
        tx_error_m=est[:, 0] - gt[:, 0],
    )


def end_point_drift(gt_poses: ArrayLike, est_poses: ArrayLike) -> EndPointDrift:
    """End-point drift of ``(N, 3)`` absolute trajectories (each in its own world frame).

    Raises:
        ConfigError: shapes differ or values are not finite.

    """
    gt, est = check_pose_pair(gt_poses, est_poses)
    if gt.shape[0] < 2:
        return EndPointDrift(translation_m=0.0, yaw_rad=0.0, path_length_m=0.0)
    e = between(between(gt[0], gt[-1]), between(est[0], est[-1]))
    length = float(np.sum(np.hypot(np.diff(gt[:, 0]), np.diff(gt[:, 1]))))
    return EndPointDrift(
        translation_m=float(np.hypot(e[0], e[1])), yaw_rad=float(abs(e[2])), path_length_m=length
    )
