"""The replay environment's action: a normalised relative pose, and its checks.

The agent answers each step with the pose ``(t_x, t_y, θ)`` of the *current* scan (the
one in the observation it was just given) in the *previous* scan's frame
(``docs/conventions.md``). Gymnasium recommends normalised Box actions, so the action
is that pose divided component-wise by a fixed scale::

    action = (t_x / s_t, t_y / s_t, θ / s_θ),    pose = action ⊙ (s_t, s_t, s_θ)

with ``s_t`` in metres and ``s_θ`` in radians. The action space is ``[-1, 1]³`` in
float64 (so a pipeline's float64 pose survives the round trip to within one rounding
step). Actions outside the box are accepted and not clipped: the box says what a
sensible answer looks like, not what the environment allows. What the environment
allows is ``|action| <= MAX_ABS_ACTION`` (1000 times the box) per component: a larger
answer stands for no physical motion between two scans, and scaled up it would make
the reward −inf and the drift NaN for the rest of the episode, so it is refused with
:class:`InvalidActionError` before the episode's state changes.
"""

from __future__ import annotations

import gymnasium
import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.errors import ConfigError, FusionOdomError, check_positive

__all__ = [
    "InvalidActionError",
    "MAX_ABS_ACTION",
    "action_space",
    "action_scale",
    "decode_action",
    "encode_pose",
]

#: The largest accepted |component| of a normalised action (the box is ±1).
MAX_ABS_ACTION = 1000.0


class InvalidActionError(FusionOdomError, gymnasium.error.InvalidAction, ValueError):
    """An action that is not a finite ``(3,)`` array.

    It is both a :class:`~fusionodom.errors.FusionOdomError` and Gymnasium's own
    :class:`gymnasium.error.InvalidAction` (and a ``ValueError``), so either family
    of ``except`` clauses catches it.
    """


def action_scale(max_translation_m: float, max_rotation_rad: float) -> NDArray[np.float64]:
    """The ``(3,)`` scale ``(s_t, s_t, s_θ)`` mapping a normalised action to a pose.

    Args:
        max_translation_m: translation per scan (m) that an action of 1 stands for.
        max_rotation_rad: rotation per scan (rad) that an action of 1 stands for.
    """
    check_positive("max_translation_m", max_translation_m)
    check_positive("max_rotation_rad", max_rotation_rad)
    return np.array([max_translation_m, max_translation_m, max_rotation_rad], dtype=np.float64)


def action_space() -> gymnasium.spaces.Box:
    """The normalised action space ``Box(-1, 1, (3,), float64)``."""
    return gymnasium.spaces.Box(low=-1.0, high=1.0, shape=(3,), dtype=np.float64)


def decode_action(action: ArrayLike, scale: NDArray[np.float64]) -> NDArray[np.float64]:
    """Check a normalised action and return the ``(3,)`` pose it stands for (m, m, rad).

    Raises:
        InvalidActionError: the action does not hold exactly 3 finite numbers, or one
            exceeds :data:`MAX_ABS_ACTION`.
    """
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidActionError(
            f"action must be 3 numbers (t_x, t_y, theta), normalised by {scale.tolist()}; "
            f"got {action!r} ({exc})"
        ) from None
    if a.shape != (3,):
        raise InvalidActionError(
            f"action must have shape (3,) = (t_x, t_y, theta) normalised by {scale.tolist()}, "
            f"got shape {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise InvalidActionError(
            f"action {a.tolist()} is not finite; answer with a finite pose (use 0 for "
            "a component you cannot estimate)"
        )
    if np.any(np.abs(a) > MAX_ABS_ACTION):
        raise InvalidActionError(
            f"action {a.tolist()} exceeds ±{MAX_ABS_ACTION:g} (the action space is [-1, 1], "
            f"1 standing for {scale.tolist()}): no vehicle moves that far between two scans"
        )
    return a * scale


def encode_pose(pose: ArrayLike, scale: NDArray[np.float64]) -> NDArray[np.float64]:
    """The normalised action that stands for ``pose`` (inverse of :func:`decode_action`)."""
    p = np.asarray(pose, dtype=np.float64)
    if p.shape != (3,):
        raise ConfigError(f"pose must have shape (3,) = (t_x, t_y, theta), got {p.shape}")
    return p / scale
