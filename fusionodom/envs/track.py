"""``EpisodeTrack``: the agent's and the true trajectory of an episode, and their drift.

Both trajectories are integrated in the frame of the episode's first scan
(``docs/conventions.md``): ``T_{s,k} = T_{s,k−1} ∘ T_{k−1,k}``.

The running drift is the KITTI translational error (and rotational error) of the
trajectory so far, exactly as :func:`fusionodom.metrics.segment_errors` defines it
(segments of 100, …, 800 m along the ground-truth path starting at every frame,
``E = (T_gt,f⁻¹ T_gt,l)⁻¹ ∘ (T_est,f⁻¹ T_est,l)``, ``‖t(E)‖ / L`` and ``|θ(E)| / L``
averaged over all segments), computed incrementally: a segment (f, L) ends at the
first frame ``l`` with ``dist[l] > dist[f] + L``, so frame k completes exactly the
segments with ``dist[k−1] ≤ dist[f] + L < dist[k]``; each step adds only those. Until
the first segment completes, the value is the metrics module's whole-trajectory
fallback: ``‖t(E)‖ / path length`` over the episode so far (end-point drift per
distance). The drift is defined only while every scored step had ground truth; a gap
ends the comparison for the rest of the episode.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.geometry import between, compose
from fusionodom.metrics import DEFAULT_SEGMENT_LENGTHS_M

__all__ = ["EpisodeTrack"]


class EpisodeTrack:
    """Integrates the agent's answers and the ground truth of one episode.

    Poses are kept in arrays that grow by doubling, so a step costs O(1) plus the
    segments it completes, however long the episode.

    Args:
        has_ground_truth: whether ground truth can come at all (``False``: the true
            trajectory and the drift are unknown from the start).
        segment_lengths_m: the KITTI segment lengths (m).
    """

    def __init__(
        self,
        *,
        has_ground_truth: bool = True,
        segment_lengths_m: Sequence[float] = DEFAULT_SEGMENT_LENGTHS_M,
    ) -> None:
        self.lengths = np.asarray(tuple(segment_lengths_m), dtype=np.float64)
        self._agent = np.zeros((64, 3))
        self._gt = np.zeros((64, 3))
        self._dist = np.zeros(64)  # GT distance travelled up to each frame (m)
        self._n = 1  # frames so far (frame 0 is the origin)
        self._gt_ok = bool(has_ground_truth)
        self._segments = 0
        self._t_sum = 0.0  # Σ ‖t(E)‖ / L over completed segments (m/m)
        self._r_sum = 0.0  # Σ |θ(E)| / L (rad/m)

    def _grow(self) -> None:
        if self._n < self._agent.shape[0]:
            return
        cap = 2 * self._agent.shape[0]
        for name in ("_agent", "_gt", "_dist"):
            old = getattr(self, name)
            new = np.zeros((cap, *old.shape[1:]))
            new[: self._n] = old[: self._n]
            setattr(self, name, new)

    def add(self, pose: ArrayLike, gt: ArrayLike | None) -> None:
        """Append one scored step: the answered relative pose and its ground truth (or None)."""
        self._grow()
        k = self._n
        self._agent[k] = compose(self._agent[k - 1], pose)
        if gt is None:
            self._gt_ok = False
        elif self._gt_ok:
            g = np.asarray(gt, dtype=np.float64)
            self._gt[k] = compose(self._gt[k - 1], g)
            self._dist[k] = self._dist[k - 1] + float(np.hypot(g[0], g[1]))
        self._n += 1
        if self._gt_ok:
            self._complete_segments(k)

    def _complete_segments(self, k: int) -> None:
        dist = self._dist[: k + 1]
        lo = np.searchsorted(dist, dist[k - 1] - self.lengths, side="left")
        hi = np.searchsorted(dist, dist[k] - self.lengths, side="left")
        counts = hi - lo
        if not np.any(counts > 0):
            return
        firsts = np.concatenate([np.arange(a, b) for a, b in zip(lo, hi, strict=True)])
        norms = np.repeat(self.lengths, counts)
        gt, est = self._gt, self._agent
        err = between(between(gt[firsts], gt[k]), between(est[firsts], est[k]))
        self._segments += int(firsts.size)
        self._t_sum += float(np.sum(np.hypot(err[:, 0], err[:, 1]) / norms))
        self._r_sum += float(np.sum(np.abs(err[:, 2]) / norms))

    @property
    def agent(self) -> NDArray[np.float64]:
        """``(N, 3)`` the agent's poses so far in the first scan's frame (a copy)."""
        return self._agent[: self._n].copy()

    @property
    def ground_truth(self) -> NDArray[np.float64] | None:
        """``(N, 3)`` the true poses so far (a copy), or ``None`` after a gap."""
        return self._gt[: self._n].copy() if self._gt_ok else None

    @property
    def agent_pose(self) -> NDArray[np.float64]:
        """``(3,)`` the agent's pose of the latest scored scan in the first scan's frame."""
        return self._agent[self._n - 1].copy()

    @property
    def gt_pose(self) -> NDArray[np.float64] | None:
        """``(3,)`` the true pose of the latest scored scan, or ``None`` after a gap."""
        return self._gt[self._n - 1].copy() if self._gt_ok else None

    @property
    def gt_path_length_m(self) -> float:
        """Ground-truth distance travelled so far (m)."""
        return float(self._dist[self._n - 1])

    @property
    def segments(self) -> int:
        """KITTI segments completed so far (0: the drift is the whole-episode fallback)."""
        return self._segments

    def drift(self) -> tuple[float, float] | None:
        """``(translation %, rotation °/km)`` running KITTI drift, or ``None`` if undefined.

        Undefined after a ground-truth gap, or while the ground truth has not moved.
        """
        if not self._gt_ok:
            return None
        if self._segments:
            t, r = self._t_sum / self._segments, self._r_sum / self._segments
        else:
            length = self.gt_path_length_m
            if not length > 0:
                return None
            k = self._n - 1
            e = between(between(self._gt[0], self._gt[k]), between(self._agent[0], self._agent[k]))
            t, r = float(np.hypot(e[0], e[1])) / length, abs(float(e[2])) / length
        return 100.0 * t, float(np.degrees(r)) * 1000.0
