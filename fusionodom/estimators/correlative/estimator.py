"""``correlative``: Fourier correlative scan matching between consecutive scans.

The estimator builds a Cartesian image of each scan according to the input ``mode``
(the paper's baselines, Section V-C), optionally multiplies a mask into it, and runs
the decoupled Fourier matcher of :mod:`fusionodom.estimators.correlative`:

    [R*|t*] = argmax_{[R|t]} T_{[R|t]}(Z_{t−1}) ⋆ Z_t          (paper, Eq. 3)

with R from the translation-invariant magnitude spectra and t from the FFT
correlation of the rotation-compensated scans. Its :class:`~fusionodom.core.Estimate`
carries the relative pose of the current scan in the previous scan's frame, a
covariance read from the score surfaces (the sub-pixel peak's precision and the
ambiguity between the peaks of ``C_xy`` for the translation,
:mod:`~fusionodom.estimators.correlative.covariance`; ``softmax(c / τ_θ)`` for the
rotation), the translation correlation volume ``C_xy`` of the search window
(``grids["txy"]``), the whole image's ``C_x`` and ``C_y`` (``grids["cx"]``,
``grids["cy"]``, for the softmax fuser) and the rotation scores (``grids["theta"]``).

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

import dataclasses
import logging
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from fusionodom.core import Estimate, RadarScan, ScoreGrid1D, ScoreGrid2D, invalid_estimate
from fusionodom.core.options import resolve_config
from fusionodom.core.order import check_scan_order
from fusionodom.errors import ConfigError
from fusionodom.estimators.correlative.config import (
    CorrelativeConfig,
    MaskHook,
    adopt_mask_geometry,
    nest_matcher_options,
)
from fusionodom.estimators.correlative.covariance import translation_covariance
from fusionodom.estimators.correlative.image import ConditionedPolar, conditioned_polar, scan_image
from fusionodom.estimators.correlative.masked import MaskedMatcher, apply_mask
from fusionodom.estimators.correlative.matcher import (
    ScanFeatures,
    match_features,
    scan_features,
)
from fusionodom.estimators.correlative.translation import translation_volume
from fusionodom.estimators.correlative.warp import rotate_images
from fusionodom.estimators.learned import mask_from_checkpoint, resolve_device
from fusionodom.estimators.motion_source import MotionSource
from fusionodom.estimators.scan_cache import ScanCache
from fusionodom.geometry import log as se2_log
from fusionodom.registry import register_estimator

__all__ = ["CorrelativeEstimator"]

log = logging.getLogger(__name__)


def _whole_profiles(fp: ScanFeatures, fc: ScanFeatures, res: Any) -> dict[str, ScoreGrid1D]:
    """The paper's ``C_x`` and ``C_y`` over every shift of the image, not the search window.

    ``grids["cx"]``: ``max over t_y`` of the whole correlation image at the chosen θ (all
    ``n − 1`` shifts, ±(n/2 − 1) pixels), raw normalised correlation; ``grids["cy"]``
    the same over t_x. Eq. 4 of the paper resizes this n-wide profile for the softmax
    fuser's confidence; the search window's crop (``grids["txy"]``) is a few metres
    wide, mostly peak, and reads as unconfident however sharp the peak is.
    """
    n = fc.prepared.shape[-1]
    theta = res.pose[:1, 2].to(fc.prepared.dtype)
    rotated = rotate_images(fc.prepared[:1], theta)
    fs = fp.spectrum.shape[-2]
    spec = torch.fft.rfft2(rotated, s=(fs, fs))
    k = min(n, fs) // 2 - 1
    norm = rotated.pow(2).sum((-1, -2)).sqrt()
    vol = translation_volume(fp.spectrum[:1], fp.norm[:1], spec, norm, fs, k)[0]
    vol = vol.double().cpu().numpy()
    step = float(res.translation.support[1] - res.translation.support[0])
    support = (np.arange(2 * k + 1) - k) * step
    return {
        "cx": ScoreGrid1D(support, vol.max(axis=1)),
        "cy": ScoreGrid1D(support, vol.max(axis=0)),
    }


def _scan_key(scan: RadarScan) -> tuple[int, int]:
    """A scan's key in the lookahead's caches: its identity and timestamp (µs)."""
    return id(scan), int(scan.timestamp)


def _flag_causal(est: Estimate, why: str) -> Estimate:
    """``est`` (a causal estimate) marked as given where the lookahead was asked for."""
    info = {**est.info, "lookahead": 0, "lookahead_reason": why}
    return dataclasses.replace(est, info=info)


@register_estimator("correlative")
class CorrelativeEstimator:
    """Fourier correlative scan matching (after Fast-MbyM) as an :class:`Estimator`.

    Args:
        config: a :class:`CorrelativeConfig`; keyword ``overrides`` replace its fields
            (``CorrelativeEstimator(cart_pixels=128, mode="no-doppler-200")``); the
            matcher's fields may be given flat (``max_translation_m=4``) or nested
            (``matcher={"max_translation_m": 4}``).
        mask: optional mask: a hook (see the module docstring), or the path of a
            checkpoint from ``fusionodom train mask``. A checkpoint brings the input
            ``mode`` and image geometry it was trained on; options that contradict
            them are refused. ``None`` matches raw scans.
    """

    name = "correlative"
    checkpoint_option = "mask"

    def __init__(
        self,
        *,
        config: CorrelativeConfig | None = None,
        mask: MaskHook | str | Path | None = None,
        **overrides: Any,
    ) -> None:
        overrides = nest_matcher_options(overrides)
        self.mask_source: str | None = None
        if isinstance(mask, (str, Path)):
            self.mask_source = str(mask)
            mask, image = mask_from_checkpoint(mask)
            overrides = adopt_mask_geometry(config, overrides, image, self.mask_source)
        self.config = resolve_config(CorrelativeConfig, config, overrides, "correlative estimator")
        dk = self.config.deskew
        if dk.active and dk.velocity_source == "previous" and not dk.refine:
            # Measured (docs/results.md, benchmark section): a failed frame's motion then
            # distorts the next image, which fails too (75.9 % against 2.28 % with refine).
            log.warning(
                "WARNING: correlative de-skew with velocity_source='previous' and "
                "refine=False can diverge after one failed frame; set deskew.refine=True"
            )
        if mask is not None and not callable(mask):
            raise ConfigError(
                "mask must be a checkpoint path, or a callable or nn.Module mapping an image "
                "to a mask"
            )
        self.device = resolve_device(self.config.device)
        if isinstance(mask, torch.nn.Module):
            mask = mask.to(self.device).eval()
        self.mask = mask
        self.settings = self.config.matcher_settings()
        self.matcher = MaskedMatcher(self.settings, mask)
        self._cache: ScanCache[ScanFeatures | str] = ScanCache(self.config.cache_size)
        #: conditioned polar rows per scan: the refinement re-images from them
        self._polar: ScanCache[dict[bool, ConditionedPolar]] = ScanCache(
            max(self.config.cache_size, 2)
        )
        self._motion = MotionSource(self.config.deskew)
        #: current scan → previous scan whose pair refined its cached features
        self._refined: dict[int, int] = {}
        #: lookahead: causal estimates by (previous, current) timestamps, and each scan's
        #: features de-skewed with its own sweep's twist: scan → ((scan, next), features,
        #: twist source, twist)
        #: (keys are scan identity and timestamp, _scan_key; values hold the scans, so an
        #: identity is not reused while its entry lives)
        self._previews: dict[tuple, tuple[Estimate, RadarScan, RadarScan]] = {}
        self._sweeps: dict[tuple, tuple[Any, ...]] = {}
        #: mean sweep rate m (rad/s) of each previewed pair, by its later scan:
        #: current → (previous, m)
        self._sweep_rates: dict[tuple, tuple[Any, ...]] = {}

    # ------------------------------------------------------------------ per scan
    def _features(
        self, scan: RadarScan, twist: NDArray[np.float64] | None | str = "motion"
    ) -> ScanFeatures | str:
        """Features of ``scan``, or the reason it cannot be matched.

        ``twist``: the de-skew twist; ``"motion"`` (default) asks the causal
        :class:`MotionSource`.
        """
        if self.config.mode == "2-channel-doppler" and not scan.has_doppler:
            return f"scan {scan.timestamp} has no up/down modulation (2-channel-doppler mode)"
        if isinstance(twist, str):
            twist = self._motion.twist(scan)
        compensate = twist is not None and self.config.deskew.active
        polars = self._polar.get(scan, lambda s: {})  # by `compensate` (decimation differs)
        if compensate not in polars:
            polars[compensate] = conditioned_polar(scan, self.config, compensate)
        polar = polars[compensate]
        img = torch.from_numpy(scan_image(scan, self.config, twist, polar))
        img = img.to(self.device)[None]
        # The network runs in inference mode; the matcher in no_grad only: its lazily
        # built tables are cached module-wide and must stay usable by autograd later.
        with torch.inference_mode():
            masked = apply_mask(img, self.mask, check_range=True)
        if not float(masked.abs().max()) > 0:
            return f"scan {scan.timestamp} is empty after masking"
        with torch.no_grad():
            return scan_features(masked, self.settings)

    # ------------------------------------------------------------------ public
    @property
    def lookahead(self) -> int:
        """Scans after ``current`` this estimator uses when given (``upcoming``): 0 or 1.

        1 with ``deskew.lookahead=1`` and the de-skew on: callers that replay a log pass
        the next scan as ``estimate(previous, current, upcoming=next)``.
        """
        dk = self.config.deskew
        return int(dk.lookahead) if dk.active else 0

    def estimate(
        self, previous: RadarScan | None, current: RadarScan, *, upcoming: RadarScan | None = None
    ) -> Estimate:
        """Pose of ``current`` in ``previous``'s frame, with ``C_xy`` and rotation scores.

        Args:
            previous: the earlier scan (``None``: the first scan, an invalid estimate).
            current: the later scan.
            upcoming: the scan after ``current``, used with :attr:`lookahead` 1 (each
                scan is then de-skewed with its own sweep's twist, read from the pair
                that starts at it); ignored otherwise. Without it a lookahead estimator
                gives the causal estimate, with ``info["lookahead"] = 0`` and the
                reason in ``info["lookahead_reason"]``.
        """
        if previous is None:
            return invalid_estimate(self.name, "no previous scan")
        if not self.lookahead:
            return self._causal(previous, current)
        if upcoming is None:
            est = self._preview(previous, current)
            return _flag_causal(est, "no upcoming scan (the last pair, or a streaming call)")
        check_scan_order(
            current.timestamp, upcoming.timestamp, f"upcoming scan {upcoming.timestamp}"
        )
        return self._smoothed(previous, current, upcoming)

    def _preview(self, previous: RadarScan, current: RadarScan) -> Estimate:
        """The causal estimate of a pair, computed once (the lookahead's preview).

        Also records the pair's *mean sweep rate* ``m = θ/dt + (ω̃_cur − ω̃_prev)/2``:
        an image de-skewed with a yaw rate off by ``δ`` is turned by about ``δ·dt/2``
        (its rows' mean time), so the matched yaw ``θ`` of images de-skewed with
        ``ω̃_prev``, ``ω̃_cur`` measures ``(ω_prev + ω_cur)/2 − (ω̃_cur − ω̃_prev)/2``
        of the two scans' own sweep rates.
        """
        key = (_scan_key(previous), _scan_key(current))
        hit = self._previews.get(key)
        if hit is not None:
            return hit[0]
        est = self._causal(previous, current)
        self._previews[key] = (est, previous, current)
        if len(self._previews) > 4:
            self._previews.pop(next(iter(self._previews)))
        dt = (current.timestamp - previous.timestamp) * 1e-6
        if est.valid and dt > 0:
            m = float(se2_log(est.mean)[2]) / dt + 0.5 * (
                self._motion.imaged_yaw_rate(current) - self._motion.imaged_yaw_rate(previous)
            )
            self._sweep_rates[key[1]] = (key[0], m, previous, current)
            if len(self._sweep_rates) > 4:
                self._sweep_rates.pop(next(iter(self._sweep_rates)))
        return est

    def _sweep_features(
        self, scan: RadarScan, nxt: RadarScan, pair: Estimate
    ) -> tuple[ScanFeatures | str, str, NDArray[np.float64] | None]:
        """``scan``'s features de-skewed with its own sweep's twist (``pair``: ``(scan, nxt)``).

        The yaw rate is the smoothed ``(m_before + m_after) / 2`` of the mean sweep rates
        of the pairs ending and starting at ``scan`` (exact for a yaw rate that changes
        linearly from scan to scan); at the start of a stream, where no pair ends at
        ``scan``, the linear extrapolation ``m_after − (m_next − m_after)/2`` from the
        pair after (``m_after`` alone if that is missing too). The linear velocity is
        the scan's Doppler fit, else the pair's.
        """
        key = (_scan_key(scan), _scan_key(nxt))
        hit = self._sweeps.get(key[0])
        if hit is not None and hit[0] == key:
            return hit[1], hit[2], hit[3]
        dt = (nxt.timestamp - scan.timestamp) * 1e-6
        tw = se2_log(pair.mean) / dt
        after = self._sweep_rates.get(key[1])
        before = self._sweep_rates.get(key[0])
        if after is not None and after[0] == key[0]:
            if before is not None:
                tw[2] = 0.5 * (before[1] + after[1])
            else:
                nxt_rate = [v[1] for v in self._sweep_rates.values() if v[0] == key[1]]
                tw[2] = after[1] - 0.5 * (nxt_rate[0] - after[1]) if nxt_rate else after[1]
        src, tw = self._motion.sweep_twist(scan, tw)
        feats = self._features(scan, tw)
        self._sweeps[key[0]] = (key, feats, src, tw, scan, nxt)
        if len(self._sweeps) > max(self.config.cache_size, 2):
            self._sweeps.pop(next(iter(self._sweeps)))
        return feats, src, tw

    def _smoothed(self, previous: RadarScan, current: RadarScan, upcoming: RadarScan) -> Estimate:
        """One-scan lookahead: both scans de-skewed with their own sweeps' twists.

        The pair ``(previous, current)`` was previewed in the step before (or is now,
        at the start of a log); the pair ``(current, upcoming)`` is previewed now and
        cached for the next step, and so is ``current``'s de-skewed image, which is
        ``previous``'s in the next step: a stream costs the causal estimate plus one
        image and one match per pair.
        """
        before = self._preview(previous, current)  # first: the causal stream's order
        if not before.valid:
            return _flag_causal(before, "the preview of this pair failed")
        after = self._preview(current, upcoming)
        if not after.valid:
            return _flag_causal(before, "the preview of the next pair failed")
        with torch.no_grad():
            fp, _, tw_p = self._sweep_features(previous, current, before)
            fc, src, tw_c = self._sweep_features(current, upcoming, after)
            if isinstance(fp, str) or isinstance(fc, str):
                return invalid_estimate(self.name, fp if isinstance(fp, str) else str(fc))
            res = match_features(fp, fc, self.settings)
        extra: dict[str, Any] = {"lookahead": 1, "deskew_source": src}
        if tw_c is not None:
            extra.update(
                deskew_vx=float(tw_c[0]), deskew_vy=float(tw_c[1]), deskew_yaw_rate=float(tw_c[2])
            )
        if tw_p is not None:
            extra["deskew_yaw_rate_previous"] = float(tw_p[2])
        return self._to_estimate(res, extra, _whole_profiles(fp, fc, res))

    def _causal(self, previous: RadarScan, current: RadarScan) -> Estimate:
        """The streaming estimate: ``current`` de-skewed with the predicted twist."""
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
            first = res.pose[0].double().cpu().numpy()
            if (
                self.config.deskew.active
                and self.config.deskew.refine
                and not refined
                and self._motion.needs_refine(first, dt, current)
            ):
                self._motion.observe(first, dt, current)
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
        extra = self._motion.info(current)
        if self.lookahead:
            extra["lookahead"] = 0
        est = self._to_estimate(res, extra, _whole_profiles(fp, fc, res))
        self._motion.observe(est.mean, dt, current)
        return est

    @property
    def uses_fused_feedback(self) -> bool:
        """Whether :meth:`observe_fused` changes later estimates (``deskew.fused_prior``)."""
        return self.config.deskew.active and self.config.deskew.fused_prior

    def observe_fused(
        self, previous: RadarScan, current: RadarScan, relative: NDArray[np.float64], dt_s: float
    ) -> None:
        """Pipeline hook: the fused pose of ``current`` in ``previous``'s frame.

        With ``deskew.fused_prior`` on, its twist (``log(relative) / dt_s``) replaces the
        matcher's own estimate as the prediction the next scan is de-skewed with (the
        issue's "previous fused estimate" velocity source).
        """
        if self.uses_fused_feedback:
            self._motion.observe(np.asarray(relative, dtype=np.float64), dt_s, current)

    def _to_estimate(
        self, res: Any, extra: dict[str, Any], whole: dict[str, ScoreGrid1D]
    ) -> Estimate:
        cfg = self.config
        pose = res.pose[0].double().cpu().numpy()
        support = res.translation.support.double().cpu().numpy()
        vol = res.volume[0].double().cpu().numpy()
        cov = np.zeros((3, 3))
        cov[:2, :2] = translation_covariance(
            vol, support, cfg.matcher.temperature, cfg.covariance_temperature
        )
        cov[2, 2] = float(res.theta_var[0])
        # Rotation scores over s ∈ [0, π) as a grid on the branch of the chosen θ.
        scores = res.rotation.scores[0].double().cpu().numpy()
        s = np.arange(scores.size) * res.rotation.step
        theta = pose[2]
        th = theta + (np.mod(s - theta + np.pi / 2, np.pi) - np.pi / 2)
        order = np.argsort(th)
        grids = {
            "txy": ScoreGrid2D(support, support, vol),
            "tx": ScoreGrid1D(support, vol.max(axis=1) / cfg.matcher.temperature),
            "ty": ScoreGrid1D(support, vol.max(axis=0) / cfg.matcher.temperature),
            "theta": ScoreGrid1D(th[order], scores[order] / cfg.matcher.rotation_temperature),
            **whole,
        }
        bp = res.branch_peaks[0].double().cpu().numpy()
        info = {
            "mode": cfg.mode,
            "peak": float(res.translation.peak[0]),
            "sharpness": float(res.translation.sharpness[0]),
            "rotation_peak": float(res.rotation.peak[0]),
            "flipped": bool(res.flipped[0]),
            "other_branch_peak": float(bp[1 - int(res.flipped[0])])
            if bp.size > 1
            else float("nan"),
            "soft_tx": float(res.translation.soft_t[0, 0]),
            "soft_ty": float(res.translation.soft_t[0, 1]),
            "resolution_m": cfg.resolution_m,
            **extra,
        }
        return Estimate(mean=pose, cov=cov, name=self.name, grids=grids, info=info)
