"""The replay environment's ``rgb_array`` frame: a Cartesian scan with trajectories.

The scan is drawn as ``CartesianGeometry`` images are (forward up the page, right to
the right, sensor in the centre). The trajectories, integrated in the episode's first
scan frame, are re-expressed in the current scan's frame through an *anchor*: the
current scan's true pose when known, so the ground-truth trajectory ends at the sensor
and the agent's ends where the agent believes it is (the gap is its drift); otherwise
the agent's own latest pose.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.geometry import compose, inverse
from fusionodom.radar import CartesianGeometry

__all__ = ["GT_COLOUR", "AGENT_COLOUR", "render_frame"]

GT_COLOUR = (40, 220, 40)  # RGB
AGENT_COLOUR = (255, 60, 60)


def _pixels(poses: NDArray[np.float64], geometry: CartesianGeometry) -> NDArray[np.int32]:
    """``(N, 1, 2)`` integer (col, row) points for ``cv2.polylines`` (4-bit sub-pixel)."""
    row = geometry.centre - poses[:, 0] / geometry.resolution
    col = geometry.centre + poses[:, 1] / geometry.resolution
    pts = np.stack([col, row], axis=-1) * 16.0
    # Far-away points would overflow int32 in cv2; they are off-image anyway.
    pts = np.clip(pts, -(2**24), 2**24)
    return np.rint(pts).astype(np.int32).reshape(-1, 1, 2)


def render_frame(
    image: ArrayLike,
    geometry: CartesianGeometry,
    anchor: ArrayLike,
    agent: ArrayLike,
    ground_truth: ArrayLike | None,
    text: str = "",
) -> NDArray[np.uint8]:
    """Draw one frame.

    Args:
        image: ``(S, S)`` Cartesian scan, float in [0, 1].
        geometry: the image's geometry.
        anchor: ``(3,)`` pose of the current scan in the episode's first scan frame.
        agent: ``(N, 3)`` the agent's poses in the first scan frame.
        ground_truth: ``(M, 3)`` true poses in the first scan frame, or ``None``.
        text: a caption for the top-left corner.

    Returns:
        ``(S, S, 3)`` uint8 RGB image.
    """
    img = np.asarray(image, dtype=np.float32)
    gray = np.rint(np.clip(img, 0.0, 1.0) * 255.0).astype(np.uint8)
    frame = np.ascontiguousarray(np.repeat(gray[:, :, None], 3, axis=2))
    to_current = inverse(np.asarray(anchor, dtype=np.float64))
    thickness = max(1, geometry.size // 256)
    # Ground truth first and wider, so the agent's line stays visible on top of it.
    for poses, colour, width in (
        (ground_truth, GT_COLOUR, 3 * thickness),
        (agent, AGENT_COLOUR, thickness),
    ):
        if poses is None:
            continue
        p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        if p.shape[0] == 0:
            continue
        pts = _pixels(compose(to_current, p), geometry)
        if pts.shape[0] >= 2:
            cv2.polylines(
                frame,
                [pts],
                isClosed=False,
                color=colour,
                thickness=width,
                lineType=cv2.LINE_AA,
                shift=4,
            )
        cv2.circle(
            frame,
            tuple(int(v) for v in pts[-1, 0]),
            2 * thickness * 16,
            colour,
            thickness,
            cv2.LINE_AA,
            shift=4,
        )
    if text:
        scale = max(0.3, geometry.size / 800.0)
        cv2.putText(
            frame,
            text,
            (4, int(14 * scale / 0.4)),
            cv2.FONT_HERSHEY_SIMPLEX,
            scale,
            (255, 255, 255),
            1,
            cv2.LINE_AA,
        )
    return frame
