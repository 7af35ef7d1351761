"""Is an estimator's covariance a promise it keeps? NEES and 2σ coverage per axis.

For each frame with a valid estimate and ground truth, the error of each component
``e = μ − t_gt`` (m, m, rad; θ wrapped) is divided by the σ the estimator claimed.
The mean of ``(e / σ)²`` is the normalised estimation error squared (NEES) of that
axis: 1 when the claimed variance is the true one, above 1 when the estimator is
over-confident, below when it is too cautious. The fraction of frames with
``|e| ≤ 2σ`` is 0.954 for a calibrated Gaussian. A component the estimator reports as
unobserved (variance ≥ ``UNOBSERVED_THRESHOLD``, e.g. θ from Doppler) is not scored.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike

from fusionodom.core.estimate import UNOBSERVED_THRESHOLD
from fusionodom.errors import ConfigError
from fusionodom.geometry import wrap_angle

__all__ = ["AXES", "AxisCalibration", "axis_calibration", "calibration"]

#: The three components, as named in reports.
AXES = ("tx", "ty", "theta")


@dataclass(frozen=True, kw_only=True)
class AxisCalibration:
    """How well one estimator's σ on one axis matches its errors.

    Attributes:
        nees: mean of ``(e / σ)²`` (1 = calibrated); NaN without frames.
        within_2sigma: fraction of frames with ``|e| ≤ 2σ`` (0.954 for a calibrated
            Gaussian); NaN without frames.
        rms_error: RMS of ``e`` (m or rad).
        median_sigma: median claimed σ (m or rad).
        frames: frames scored.
    """

    nees: float
    within_2sigma: float
    rms_error: float
    median_sigma: float
    frames: int

    def to_dict(self) -> dict[str, float | int | None]:
        """JSON form (NaN → ``None``)."""
        return {
            k: (None if isinstance(v, float) and not np.isfinite(v) else v)
            for k, v in asdict(self).items()
        }


def axis_calibration(errors: ArrayLike, sigmas: ArrayLike) -> AxisCalibration:
    """Calibration of ``(N,)`` errors against their claimed ``(N,)`` σ (non-finite skipped)."""
    e = np.asarray(errors, dtype=np.float64).reshape(-1)
    s = np.asarray(sigmas, dtype=np.float64).reshape(-1)
    if e.shape != s.shape:
        raise ConfigError(f"{e.size} errors but {s.size} sigmas; give one sigma per error")
    ok = np.isfinite(e) & np.isfinite(s) & (s > 0) & (s * s < UNOBSERVED_THRESHOLD)
    e, s = e[ok], s[ok]
    if e.size == 0:
        nan = float("nan")
        return AxisCalibration(
            nees=nan, within_2sigma=nan, rms_error=nan, median_sigma=nan, frames=0
        )
    z = e / s
    return AxisCalibration(
        nees=float(np.mean(z * z)),
        within_2sigma=float(np.mean(np.abs(z) <= 2.0)),
        rms_error=float(np.sqrt(np.mean(e * e))),
        median_sigma=float(np.median(s)),
        frames=int(e.size),
    )


def calibration(
    ground_truth: ArrayLike, means: ArrayLike, sigmas: ArrayLike
) -> dict[str, AxisCalibration]:
    """Per axis (``tx``, ``ty``, ``theta``): ``(N, 3)`` means and σ against ``(N, 3)`` truth.

    Rows with NaN (no estimate, or no ground truth) are skipped per axis.
    """
    gt = np.asarray(ground_truth, dtype=np.float64).reshape(-1, 3)
    mu = np.asarray(means, dtype=np.float64).reshape(-1, 3)
    sd = np.asarray(sigmas, dtype=np.float64).reshape(-1, 3)
    if not gt.shape == mu.shape == sd.shape:
        raise ConfigError(
            f"calibration needs one ground-truth row per estimate: {gt.shape}, {mu.shape}, "
            f"{sd.shape}"
        )
    err = mu - gt
    err[:, 2] = wrap_angle(err[:, 2])
    return {a: axis_calibration(err[:, i], sd[:, i]) for i, a in enumerate(AXES)}
