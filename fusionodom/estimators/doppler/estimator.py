"""``doppler``: training-free body velocity from a single scan's Doppler zig-zag.

Per scan (cached, so each scan is processed once even though it takes part in two
pairs):

1. radial velocities ``u`` from every neighbouring up/down azimuth pair, by normalised
   cross-correlation of denoised range profiles (:mod:`.velocity.radial`);
2. a robust fit of ``u(α) = v_x cos α + v_y sin α`` (RANSAC, then Cauchy-weighted least
   squares) with its covariance (:mod:`.velocity.fit`).

Per pair of scans, the two velocities are interpolated in time and integrated over
exactly ``[previous.timestamp, current.timestamp]`` (:mod:`.velocity.interval`).

The :class:`~fusionodom.core.Estimate` has ``(t_x, t_y)`` and their covariance; θ is
not observable from Doppler, so its mean is 0 with variance
:data:`~fusionodom.core.estimate.UNOBSERVED_VARIANCE` and ``info["theta"]`` says so.
``grids["tx"]`` / ``grids["ty"]`` are classifier-like logits on the DAVE-NN supports
(t_x ∈ [−1, 5] m, t_y ∈ [−1, 1] m, 127 bins): the log-probabilities of
``(1 − ε)·N(μ, σ² + (Δ/2)²) + ε·uniform`` over the bins (spacing Δ), with ε the fit's
outlier fraction (``1 − inliers / measurements``, clipped to
``[outlier_floor_min, outlier_floor_max]``). A confident fit gives a sharp peak on a low
floor, a poor one a broad peak on a high floor, and that survives the paper's
zero-mean unit-variance normalisation, so the softmax fuser reads this estimator's
confidence exactly as it reads DAVE-NN's logits. (Pure Gaussian log-densities would
not: after standardisation a parabola looks the same whatever its σ.) The ``(Δ/2)²``
term keeps a very sharp Gaussian from falling between bins.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np

from fusionodom.core import Estimate, RadarScan, ScoreGrid1D, invalid_estimate
from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.core.grids import gaussian_grid
from fusionodom.core.options import resolve_config
from fusionodom.core.order import check_scan_order
from fusionodom.errors import CheckedSettings, ConfigError, setting
from fusionodom.estimators.doppler.fit import FitSettings, VelocityFit, fit_body_velocity
from fusionodom.estimators.doppler.interval import integrate_interval
from fusionodom.estimators.doppler.radial import RadialSettings, radial_velocities
from fusionodom.estimators.scan_cache import ScanCache, shared_scan_value
from fusionodom.registry import register_estimator

__all__ = ["DopplerConfig", "DopplerEstimator", "scan_velocity"]


@dataclass(frozen=True, kw_only=True)
class DopplerConfig(CheckedSettings):
    """Configuration of the ``doppler`` estimator.

    Nested settings are overridden by name: ``create_estimator("doppler",
    radial={"min_peak": 0.4})``, ``{"fit": {"seed": 1}}`` in a JSON pipeline config, or
    dotted keys (``"radial.denoise.z_q": 2.5``); see
    :func:`fusionodom.core.options.resolve_config`.

    Attributes:
        radial: how radial velocities are measured
            (:class:`~fusionodom.estimators.doppler.RadialSettings`: range window,
            denoising, peak acceptance).
        fit: the robust body-velocity fit
            (:class:`~fusionodom.estimators.doppler.FitSettings`).
        accel_std_m_s2: acceleration allowance when only one scan's velocity is usable.
        velocity_correction: ``(slope, intercept)`` of Lisus et al.'s linear correction
            of the forward velocity, ``v_x ← slope · v_x + intercept`` (m/s); ``None``
            (default) applies none. ``fusionodom calibrate`` fits it from a log with
            ground truth.
        tx_support_m, ty_support_m: ``(low, high)`` of the output grids (m).
        grid_bins: number of bins of each grid.
        outlier_floor_min, outlier_floor_max: bounds of the grids' outlier floor ε.
        cache_size: number of scans whose velocity is kept.
    """

    option_label: ClassVar[str] = "doppler option"

    radial: RadialSettings = field(default_factory=RadialSettings)
    fit: FitSettings = field(default_factory=FitSettings)
    accel_std_m_s2: float = setting(2.0, at_least=0)
    velocity_correction: tuple[float, float] | None = None
    tx_support_m: tuple[float, float] = (-1.0, 5.0)
    ty_support_m: tuple[float, float] = (-1.0, 1.0)
    grid_bins: int = setting(127, at_least=2, integer=True)
    outlier_floor_min: float = 0.01
    outlier_floor_max: float = 0.5
    cache_size: int = 4

    def __post_init__(self) -> None:
        super().__post_init__()
        for name, cls in (("radial", RadialSettings), ("fit", FitSettings)):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(
                    f"doppler option {name} must be a {cls.__name__} (or a mapping of its "
                    f"fields), got {getattr(self, name)!r}"
                )
        for name in ("tx_support_m", "ty_support_m"):
            lo, hi = getattr(self, name)
            if not hi > lo:
                raise ConfigError(f"{name} must be (low, high) with high > low, got {(lo, hi)}")
        if not 0 < self.outlier_floor_min <= self.outlier_floor_max < 1:
            raise ConfigError(
                "need 0 < outlier_floor_min <= outlier_floor_max < 1, got "
                f"{self.outlier_floor_min}, {self.outlier_floor_max}"
            )
        if self.velocity_correction is not None:
            vc = tuple(float(v) for v in self.velocity_correction)
            if len(vc) != 2 or not all(np.isfinite(vc)) or not vc[0] > 0:
                raise ConfigError(
                    "doppler option velocity_correction must be (slope > 0, intercept_m_s) "
                    f"or null, got {self.velocity_correction!r}"
                )
            object.__setattr__(self, "velocity_correction", vc)


def scan_velocity(scan: RadarScan, config: DopplerConfig) -> VelocityFit:
    """The body velocity of one scan from its Doppler zig-zag (invalid without modulation)."""
    if not scan.has_doppler:
        return VelocityFit(
            False,
            np.zeros(2),
            np.eye(2),
            float("nan"),
            0,
            0,
            float("nan"),
            np.zeros(0),
            f"scan {scan.timestamp} has no up/down modulation (chirp is 'none' or unknown); "
            "set chirp in radar_config.json if the sensor alternates",
        )
    meas = radial_velocities(scan, config.radial)
    fit = fit_body_velocity(meas.azimuth, meas.u, meas.time_us, config.fit)
    if config.velocity_correction is None or not fit.valid:
        return fit
    a, b = config.velocity_correction
    gain = np.diag([a, 1.0])
    return replace(fit, v=np.array([a * fit.v[0] + b, fit.v[1]]), cov=gain @ fit.cov @ gain)


@register_estimator("doppler")
class DopplerEstimator:
    """Translation between two scans from their Doppler velocities (θ unobserved).

    Args:
        config: a :class:`DopplerConfig`; keyword ``overrides`` replace its fields.
    """

    name = "doppler"
    needs_modulation = True  # a Pipeline refuses it alone on a log without up/down chirps

    def __init__(self, *, config: DopplerConfig | None = None, **overrides: Any) -> None:
        self.config = resolve_config(DopplerConfig, config, overrides, "doppler estimator")
        c = self.config
        self.tx_support = np.linspace(*c.tx_support_m, c.grid_bins)
        self.ty_support = np.linspace(*c.ty_support_m, c.grid_bins)
        self._cache: ScanCache[VelocityFit] = ScanCache(c.cache_size)

    def velocity(self, scan: RadarScan) -> VelocityFit:
        """The (cached) velocity fit of ``scan``."""
        # Shared per scan with the correlative de-skew, which fits the same velocity.
        key = ("doppler.scan_velocity", self.config)
        return self._cache.get(
            scan, lambda s: shared_scan_value(s, key, lambda x: scan_velocity(x, self.config))
        )

    def _outlier_fraction(self, *fits: VelocityFit) -> float:
        used = [f for f in fits if f.valid and f.measurements > 0]
        frac = float(np.mean([1.0 - f.inliers / f.measurements for f in used])) if used else 1.0
        c = self.config
        return float(np.clip(frac, c.outlier_floor_min, c.outlier_floor_max))

    def _grid(self, mean: float, var: float, support: np.ndarray, outlier: float) -> ScoreGrid1D:
        step = float(support[1] - support[0])
        return gaussian_grid(mean, var + (0.5 * step) ** 2, support, outlier=outlier)

    def estimate(self, previous: RadarScan | None, current: RadarScan) -> Estimate:
        """Translation of ``current`` in ``previous``'s frame over their timestamps."""
        if previous is None:
            return invalid_estimate(self.name, "no previous scan")
        check_scan_order(previous.timestamp, current.timestamp, f"estimator {self.name!r}")
        cur = self.velocity(current)
        if not current.has_doppler:
            return invalid_estimate(self.name, cur.reason)
        prev = self.velocity(previous)
        motion = integrate_interval(
            prev, cur, int(previous.timestamp), int(current.timestamp), self.config.accel_std_m_s2
        )
        if motion is None:
            return invalid_estimate(self.name, f"no usable velocity: {cur.reason or prev.reason}")
        cov = np.zeros((3, 3))
        cov[:2, :2] = motion.cov
        cov[2, 2] = UNOBSERVED_VARIANCE
        mean = np.array([motion.translation[0], motion.translation[1], 0.0])
        eps = self._outlier_fraction(prev, cur)
        grids = {
            "tx": self._grid(mean[0], cov[0, 0], self.tx_support, eps),
            "ty": self._grid(mean[1], cov[1, 1], self.ty_support, eps),
        }
        info: dict[str, object] = {
            "theta": "unobserved: Doppler measures translation only (mean 0, variance "
            f"{UNOBSERVED_VARIANCE:g})",
            "theta_observed": False,
            # (t_x, t_y) is v·dt integrated straight: a twist, not the chord of the arc.
            "translation": "twist",
            "velocity_source": motion.source,
            "weight_current": motion.weight_current,
            "dt_s": motion.dt_s,
            "vx_interval": float(motion.velocity[0]),
            "vy_interval": float(motion.velocity[1]),
            "grid_outlier_floor": eps,
        }
        for tag, fit in (("", cur), ("_prev", prev)):
            info[f"valid{tag}"] = bool(fit.valid)
            if fit.valid:
                info[f"vx{tag}"] = float(fit.v[0])
                info[f"vy{tag}"] = float(fit.v[1])
                info[f"vx_std{tag}"] = float(np.sqrt(fit.cov[0, 0]))
                info[f"vy_std{tag}"] = float(np.sqrt(fit.cov[1, 1]))
                info[f"inliers{tag}"] = fit.inliers
                info[f"measurements{tag}"] = fit.measurements
            else:
                info[f"reason{tag}"] = fit.reason
        return Estimate(mean=mean, cov=cov, name=self.name, grids=grids, info=info)
