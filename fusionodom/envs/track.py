"""``EpisodeTrack``: the agent's and the ground truth's trajectories over one episode.

Both are integrated in the frame of the episode's first scan (``docs/conventions.md``):
``T_{s,k} = T_{s,k−1} ∘ T_{k−1,k}``. The running drift reported in ``info`` is the
end-point translational drift as a percentage of the ground-truth path length so far,

    drift = 100 · ‖t(T̂_{s,k}) − t(T_{s,k})‖ / Σ_j ‖t(T_{j−1,j})‖,

the quantity the KITTI translational error averages over 100–800 m segments; it is
defined once the ground-truth path is longer than zero, and only while every scored
step had ground truth (a gap breaks the comparison for the rest of the episode).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.geometry import compose

__all__ = ["EpisodeTrack"]


class EpisodeTrack:
    """Integrates the agent's answers and the ground truth of one episode."""

    def __init__(self) -> None:
        self.agent: list[NDArray[np.float64]] = [np.zeros(3)]
        self.ground_truth: list[NDArray[np.float64]] | None = [np.zeros(3)]
        self.gt_path_length_m = 0.0

    def add(self, pose: ArrayLike, gt: ArrayLike | None) -> None:
        """Append one scored step: the answered relative pose and its ground truth (or None)."""
        self.agent.append(compose(self.agent[-1], pose))
        if gt is None:
            self.ground_truth = None
        elif self.ground_truth is not None:
            g = np.asarray(gt, dtype=np.float64)
            self.ground_truth.append(compose(self.ground_truth[-1], g))
            self.gt_path_length_m += float(np.hypot(g[0], g[1]))

    @property
    def agent_pose(self) -> NDArray[np.float64]:
        """``(3,)`` the agent's pose of the latest scored scan in the first scan's frame."""
        return self.agent[-1].copy()

    @property
    def gt_pose(self) -> NDArray[np.float64] | None:
        """``(3,)`` the true pose of the latest scored scan, or ``None`` after a gap."""
        return None if self.ground_truth is None else self.ground_truth[-1].copy()

    @property
    def drift_pct(self) -> float | None:
        """The running end-point drift (%), or ``None`` when it is not defined."""
        if self.ground_truth is None or not self.gt_path_length_m > 0:
            return None
        d = self.agent[-1][:2] - self.ground_truth[-1][:2]
        return 100.0 * float(np.hypot(d[0], d[1])) / self.gt_path_length_m
