"""The replay environment's reward: the negative weighted error of a relative pose.

For an answered pose ``p = (t_x, t_y, θ)`` and the ground truth ``g`` of the same
scan pair (both the current scan in the previous scan's frame), the error is the
SE(2) difference ``e = g⁻¹ ∘ p``. Its translation norm equals ``‖t_p − t_g‖`` and its
angle ``wrap(θ_p − θ_g)``, so the reward is

    r = −(w_t · ‖t_p − t_g‖^q + w_θ · |wrap(θ_p − θ_g)|^q)

with ``q = 1`` (``norm="l1"``, the default: metres and radians) or ``q = 2``
(``norm="squared"``). ``w_t`` is per metre (or m²), ``w_θ`` per radian (or rad²).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.errors import CheckedSettings, setting
from fusionodom.geometry import wrap_angle

__all__ = ["RewardConfig", "NORMS", "pose_error", "reward_of"]

NORMS = ("l1", "squared")


@dataclass(frozen=True, kw_only=True)
class RewardConfig(CheckedSettings):
    """How an answered relative pose is scored against the ground truth.

    Attributes:
        translation_weight: ``w_t``, reward lost per metre (``l1``) or per m²
            (``squared``) of translation error.
        rotation_weight: ``w_θ``, reward lost per radian (or rad²) of rotation error.
            The default 10 makes 0.1 rad (5.7°) cost as much as 1 m.
        norm: ``"l1"`` or ``"squared"`` (see the module docstring).
    """

    option_label: ClassVar[str] = "reward"

    translation_weight: float = setting(1.0, at_least=0)
    rotation_weight: float = setting(10.0, at_least=0)
    norm: str = setting("l1", choices=NORMS)


def pose_error(pose: ArrayLike, ground_truth: ArrayLike) -> NDArray[np.float64]:
    """``(3,)`` error ``(t_x − g_x, t_y − g_y, wrap(θ − g_θ))`` (m, m, rad)."""
    p = np.asarray(pose, dtype=np.float64)
    g = np.asarray(ground_truth, dtype=np.float64)
    e = p - g
    e[..., 2] = wrap_angle(e[..., 2])
    return e


def reward_of(error: ArrayLike, config: RewardConfig) -> float:
    """The reward of a pose error from :func:`pose_error` (always ``<= 0``)."""
    e = np.asarray(error, dtype=np.float64)
    t = float(np.hypot(e[0], e[1]))
    r = abs(float(e[2]))
    if config.norm == "squared":
        t, r = t * t, r * r
    # + 0.0 turns a perfect answer's -0.0 into 0.0.
    return -(config.translation_weight * t + config.rotation_weight * r) + 0.0
