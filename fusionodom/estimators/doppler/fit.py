"""Robust fit of the body velocity to radial velocities: RANSAC, then Cauchy IRLS.

For a static world and a sensor at the body origin, every radial measurement obeys

    u(α) = v_x cos α + v_y sin α,

(``α`` clockwise from forward, ``(v_x, v_y)`` the body velocity, x forward, y right).
Moving objects and bad correlation peaks are outliers. As in Lisus et al. (2024):

1. RANSAC: fit the model exactly through random pairs of measurements; keep the
   hypothesis with the most measurements within ``ransac_threshold_m_s``;
2. Cauchy-weighted iteratively reweighted least squares from the RANSAC inliers,
   weights ``w = 1 / (1 + (r / c)²)`` with ``c = cauchy_scale_m_s``.

The covariance is ``σ̂² (Aᵀ W A)⁻¹`` with ``σ̂² = Σ w r² / (Σ w − 2)``, multiplied by
``correlation_factor``. Neighbouring pairs share a row, so their errors could be
correlated and the effective number of measurements smaller; measured, they are not
enough to matter: with a factor of 2 the interval t_x had NEES 0.27–0.55 on four
simulated routes (too cautious), with the default 1 it has 0.5–1.1
(``benchmarks/calibration_nees.py``, 20 s, seed 3; ``docs/results.md``). The random
pairs come from a seeded generator: the fit is deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fusionodom.errors import CheckedSettings, setting

__all__ = ["FitSettings", "VelocityFit", "fit_body_velocity", "moving_object_guard"]


@dataclass(frozen=True, kw_only=True)
class FitSettings(CheckedSettings):
    """Settings of the robust velocity fit.

    Attributes:
        ransac_iterations: number of 2-point hypotheses.
        ransac_threshold_m_s: inlier threshold (m/s).
        cauchy_scale_m_s: Cauchy scale ``c`` (m/s).
        irls_iterations: reweighting iterations.
        min_measurements: fewer inliers make the fit degenerate (invalid).
        max_condition: largest condition number of ``Aᵀ W A`` accepted (azimuth coverage).
        correlation_factor: covariance inflation for correlated neighbouring pairs
            (1: none; the module docstring says why).
        seed: RANSAC random seed.
        moving_guard_deg: also set aside the RANSAC inliers within this many degrees
            of azimuth of a moving object, i.e. of a run of at least
            ``moving_min_run`` consecutive outliers (0: off; default 4°, chosen on
            development logs). A moving
            object's rows are outliers, but the rows at its edges mix its return with
            the static scene's and read a radial velocity between the two, inside the
            inlier threshold: a chase car 14 m behind pulls the wall's U-turns low
            (``docs/estimators.md``, Doppler section).
        moving_min_run: consecutive outliers (in azimuth order) that count as a moving
            object for ``moving_guard_deg``.
    """

    ransac_iterations: int = setting(100, above=0, integer=True)
    ransac_threshold_m_s: float = setting(1.0, above=0)
    cauchy_scale_m_s: float = setting(0.8, above=0)
    irls_iterations: int = 10
    min_measurements: int = setting(20, at_least=3, integer=True)
    max_condition: float = 1e4
    correlation_factor: float = setting(1.0, at_least=1)
    seed: int = 0
    moving_guard_deg: float = setting(4.0, at_least=0, note="0: off")
    moving_min_run: int = setting(3, above=0, integer=True)


@dataclass(frozen=True, eq=False)
class VelocityFit:
    """The body velocity of one scan.

    Attributes:
        valid: whether the fit is usable; ``reason`` says why not.
        v: ``(2,)`` body velocity ``(v_x, v_y)`` (m/s), x forward, y right.
        cov: ``(2, 2)`` covariance (m²/s²).
        time_us: time the velocity is attributed to: the weight-averaged mean time of
            the measurements used (µs, float).
        inliers: number of RANSAC inliers.
        measurements: number of measurements offered.
        residual_rms: weighted RMS residual (m/s).
        weights: ``(M,)`` final Cauchy weights (0 for RANSAC outliers).
        reason: empty when valid.
    """

    valid: bool
    v: NDArray[np.float64]
    cov: NDArray[np.float64]
    time_us: float
    inliers: int
    measurements: int
    residual_rms: float
    weights: NDArray[np.float64]
    reason: str = ""


def _invalid(reason: str, m: int) -> VelocityFit:
    return VelocityFit(
        False, np.zeros(2), np.eye(2), float("nan"), 0, m, float("nan"), np.zeros(m), reason
    )


def _wls(a: NDArray, u: NDArray, w: NDArray) -> tuple[NDArray, NDArray]:
    """Weighted least squares ``argmin Σ w (u − A v)²`` and its normal matrix."""
    aw = a * w[:, None]
    n = aw.T @ a
    return np.linalg.solve(n, aw.T @ u), n


def moving_object_guard(
    azimuth: NDArray[np.float64], outlier: NDArray[np.bool_], guard_rad: float, min_run: int
) -> NDArray[np.bool_]:
    """Measurements within ``guard_rad`` of a run of ``min_run`` consecutive outliers.

    The runs are taken in azimuth order around the full circle (a run may wrap through
    0); a single outlier (a bad correlation peak) is no run. Returns a boolean mask in
    the measurements' own order; the run's members themselves are in it too.
    """
    m = azimuth.size
    if m == 0:
        return np.zeros(0, bool)
    order = np.argsort(np.mod(azimuth, 2 * np.pi), kind="stable")
    az = np.mod(azimuth[order], 2 * np.pi)
    out = outlier[order]
    # Run lengths of consecutive outliers, wrapping: start the walk after an inlier.
    if out.all():
        return np.ones(m, bool)
    shift = int(np.flatnonzero(~out)[0]) + 1
    rolled = np.roll(out, -shift)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], rolled.astype(np.int8), [0]])))
    starts, stops = edges[::2], edges[1::2]
    in_run = np.zeros(m, bool)
    for a, b in zip(starts, stops, strict=True):
        if b - a >= min_run:
            in_run[a:b] = True
    in_run = np.roll(in_run, shift)
    run_az = az[in_run]
    if run_az.size == 0:
        return np.zeros(m, bool)
    # Angular distance of every measurement to its nearest run member.
    d = np.abs(az[:, None] - run_az[None, :])
    d = np.minimum(d, 2 * np.pi - d).min(axis=1)
    near = d <= guard_rad + 1e-9  # a measurement exactly guard_rad away is in
    mask = np.zeros(m, bool)
    mask[order] = near
    return mask


def fit_body_velocity(
    azimuth: NDArray[np.float64],
    u: NDArray[np.float64],
    time_us: NDArray[np.float64],
    settings: FitSettings,
) -> VelocityFit:
    """Fit ``u = v_x cos α + v_y sin α`` robustly (see the module docstring)."""
    m = int(u.size)
    if m < settings.min_measurements:
        return _invalid(f"only {m} radial measurements (need {settings.min_measurements})", m)
    a = np.stack([np.cos(azimuth), np.sin(azimuth)], axis=1)
    rng = np.random.default_rng(settings.seed)
    k = settings.ransac_iterations
    i = rng.integers(0, m, k)
    j = (i + rng.integers(1, m, k)) % m  # a second, different measurement
    # Solve the 2 × 2 systems of all hypotheses at once (Cramer's rule).
    a1, a2 = a[i], a[j]
    det = a1[:, 0] * a2[:, 1] - a1[:, 1] * a2[:, 0]
    good = np.abs(det) > 0.05  # the two azimuths must be at least ~3° apart
    if not np.any(good):
        return _invalid("radial measurements cover too narrow a range of azimuths", m)
    sd = np.where(good, det, 1.0)
    vx = (u[i] * a2[:, 1] - u[j] * a1[:, 1]) / sd
    vy = (a1[:, 0] * u[j] - a2[:, 0] * u[i]) / sd
    hyp = np.stack([vx, vy], axis=1)[good]
    res = np.abs(u[None, :] - hyp @ a.T)  # (k, m)
    inl = res < settings.ransac_threshold_m_s
    counts = inl.sum(1)
    score = np.where(inl, res, settings.ransac_threshold_m_s).sum(1)  # MSAC tie-break
    best = np.lexsort((score, -counts))[0]
    inliers = inl[best]
    if settings.moving_guard_deg > 0:
        inliers = inliers & ~moving_object_guard(
            azimuth, ~inliers, np.radians(settings.moving_guard_deg), settings.moving_min_run
        )
    n_in = int(inliers.sum())
    if n_in < settings.min_measurements:
        return _invalid(f"only {n_in} RANSAC inliers (need {settings.min_measurements})", m)
    w = inliers.astype(np.float64)
    try:
        v, normal = _wls(a, u, w)
        c = settings.cauchy_scale_m_s
        for _ in range(settings.irls_iterations):
            r = u - a @ v
            w = np.where(inliers, 1.0 / (1.0 + (r / c) ** 2), 0.0)
            v_new, normal = _wls(a, u, w)
            done = np.max(np.abs(v_new - v)) < 1e-6
            v = v_new
            if done:
                break
    except np.linalg.LinAlgError:
        return _invalid("the velocity fit is singular (azimuth coverage)", m)
    cond = np.linalg.cond(normal)
    if not np.isfinite(cond) or cond > settings.max_condition:
        return _invalid(f"the velocity fit is ill-conditioned (condition {cond:.3g})", m)
    r = u - a @ v
    sw = float(w.sum())
    sigma2 = float(np.sum(w * r * r) / max(sw - 2.0, 1.0))
    cov = settings.correlation_factor * sigma2 * np.linalg.inv(normal)
    cov = 0.5 * (cov + cov.T) + np.eye(2) * 1e-12
    t = float(np.sum(w * time_us) / sw)
    return VelocityFit(
        valid=True,
        v=v,
        cov=cov,
        time_us=t,
        inliers=n_in,
        measurements=m,
        residual_rms=float(np.sqrt(np.sum(w * r * r) / sw)),
        weights=w,
    )
