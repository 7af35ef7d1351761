"""From scan velocities to the translation over exactly the interval between two scans.

A scan's Doppler measures the velocity during *its own* sweep: the fitted velocity of
scan k is attributed to ``τ_k``, the mean time of the azimuths it used (mid-sweep).
The relative pose from scan k−1 to scan k covers ``[T_{k−1}, T_k]`` (the scans'
timestamps, i.e. their first azimuths), which scan k−1's sweep covers almost entirely.
The velocity is interpolated linearly between ``(τ_{k−1}, v_{k−1})`` and ``(τ_k, v_k)``;
for a linear ``v(t)`` the integral is exact with the midpoint rule:

    t = ∫_{T_{k−1}}^{T_k} v(t) dt = Δt · [(1 − λ) v_{k−1} + λ v_k],
    Δt = T_k − T_{k−1},   λ = (t_mid − τ_{k−1}) / (τ_k − τ_{k−1}),   t_mid = (T_{k−1} + T_k)/2,

with covariance ``Δt² [(1 − λ)² Σ_{k−1} + λ² Σ_k]`` (independent fits). Using only
the current scan's velocity would cost ``a·Δt²/2`` per frame under acceleration ``a``.

The rotation is not observable from Doppler, so the translation is integrated straight
(no turning within the interval); for yaw rate ω this misplaces the end point sideways
by about ``|v| ω Δt² / 2``.

When only one of the two scans has a usable velocity, it is held constant and the
covariance grows by ``(Δt · a_σ · |t_mid − τ|)²`` per axis for an acceleration
allowance ``a_σ``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fusionodom.core.order import check_scan_order
from fusionodom.estimators.doppler.fit import VelocityFit

__all__ = ["IntervalMotion", "integrate_interval"]


@dataclass(frozen=True, eq=False)
class IntervalMotion:
    """Translation over ``[t0_us, t1_us]`` from Doppler velocities.

    Attributes:
        translation: ``(2,)`` ``(t_x, t_y)`` (m) in the earlier scan's frame.
        cov: ``(2, 2)`` covariance (m²).
        velocity: ``(2,)`` the mean velocity over the interval (m/s).
        dt_s: interval length (s).
        source: ``"both"``, ``"previous"`` or ``"current"``: which fits were used.
        weight_current: λ, the weight of the current scan's velocity.
    """

    translation: NDArray[np.float64]
    cov: NDArray[np.float64]
    velocity: NDArray[np.float64]
    dt_s: float
    source: str
    weight_current: float


def integrate_interval(
    previous: VelocityFit | None,
    current: VelocityFit | None,
    t0_us: int,
    t1_us: int,
    accel_std_m_s2: float = 2.0,
) -> IntervalMotion | None:
    """Translation over ``[t0_us, t1_us]`` (see the module docstring); ``None`` if no fit."""
    check_scan_order(t0_us, t1_us, "integrate_interval")
    dt = (t1_us - t0_us) * 1e-6
    mid = 0.5 * (float(t0_us) + float(t1_us))
    p = previous if previous is not None and previous.valid else None
    c = current if current is not None and current.valid else None
    if p is not None and c is not None and abs(c.time_us - p.time_us) > 1.0:
        lam = (mid - p.time_us) / (c.time_us - p.time_us)
        v = (1.0 - lam) * p.v + lam * c.v
        cov = dt * dt * ((1.0 - lam) ** 2 * p.cov + lam * lam * c.cov)
        return IntervalMotion(v * dt, cov, v, dt, "both", float(lam))
    one = c if c is not None else p
    if one is None:
        return None
    gap = abs(mid - one.time_us) * 1e-6
    cov = dt * dt * (one.cov + np.eye(2) * (accel_std_m_s2 * gap) ** 2)
    return IntervalMotion(
        one.v * dt,
        cov,
        one.v.copy(),
        dt,
        "current" if one is c else "previous",
        1.0 if one is c else 0.0,
    )
