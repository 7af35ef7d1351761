"""``correlative``: Fourier correlative scan matching between consecutive scans.

The estimator builds a Cartesian image of each scan according to the input ``mode``
(the paper's baselines, Section V-C), optionally multiplies a mask into it, and runs
the decoupled Fourier matcher of :mod:`fusionodom.estimators.correlation`:

    [R*|t*] = argmax_{[R|t]} T_{[R|t]}(Z_{t−1}) ⋆ Z_t          (paper, Eq. 3)

with R from the translation-invariant magnitude spectra and t from the FFT
correlation of the rotation-compensated scans. Its :class:`~fusionodom.core.Estimate`
carries the relative pose of the current scan in the previous scan's frame, a
covariance read from the score surfaces (``softmax(C_xy / τ)`` for the translation,
``softmax(c / τ_θ)`` for the rotation), the translation correlation volume ``C_xy``
(``grids["txy"]``) and the rotation scores (``grids["theta"]``).

Input modes:

- ``no-doppler-400``: all azimuths (a sensor without modulation; on a modulated scan
  this is the same image as ``full-scan``).
- ``no-doppler-200``: only the azimuths of one modulation (the up-chirp rows), or every
  other azimuth when the scan has no modulation.
- ``full-scan``: all azimuths in one image, zig-zag included.
- ``2-channel-doppler``: the up- and down-chirp rows as a 2-channel image; the mask sees
  both channels, matching runs on the first (needs a modulated scan).

Without a mask the raw scan is matched (the paper's ``raw`` baseline). A mask is any
callable (e.g. an ``nn.Module``) mapping a ``(B, C, H, W)`` float tensor in [0, 1] to a
``(B, C, H, W)`` or ``(B, 1, H, W)`` mask in [0, 1]; its first channel multiplies the
first image channel.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from scipy.ndimage import uniform_filter1d

from fusionodom.core import Estimate, RadarScan, ScoreGrid1D, ScoreGrid2D, invalid_estimate
from fusionodom.core.options import resolve_config
from fusionodom.errors import ConfigError, EstimatorError
from fusionodom.estimators.correlation import (
    MatcherSettings,
    ScanFeatures,
    SubpixelSettings,
    match_features,
    scan_features,
)
from fusionodom.estimators.motion_source import MotionSource
from fusionodom.estimators.scan_cache import ScanCache
from fusionodom.radar.cartesian import CartesianGeometry, polar_rows_to_cartesian
from fusionodom.radar.conditioning import ConditioningSettings, condition_polar, decimate_bins
from fusionodom.radar.deskew import DeskewSettings, compensate_rows
from fusionodom.radar.doppler_split import channel_rows
from fusionodom.registry import register_estimator

__all__ = [
    "CORRELATIVE_MODES",
    "CorrelativeConfig",
    "CorrelativeEstimator",
    "MaskHook",
    "scan_image",
]

CORRELATIVE_MODES = ("no-doppler-400", "no-doppler-200", "full-scan", "2-channel-doppler")

#: A mask hook: ``(B, C, H, W)`` image tensor → mask in [0, 1] of the same size.
MaskHook = Callable[[torch.Tensor], torch.Tensor]


@dataclass(frozen=True, kw_only=True)
class CorrelativeConfig:
    """Configuration of the ``correlative`` estimator.

    Attributes:
        mode: input mode, one of :data:`CORRELATIVE_MODES`.
        cart_pixels: Cartesian image size (pixels, square).
        max_range_m: usable range (m); with ``cart_resolution_m`` unset, the resolution
            is chosen so that this range fits the image: ``2·max_range_m / cart_pixels``
            (64 m: 0.5 m/px at 256 px; on simulated RDD-like logs this range matched
            better than 32 m at 0.25 m/px, which sees less structure).
        cart_resolution_m: Cartesian resolution (m/pixel); overrides ``max_range_m``.
        antialias_range: average range bins over one Cartesian pixel before the
            polar → Cartesian conversion (a 4 cm bin is much finer than a pixel; without
            it, point returns alias onto the pixel grid).
        max_translation_m: half-width of the translation search and of ``C_xy`` (m).
        n_angles: rotation grid size over 180°.
        min_radius_frac, max_radius_frac: spectral band for the rotation (fractions of
            Nyquist).
        taper_inner_frac: where the radial taper starts (fraction of the half-width).
        spectrum_blur_px: Gaussian smoothing of the power spectrum (frequency pixels).
        spectrum_padding: FFT zero-padding factor (1 or 2).
        resolve_180: test θ and θ + π; ``flip_margin``: how much better θ + π must be.
        temperature: τ of ``softmax(C_xy / τ)`` (translation covariance, correlation units).
        rotation_temperature: τ_θ of ``softmax(c / τ_θ)`` (θ variance).
        device: torch device (``"cpu"``, ``"cuda"``, ...).
        cache_size: number of scans whose image and spectrum are kept.
        subpixel: sub-pixel peak location (``SubpixelSettings(upsample=1)``: the
            quadratic fit on the integer grid).
        conditioning: cleaning of the polar scan before the projection (near-range
            blanking, per-range background, speckle detector; ``enabled=False``: raw).
        deskew: motion-distortion and ±βu compensation of the scan image from the body
            velocity (:mod:`fusionodom.radar.deskew`).
    """

    mode: str = "full-scan"
    cart_pixels: int = 256
    max_range_m: float = 64.0
    cart_resolution_m: float | None = None
    antialias_range: bool = True
    max_translation_m: float = 8.0
    n_angles: int = 720
    min_radius_frac: float = 0.04
    max_radius_frac: float = 0.85
    taper_inner_frac: float = 0.7
    spectrum_blur_px: float = 0.7
    spectrum_padding: int = 1
    resolve_180: bool = True
    flip_margin: float = 0.02
    temperature: float = 0.02
    rotation_temperature: float = 0.002
    device: str = "cpu"
    cache_size: int = 4
    subpixel: SubpixelSettings = SubpixelSettings()
    conditioning: ConditioningSettings = ConditioningSettings()
    deskew: DeskewSettings = DeskewSettings()

    def __post_init__(self) -> None:
        # Nested settings given as mappings (a JSON config) become their dataclasses.
        for name, cls in (
            ("subpixel", SubpixelSettings),
            ("conditioning", ConditioningSettings),
            ("deskew", DeskewSettings),
        ):
            value = getattr(self, name)
            if isinstance(value, Mapping):
                object.__setattr__(self, name, cls(**value))
            elif not isinstance(value, cls):
                raise ConfigError(
                    f"correlative option {name} must be a {cls.__name__} or a mapping of its fields"
                )
        if self.mode not in CORRELATIVE_MODES:
            raise ConfigError(
                f"correlative mode must be one of {', '.join(CORRELATIVE_MODES)}; got {self.mode!r}"
            )
        if not (isinstance(self.cart_pixels, int) and self.cart_pixels >= 16):
            raise ConfigError(f"cart_pixels must be an integer >= 16, got {self.cart_pixels!r}")
        if not self.max_range_m > 0:
            raise ConfigError(f"max_range_m must be positive, got {self.max_range_m}")
        if self.cart_resolution_m is not None and not self.cart_resolution_m > 0:
            raise ConfigError(f"cart_resolution_m must be positive, got {self.cart_resolution_m}")
        try:
            torch.device(self.device)
        except (RuntimeError, TypeError) as exc:
            raise ConfigError(f"device {self.device!r} is not a torch device: {exc}") from exc
        self.matcher_settings()  # validates the matcher fields and the window size

    @property
    def resolution_m(self) -> float:
        """Cartesian resolution (m/pixel)."""
        if self.cart_resolution_m is not None:
            return float(self.cart_resolution_m)
        return 2.0 * self.max_range_m / self.cart_pixels

    @property
    def geometry(self) -> CartesianGeometry:
        """The Cartesian image geometry."""
        return CartesianGeometry(size=self.cart_pixels, resolution=self.resolution_m)

    def matcher_settings(self) -> MatcherSettings:
        """The matcher's settings derived from this config."""
        s = MatcherSettings(
            resolution_m=self.resolution_m,
            max_translation_m=self.max_translation_m,
            n_angles=self.n_angles,
            min_radius_frac=self.min_radius_frac,
            max_radius_frac=self.max_radius_frac,
            taper_inner_frac=self.taper_inner_frac,
            spectrum_blur_px=self.spectrum_blur_px,
            spectrum_padding=self.spectrum_padding,
            resolve_180=self.resolve_180,
            flip_margin=self.flip_margin,
            temperature=self.temperature,
            rotation_temperature=self.rotation_temperature,
            subpixel=self.subpixel,
        )
        s.max_shift_px(self.cart_pixels)
        return s


def _rows_for_mode(scan: RadarScan, mode: str) -> list[NDArray[np.intp]]:
    """Polar row indices of each image channel for ``mode``."""
    if mode in ("no-doppler-400", "full-scan"):
        return [np.arange(scan.num_azimuths)]
    if mode == "no-doppler-200":
        if scan.has_doppler:
            return [channel_rows(scan)[0]]
        return [np.arange(0, scan.num_azimuths, 2)]
    up, down = channel_rows(scan)  # raises EstimatorError without modulation
    return [up, down]


def scan_image(
    scan: RadarScan, config: CorrelativeConfig, twist: NDArray[np.float64] | None = None
) -> NDArray[np.float32]:
    """The ``(C, N, N)`` Cartesian image of ``scan`` for ``config.mode`` (values in [0, 1]).

    With a body ``twist`` ``(v_x, v_y, ω)`` (m/s, rad/s) and ``config.deskew`` on, every
    azimuth is de-skewed to ``scan.timestamp`` and its ±βu range shift undone
    (:func:`fusionodom.radar.deskew.compensated_cartesian`).

    Raises:
        EstimatorError: ``2-channel-doppler`` on a scan without modulation.
    """
    geo = config.geometry
    polar = scan.power_float
    bin_m, offset_m = scan.bin_size_m, scan.range_offset_m
    compensate = twist is not None and config.deskew.active
    k = int(round(config.resolution_m / scan.bin_size_m)) if config.antialias_range else 1
    if k > 1:
        polar = uniform_filter1d(polar, size=k, axis=1, mode="nearest")
    s = 1
    if config.conditioning.enabled or compensate:
        # Bins averaged over a pixel need no more than two samples per pixel: conditioning
        # and compensation then work on 1/s of the bins (s ≈ 5 at 0.5 m/px).
        s = max(1, k // 2)
        polar, bin_m, offset_m = decimate_bins(polar, bin_m, offset_m, s)
        ranges = offset_m + (np.arange(polar.shape[1]) + 0.5) * bin_m
        polar = condition_polar(polar, ranges, config.conditioning, bins_per_sample=s)
    if compensate:
        chans = [
            compensate_rows(scan, polar, rows, geo, twist, config.deskew, bin_m, offset_m)
            for rows in _rows_for_mode(scan, config.mode)
        ]
    else:
        chans = [
            polar_rows_to_cartesian(polar[rows], scan.azimuths[rows], bin_m, offset_m, geo)
            for rows in _rows_for_mode(scan, config.mode)
        ]
    return np.stack(chans).astype(np.float32, copy=False)


@register_estimator("correlative")
class CorrelativeEstimator:
    """Fourier correlative scan matching (after Fast-MbyM) as an :class:`Estimator`.

    Args:
        config: a :class:`CorrelativeConfig`; keyword ``overrides`` replace its fields
            (``CorrelativeEstimator(cart_pixels=128, mode="no-doppler-200")``).
        mask: optional mask hook (see the module docstring); ``None`` matches raw scans.
    """

    name = "correlative"

    def __init__(
        self,
        *,
        config: CorrelativeConfig | None = None,
        mask: MaskHook | None = None,
        **overrides: Any,
    ) -> None:
        self.config = resolve_config(CorrelativeConfig, config, overrides, "correlative estimator")
        if mask is not None and not callable(mask):
            raise ConfigError("mask must be a callable or nn.Module mapping an image to a mask")
        self.mask = mask
        self.settings = self.config.matcher_settings()
        self.device = torch.device(self.config.device)
        self._cache: ScanCache[ScanFeatures | str] = ScanCache(self.config.cache_size)
        self._motion = MotionSource(self.config.deskew)
        #: current scan → previous scan whose pair refined its cached features
        self._refined: dict[int, int] = {}

    # ------------------------------------------------------------------ per scan
    def _masked_image(self, scan: RadarScan) -> torch.Tensor:
        twist = self._motion.twist(scan)
        img = torch.from_numpy(scan_image(scan, self.config, twist)).to(self.device)[None]
        if self.mask is None:
            return img[:, 0]
        m = self.mask(img)
        if not isinstance(m, torch.Tensor):
            raise EstimatorError(
                f"the mask hook returned {type(m).__name__}, expected a torch.Tensor"
            )
        if m.ndim == 3:
            m = m[:, None]
        if m.ndim != 4 or m.shape[0] != 1 or m.shape[-2:] != img.shape[-2:]:
            raise EstimatorError(
                f"the mask hook must return a mask of the image size {tuple(img.shape)}, "
                f"got {tuple(m.shape)}"
            )
        lo, hi = float(m.min()), float(m.max())
        if lo < 0.0 or hi > 1.0 or not np.isfinite(lo + hi):
            raise EstimatorError(f"the mask hook must return values in [0, 1], got [{lo}, {hi}]")
        return img[:, 0] * m[:, 0].to(img.dtype)

    def _features(self, scan: RadarScan) -> ScanFeatures | str:
        """Features of ``scan``, or the reason it cannot be matched."""
        if self.config.mode == "2-channel-doppler" and not scan.has_doppler:
            return f"scan {scan.timestamp} has no up/down modulation (2-channel-doppler mode)"
        img = self._masked_image(scan)
        if not float(img.abs().max()) > 0:
            return f"scan {scan.timestamp} is empty after masking"
        with torch.no_grad():
            return scan_features(img, self.settings)

    # ------------------------------------------------------------------ public
    def estimate(self, previous: RadarScan | None, current: RadarScan) -> Estimate:
        """Pose of ``current`` in ``previous``'s frame, with ``C_xy`` and rotation scores."""
        if previous is None:
            return invalid_estimate(self.name, "no previous scan")
        self._motion.start_pair(previous)
        with torch.no_grad():
            fp = self._cache.get(previous, self._features)
            fc = self._cache.get(current, self._features)
            if isinstance(fp, str) or isinstance(fc, str):
                return invalid_estimate(self.name, fp if isinstance(fp, str) else str(fc))
            res = match_features(fp, fc, self.settings)
            dt = (current.timestamp - previous.timestamp) * 1e-6
            pair = (int(previous.timestamp), int(current.timestamp))
            refined = self._refined.get(pair[1]) == pair[0]  # cached from an earlier call
            if self.config.deskew.active and self.config.deskew.refine and not refined:
                self._motion.observe(res.pose[0].double().cpu().numpy(), dt, current)
                if self._motion.cold(previous):
                    # A cold start: the previous scan was imaged without a yaw rate; the
                    # same twist serves both (the pair's motion) so that they agree.
                    fp = self._features(previous)
                    if isinstance(fp, str):
                        return invalid_estimate(self.name, fp)
                    self._cache.put(previous, fp)
                fc = self._features(current)
                if isinstance(fc, str):
                    return invalid_estimate(self.name, fc)
                self._cache.put(current, fc)
                self._refined[pair[1]] = pair[0]
                if len(self._refined) > 2 * max(self.config.cache_size, 1):
                    self._refined.pop(next(iter(self._refined)))
                res = match_features(fp, fc, self.settings)
        est = self._to_estimate(res, self._motion.info(current))
        self._motion.observe(est.mean, dt, current)
        return est

    def _to_estimate(self, res: Any, extra: dict[str, Any]) -> Estimate:
        cfg = self.config
        pose = res.pose[0].double().cpu().numpy()
        cov = np.zeros((3, 3))
        cov[:2, :2] = res.translation_cov[0].double().cpu().numpy()
        cov[2, 2] = float(res.theta_var[0])
        support = res.support.double().cpu().numpy()
        vol = res.volume[0].double().cpu().numpy()
        # Rotation scores over s ∈ [0, π) as a grid on the branch of the chosen θ.
        scores = res.rotation_scores[0].double().cpu().numpy()
        s = np.arange(scores.size) * res.rotation_step
        theta = pose[2]
        th = theta + (np.mod(s - theta + np.pi / 2, np.pi) - np.pi / 2)
        order = np.argsort(th)
        grids = {
            "txy": ScoreGrid2D(support, support, vol),
            "tx": ScoreGrid1D(support, vol.max(axis=1) / cfg.temperature),
            "ty": ScoreGrid1D(support, vol.max(axis=0) / cfg.temperature),
            "theta": ScoreGrid1D(th[order], scores[order] / cfg.rotation_temperature),
        }
        bp = res.branch_peaks[0].double().cpu().numpy()
        info = {
            "mode": cfg.mode,
            "peak": float(res.peak[0]),
            "sharpness": float(res.sharpness[0]),
            "rotation_peak": float(res.rotation_peak[0]),
            "flipped": bool(res.flipped[0]),
            "other_branch_peak": float(bp[1 - int(res.flipped[0])])
            if bp.size > 1
            else float("nan"),
            "soft_tx": float(res.soft_translation[0, 0]),
            "soft_ty": float(res.soft_translation[0, 1]),
            "resolution_m": cfg.resolution_m,
            **extra,
        }
        return Estimate(mean=pose, cov=cov, name=self.name, grids=grids, info=info)
