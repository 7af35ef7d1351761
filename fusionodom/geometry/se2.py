"""Vectorised SE(2) helpers.

A pose is an array ``(..., 3)`` holding ``(x, y, theta)`` in metres and radians in
the Oxford/Navtech frame: x forward, y right, z down, so a positive ``theta`` is a
clockwise turn seen from above. Because (x, y, z-down) is right-handed, the algebra
is the ordinary one: a pose ``T_ab = (x, y, theta)`` maps a point ``p_b`` expressed
in frame b into frame a as ``p_a = R(theta) @ p_b + (x, y)`` with
``R(theta) = [[cos, -sin], [sin, cos]]``.

A *relative pose* between scans k-1 and k is ``T_{k-1,k}``: the pose of the later
scan expressed in the earlier scan's frame. Integrating them gives ``T_{0,k}``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.errors import ConfigError

__all__ = [
    "wrap_angle",
    "compose",
    "inverse",
    "between",
    "integrate",
    "relative_poses",
    "to_matrix",
    "from_matrix",
    "transform_points",
    "exp",
    "log",
]


def _as_poses(p: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = np.asarray(p, dtype=np.float64)
    if arr.shape[-1:] != (3,):
        raise ConfigError(f"{name} must have shape (..., 3) = (x, y, theta); got {arr.shape}")
    return arr


def wrap_angle(theta: ArrayLike) -> NDArray[np.float64]:
    """Wrap angles (rad) to ``[-pi, pi)``."""
    t = np.asarray(theta, dtype=np.float64)
    return (t + np.pi) % (2.0 * np.pi) - np.pi


def compose(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Return ``a ∘ b``: with ``a = T_ij`` and ``b = T_jk``, the pose ``T_ik``.

    Broadcasts over leading dimensions.
    """
    a = _as_poses(a, "a")
    b = _as_poses(b, "b")
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = a[..., 0] + c * b[..., 0] - s * b[..., 1]
    y = a[..., 1] + s * b[..., 0] + c * b[..., 1]
    t = wrap_angle(a[..., 2] + b[..., 2])
    return np.stack(np.broadcast_arrays(x, y, t), axis=-1)


def inverse(a: ArrayLike) -> NDArray[np.float64]:
    """Return ``a⁻¹``: with ``a = T_ij``, the pose ``T_ji``."""
    a = _as_poses(a, "a")
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = -(c * a[..., 0] + s * a[..., 1])
    y = -(-s * a[..., 0] + c * a[..., 1])
    return np.stack([x, y, wrap_angle(-a[..., 2])], axis=-1)


def between(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Return ``a⁻¹ ∘ b``: with ``a = T_wi`` and ``b = T_wj``, the relative pose ``T_ij``."""
    return compose(inverse(a), b)


def integrate(relative: ArrayLike, start: ArrayLike | None = None) -> NDArray[np.float64]:
    """Chain relative poses ``T_{k-1,k}`` (shape ``(N, 3)``) into absolute poses.

    Args:
        relative: ``(N, 3)`` relative poses, each the later scan in the earlier one's frame.
        start: pose of the first scan in the world frame; identity by default.

    Returns:
        ``(N + 1, 3)`` poses ``T_{w,0} … T_{w,N}``; row 0 is ``start``.

    """
    rel = _as_poses(relative, "relative").reshape(-1, 3)
    out = np.empty((rel.shape[0] + 1, 3))
    out[0] = np.zeros(3) if start is None else _as_poses(start, "start")
    # Sequential by nature: each pose depends on the previous one.
    for k in range(rel.shape[0]):
        out[k + 1] = compose(out[k], rel[k])
    return out


def relative_poses(absolute: ArrayLike) -> NDArray[np.float64]:
    """Inverse of :func:`integrate`: ``(N + 1, 3)`` absolute poses → ``(N, 3)`` relative poses."""
    p = _as_poses(absolute, "absolute").reshape(-1, 3)
    return between(p[:-1], p[1:])


def to_matrix(a: ArrayLike) -> NDArray[np.float64]:
    """Return the homogeneous ``(..., 3, 3)`` matrix of poses ``(..., 3)``."""
    a = _as_poses(a, "a")
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    m = np.zeros(a.shape[:-1] + (3, 3))
    m[..., 0, 0] = c
    m[..., 0, 1] = -s
    m[..., 1, 0] = s
    m[..., 1, 1] = c
    m[..., 0, 2] = a[..., 0]
    m[..., 1, 2] = a[..., 1]
    m[..., 2, 2] = 1.0
    return m


def from_matrix(m: ArrayLike) -> NDArray[np.float64]:
    """Return poses ``(..., 3)`` from homogeneous ``(..., 3, 3)`` matrices."""
    m = np.asarray(m, dtype=np.float64)
    if m.shape[-2:] != (3, 3):
        raise ConfigError(f"expected (..., 3, 3) matrices, got {m.shape}")
    theta = np.arctan2(m[..., 1, 0], m[..., 0, 0])
    return np.stack([m[..., 0, 2], m[..., 1, 2], wrap_angle(theta)], axis=-1)


def transform_points(pose: ArrayLike, points: ArrayLike) -> NDArray[np.float64]:
    """Map points ``(..., 2)`` from frame b into frame a, given ``pose = T_ab``."""
    pose = _as_poses(pose, "pose")
    pts = np.asarray(points, dtype=np.float64)
    # Leading dimensions broadcast: one pose (3,) maps many points (N, 2); (N, 3) maps (N, 2).
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    x = pose[..., 0] + c * pts[..., 0] - s * pts[..., 1]
    y = pose[..., 1] + s * pts[..., 0] + c * pts[..., 1]
    return np.stack([x, y], axis=-1)


#: Below this |θ| (rad) the SE(2) maps and their Jacobians (:mod:`.jacobians`) use Taylor
#: series: the closed forms divide by θ, and the Jacobians' subtract nearly equal numbers
#: (relative error ~ eps / θ²). The series run to θ⁴ (θ⁵), so their truncation error
#: at the cut-off, ~θ⁶ / 5040 ≈ 2e-16, is below round-off.
SERIES_ANGLE = 1e-2


def exp(twist: ArrayLike) -> NDArray[np.float64]:
    """SE(2) exponential: the pose reached by a constant body twist applied for unit time.

    ``twist = (ρ_x, ρ_y, θ)`` (m, m, rad) is a body velocity ``(v_x, v_y, ω)`` times a
    duration. The result is ``(V(θ) ρ, θ)`` with
    ``V(θ) = [[sin θ, −(1 − cos θ)], [1 − cos θ, sin θ]] / θ`` (``V(0) = I``): the
    vehicle moves on a circular arc of curvature ``θ / |ρ|``. Broadcasts over leading
    dimensions; the angle is wrapped to ``[-π, π)``.

    Args:
        twist: ``(..., 3)`` twists.

    Returns:
        ``(..., 3)`` poses ``(x, y, θ)``.

    """
    w = _as_poses(twist, "twist")
    t = w[..., 2]
    a, b = _v_coefficients(t)
    x = a * w[..., 0] - b * w[..., 1]
    y = b * w[..., 0] + a * w[..., 1]
    return np.stack([x, y, wrap_angle(t)], axis=-1)


def log(pose: ArrayLike) -> NDArray[np.float64]:
    """SE(2) logarithm, the inverse of :func:`exp` for angles in ``[-π, π)``.

    Returns the twist ``(ρ, θ)`` with ``ρ = V(θ)⁻¹ (x, y)``, where
    ``V(θ)⁻¹ = [[α, θ/2], [−θ/2, α]]`` and ``α = (θ/2) cot(θ/2)`` (``α → 1`` as
    ``θ → 0``). Divided by a duration it is the constant body velocity
    ``(v_x, v_y, ω)`` that moves the earlier frame onto the later one.

    Args:
        pose: ``(..., 3)`` poses ``(x, y, θ)``; θ is wrapped first.

    Returns:
        ``(..., 3)`` twists ``(ρ_x, ρ_y, θ)`` (m, m, rad).

    """
    p = _as_poses(pose, "pose")
    t = wrap_angle(p[..., 2])
    alpha = _half_cot(t)
    half = 0.5 * t
    rx = alpha * p[..., 0] + half * p[..., 1]
    ry = -half * p[..., 0] + alpha * p[..., 1]
    return np.stack([rx, ry, t], axis=-1)


def _v_coefficients(t: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(sin θ / θ, (1 − cos θ) / θ)``, by series near zero."""
    small = np.abs(t) < SERIES_ANGLE
    safe = np.where(small, 1.0, t)
    t2 = t * t
    a = np.where(small, 1.0 - t2 / 6.0 + t2 * t2 / 120.0, np.sin(safe) / safe)
    # 1 − cos θ = 2 sin²(θ/2) avoids the cancellation of the direct form at small θ.
    b = np.where(
        small,
        t / 2.0 - t * t2 / 24.0 + t * t2 * t2 / 720.0,
        2.0 * np.sin(0.5 * safe) ** 2 / safe,
    )
    return a, b


def _half_cot(t: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(θ/2) cot(θ/2)``, by series near zero."""
    small = np.abs(t) < SERIES_ANGLE
    half = 0.5 * np.where(small, 1.0, t)
    t2 = t * t
    return np.where(small, 1.0 - t2 / 12.0 - t2 * t2 / 720.0, half * np.cos(half) / np.sin(half))
