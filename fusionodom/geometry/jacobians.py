"""First-order covariance propagation through the SE(2) exp/log maps.

A relative pose ``p = (t_x, t_y, θ)`` over ``dt`` seconds corresponds to the constant
body twist ``ξ = log(p) / dt = (v_x, v_y, ω)`` (:func:`fusionodom.geometry.log`), and
back, ``p = exp(ξ dt)``. Covariances go through the Jacobians of these maps with
respect to the *parameters* ``(t_x, t_y, θ)`` and ``(ρ_x, ρ_y, θ)``:
``Σ_ξ = J_log Σ_p J_logᵀ / dt²`` and ``Σ_p = J_exp (Σ_ξ dt²) J_expᵀ``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.geometry.se2 import SERIES_ANGLE

__all__ = ["log_jacobian", "exp_jacobian"]



def log_jacobian(pose: ArrayLike) -> NDArray[np.float64]:
    """``(3, 3)`` Jacobian of ``log(x, y, θ)`` with respect to ``(x, y, θ)``.

    With ``α(θ) = (θ/2) cot(θ/2)``, ``log = (α x + θ y / 2, −θ x / 2 + α y, θ)``, so

        J = [[α, θ/2, α' x + y/2], [−θ/2, α, −x/2 + α' y], [0, 0, 1]],

    ``α' = cot(θ/2)/2 − θ / (4 sin²(θ/2))`` (series ``−θ/6 − θ³/180 − θ⁵/5040``).
    """
    x, y, t = (float(v) for v in np.asarray(pose, dtype=np.float64))
    if abs(t) < SERIES_ANGLE:
        t2 = t * t
        alpha = 1.0 - t2 / 12.0 - t2 * t2 / 720.0
        d_alpha = -t / 6.0 - t * t2 / 180.0 - t * t2 * t2 / 5040.0
    else:
        h = 0.5 * t
        alpha = h * np.cos(h) / np.sin(h)
        d_alpha = 0.5 * np.cos(h) / np.sin(h) - 0.25 * t / np.sin(h) ** 2
    return np.array(
        [
            [alpha, 0.5 * t, d_alpha * x + 0.5 * y],
            [-0.5 * t, alpha, -0.5 * x + d_alpha * y],
            [0.0, 0.0, 1.0],
        ]
    )


def exp_jacobian(twist: ArrayLike) -> NDArray[np.float64]:
    """``(3, 3)`` Jacobian of ``exp(ρ_x, ρ_y, θ)`` with respect to ``(ρ_x, ρ_y, θ)``.

    With ``A = sin θ / θ`` and ``B = (1 − cos θ) / θ``, ``exp = (A ρ_x − B ρ_y,
    B ρ_x + A ρ_y, θ)``, so

        J = [[A, −B, A' ρ_x − B' ρ_y], [B, A, B' ρ_x + A' ρ_y], [0, 0, 1]],

    ``A' = (θ cos θ − sin θ) / θ²``, ``B' = (θ sin θ − 1 + cos θ) / θ²``.
    """
    rx, ry, t = (float(v) for v in np.asarray(twist, dtype=np.float64))
    t2 = t * t
    if abs(t) < SERIES_ANGLE:
        a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0
        b = t / 2.0 - t * t2 / 24.0 + t * t2 * t2 / 720.0
        da = -t / 3.0 + t * t2 / 30.0 - t * t2 * t2 / 840.0
        db = 0.5 - t2 / 8.0 + t2 * t2 / 144.0
    else:
        s, c = np.sin(t), np.cos(t)
        a, b = s / t, (1.0 - c) / t
        da = (t * c - s) / t2
        db = (t * s - 1.0 + c) / t2
    return np.array(
        [
            [a, -b, da * rx - db * ry],
            [b, a, db * rx + da * ry],
            [0.0, 0.0, 1.0],
        ]
    )
