"""The decoupled Fourier correlative matcher as a pure, batched, differentiable function.

Given two batches of Cartesian scans (``(B, N, N)``, forward up, right to the right),
:func:`match_images` returns the relative pose of the current scans in the previous
scans' frames and the score surfaces behind it:

1. prepare: remove the mean and taper radially (:mod:`.window`);
2. rotation: polar log-magnitude spectra, circular correlation over angle
   (:mod:`.fourier_rotation`), giving θ modulo π;
3. translation: rotate the current scan by θ and by θ + π (:mod:`.warp`), correlate
   each with the previous scan by FFT (:mod:`.translation`) and keep the branch with the
   higher correlation peak (this resolves the 180° ambiguity);
4. sub-pixel refinement of both peaks (:mod:`.peaks`), and a soft-argmax of both score
   surfaces (``MatchResult.soft_pose``), the pose used to train a mask through the
   matcher as in Masking by Moving: its gradient reaches every pixel of the images.

Everything is a torch operation on the inputs, so gradients flow from the pose back to
the images (and to a mask multiplied into them); only the integer arg-max choices are
piecewise constant. Per-scan work (steps 1–2 and the spectrum) is split out as
:func:`scan_features` so that callers can cache it for the next pair.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import torch
from torch import Tensor

from fusionodom.errors import CheckedSettings, ConfigError, setting
from fusionodom.estimators.correlative.fourier_rotation import (
    PolarSpectrumSpec,
    RotationResult,
    estimate_rotation,
    polar_log_spectrum,
)
from fusionodom.estimators.correlative.subpixel import (
    SubpixelSettings,
    refine_rotation_peak,
    refine_translation_peak,
)
from fusionodom.estimators.correlative.translation import (
    TranslationResult,
    estimate_translation,
    translation_volume,
)
from fusionodom.estimators.correlative.warp import rotate_images
from fusionodom.estimators.correlative.window import prepare_images

__all__ = [
    "MatcherSettings",
    "ScanFeatures",
    "MatchResult",
    "scan_features",
    "match_features",
    "match_images",
]


@dataclass(frozen=True, kw_only=True)
class MatcherSettings(CheckedSettings):
    """Settings of the Fourier matcher (units in the names).

    Attributes:
        resolution_m: metres per Cartesian pixel; ``None`` in a config whose owner
            derives it from its image geometry (``CorrelativeConfig`` does), and it must
            be set before matching.
        max_translation_m: half-width of the translation search window and of ``C_xy``.
        n_angles: rotation grid size over 180° (step ``π / n_angles``).
        min_radius_frac, max_radius_frac: band of spatial frequencies used for the
            rotation, as fractions of Nyquist.
        taper_inner_frac: radius (fraction of the half-width) where the radial taper
            starts to roll off.
        spectrum_blur_px: σ of the Gaussian smoothing of the power spectrum before the
            polar resampling (frequency pixels; see :mod:`.fourier_rotation`).
        spectrum_padding: zero-padding factor of the transforms (1 or 2): 2 samples the
            spectrum twice as finely and makes the translation correlation linear
            instead of circular, at four times the FFT cost.
        resolve_180: try θ and θ + π and keep the better translation peak; when
            ``False`` θ is taken in ``[−90°, 90°)``.
        flip_margin: θ + π (a turn of more than 90° between scans) is chosen only when
            its ``C_xy`` peak beats the other branch's by this much (correlation
            units): a scene symmetric under 180° (a straight tunnel) keeps the small turn.
        temperature: τ of ``softmax(C_xy / τ)`` for the translation covariance and the
            soft-argmax translation (correlation units).
        rotation_temperature: τ of ``softmax(c / τ)`` over the rotation scores for the
            θ variance and the soft-argmax θ (correlation units).
        subpixel: sub-pixel peak location (:mod:`.subpixel`, DFT upsampling of the
            local cross-power spectrum; ``upsample=1``: quadratic fit on the grid).
    """

    resolution_m: float | None = setting(None, above=0, optional=True)
    max_translation_m: float = setting(8.0, above=0)
    n_angles: int = setting(720, at_least=8, integer=True)
    min_radius_frac: float = 0.04
    max_radius_frac: float = 0.85
    taper_inner_frac: float = setting(0.7, at_least=0, below=1)
    spectrum_blur_px: float = setting(0.7, at_least=0)
    spectrum_padding: int = setting(1, choices=(1, 2))
    resolve_180: bool = True
    flip_margin: float = setting(0.02, at_least=0)
    temperature: float = setting(0.02, above=0)
    rotation_temperature: float = setting(0.002, above=0)
    subpixel: SubpixelSettings = SubpixelSettings()

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0 <= self.min_radius_frac < self.max_radius_frac <= 1:
            raise ConfigError(
                "need 0 <= min_radius_frac < max_radius_frac <= 1, got "
                f"{self.min_radius_frac}, {self.max_radius_frac}"
            )

    @property
    def resolution(self) -> float:
        """``resolution_m``, which must be set (m/pixel)."""
        if self.resolution_m is None:
            raise ConfigError(
                "MatcherSettings.resolution_m is not set; give the Cartesian resolution "
                "(m/pixel) of the images being matched"
            )
        return float(self.resolution_m)

    def max_shift_px(self, size: int) -> int:
        """Half-width ``K`` of the translation window in pixels for ``size``-pixel images."""
        k = int(round(self.max_translation_m / self.resolution))
        if not 1 <= k < size // 2:
            raise ConfigError(
                f"max_translation_m = {self.max_translation_m} m is {k} pixels at "
                f"{self.resolution_m} m/px; it must be between 1 and {size // 2 - 1} pixels "
                "for this image size (lower max_translation_m or coarsen the resolution)"
            )
        return k

    def polar_spec(self, size: int) -> PolarSpectrumSpec:
        """The polar spectrum sampling for ``size``-pixel images."""
        return PolarSpectrumSpec(
            size=self.fft_size(size),
            n_angles=self.n_angles,
            min_radius_frac=self.min_radius_frac,
            max_radius_frac=self.max_radius_frac,
            blur_px=self.spectrum_blur_px * self.spectrum_padding,
        )

    def fft_size(self, size: int) -> int:
        """Transform size for ``size``-pixel images (with the zero padding)."""
        return int(size) * self.spectrum_padding


@dataclass(frozen=True, eq=False)
class ScanFeatures:
    """Per-scan quantities of the matcher, reusable when the scan is matched again.

    Attributes:
        prepared: ``(B, N, N)`` mean-removed, tapered image ``a``.
        spectrum: ``(B, S, S/2+1)`` complex ``rfft2(a)`` at the transform size ``S``.
        norm: ``(B,)`` ``‖a‖``.
        polar: ``(B, n_r, n_angles)`` normalised polar log-magnitude spectrum.
    """

    prepared: Tensor
    spectrum: Tensor
    norm: Tensor
    polar: Tensor


@dataclass(frozen=True, eq=False)
class MatchResult:
    """The relative pose of a batch, with its score surfaces (torch tensors).

    Poses follow ``docs/conventions.md``: the current scan in the previous scan's
    frame, x forward, y right, θ clockwise seen from above (m, rad).

    The translation and rotation searches behind the pose are kept whole
    (:class:`TranslationResult`, :class:`RotationResult`) rather than copied field by
    field.

    Attributes:
        pose: ``(B, 3)`` refined ``(t_x, t_y, θ)``: ``translation.t`` and θ on the
            chosen 180° branch.
        soft_pose: ``(B, 3)`` soft-argmax ``(t_x, t_y, θ)``: the translation is
            ``translation.soft_t`` (the expectation of ``softmax(C_xy / τ)``, a smooth
            alternative to the refined peak for training), θ the expectation of
            ``softmax(c / τ_θ)`` on the circle about its arg-max (on the chosen 180°
            branch). Differentiable in every score.
        theta_var: ``(B,)`` (rad²) from the spread of ``softmax(c / τ_θ)``.
        volume: ``(B, 2K+1, 2K+1)`` ``C_xy`` of the chosen branch; rows ``t_x``, columns
            ``t_y``, both ``translation.support`` (ascending).
        translation: the translation search on the chosen branch: refined and soft
            peak, ``(B, 2, 2)`` covariance (m²) from the spread of
            ``softmax(C_xy / τ)``, ``peak`` (max of ``C_xy``), ``sharpness`` (max of
            the standardised ``C_xy``), ``support`` (``(2K+1,)`` shift values, m).
        rotation: the rotation search: ``scores`` ``(B, n_angles)`` ``c(s)``,
            ``s = j·step`` in ``[0, π)``, the grid ``step`` (rad), ``peak`` (max of
            ``c``); its ``theta`` is modulo π, before the 180° test.
        branch_peaks: ``(B, 2)`` the ``C_xy`` peak for θ and θ + π (``(B, 1)`` without the test).
        flipped: ``(B,)`` bool, whether θ + π won.
    """

    pose: Tensor
    soft_pose: Tensor
    theta_var: Tensor
    volume: Tensor
    translation: TranslationResult
    rotation: RotationResult
    branch_peaks: Tensor
    flipped: Tensor


def _check_images(images: Tensor, name: str) -> Tensor:
    if images.ndim == 2:
        images = images[None]
    if images.ndim != 3 or images.shape[-1] != images.shape[-2]:
        raise ConfigError(
            f"{name} must be (B, N, N) or (N, N) square images, got {tuple(images.shape)}"
        )
    if not images.is_floating_point():
        raise ConfigError(f"{name} must be a floating-point tensor, got {images.dtype}")
    return images


def scan_features(images: Tensor, settings: MatcherSettings) -> ScanFeatures:
    """Per-scan features of ``(B, N, N)`` images (steps 1–2 of the matcher)."""
    images = _check_images(images, "images")
    a = prepare_images(images, settings.taper_inner_frac)
    s = settings.fft_size(images.shape[-1])
    spec = torch.fft.rfft2(a, s=(s, s))
    polar = polar_log_spectrum(spec, settings.polar_spec(images.shape[-1]))
    norm = a.pow(2).sum((-1, -2)).sqrt()
    return ScanFeatures(prepared=a, spectrum=spec, norm=norm, polar=polar)


def _spread_1d(scores: Tensor, step: float, temperature: float) -> tuple[Tensor, Tensor]:
    """Mean and variance of ``softmax(scores / τ)`` on a circle.

    Returns:
        ``(mean, var)``: the ``(B,)`` expectation (rad, in ``[0, n·step)``) measured as a
        signed offset from the arg-max, and its variance (rad²) + step²/12.
    """
    n = scores.shape[-1]
    p = torch.softmax(scores / temperature, dim=-1)
    k = scores.argmax(-1)
    j = torch.arange(n, device=scores.device)
    # Signed circular distance (bins) to the arg-max, in [−n/2, n/2).
    d = torch.remainder(j[None, :] - k[:, None] + n // 2, n) - n // 2
    d = d.to(scores.dtype) * step
    m = (p * d).sum(-1)
    var = (p * (d - m[:, None]) ** 2).sum(-1) + step * step / 12.0
    return k.to(scores.dtype) * step + m, var


def _refine_rotation(
    polar_prev: Tensor, polar_cur: Tensor, rot: RotationResult, sub: SubpixelSettings
) -> RotationResult:
    """θ from the DFT-upsampled rotation scores (the same ``c(s)`` as ``rot.scores``)."""
    n = polar_prev.shape[-1]
    cross = torch.conj(torch.fft.rfft(polar_cur, dim=-1)) * torch.fft.rfft(polar_prev, dim=-1)
    pos = refine_rotation_peak(cross.mean(-2) / n, n, rot.scores.argmax(-1), sub)
    half = torch.pi / 2.0
    theta = torch.remainder(pos * rot.step + half, torch.pi) - half
    return replace(rot, theta=theta)


def _refine_translation(
    cross: Tensor, volume: Tensor, fs: int, k: int, settings: MatcherSettings
) -> Tensor:
    """``(B, 2)`` translation (m) from the DFT-upsampled correlation around the peak."""
    w = volume.shape[-1]
    flat = volume.reshape(volume.shape[0], -1).argmax(-1)
    i, j = flat // w - k, flat % w - k  # t_x, t_y in pixels (ascending volume axes)
    rc = refine_translation_peak(cross, fs, torch.stack([-i, j], -1), settings.subpixel)
    return torch.stack([-rc[:, 0], rc[:, 1]], -1) * settings.resolution


def match_features(prev: ScanFeatures, cur: ScanFeatures, settings: MatcherSettings) -> MatchResult:
    """Match current scans against previous scans given both scans' features."""
    if prev.prepared.shape != cur.prepared.shape:
        raise ConfigError(
            f"previous and current images differ in shape: {tuple(prev.prepared.shape)} vs "
            f"{tuple(cur.prepared.shape)}"
        )
    b, n, _ = cur.prepared.shape
    spec = settings.polar_spec(n)
    rot = estimate_rotation(prev.polar, cur.polar, spec.angle_step)
    if settings.subpixel.enabled:
        rot = _refine_rotation(prev.polar, cur.polar, rot, settings.subpixel)
    k = settings.max_shift_px(n)
    thetas = [rot.theta]
    if settings.resolve_180:
        thetas.append(torch.where(rot.theta < 0, rot.theta + torch.pi, rot.theta - torch.pi))
    nb = len(thetas)
    theta_all = torch.cat(thetas)  # (nb·B,)
    rotated = rotate_images(cur.prepared.repeat(nb, 1, 1), theta_all)
    fs = settings.fft_size(n)
    spec_rot = torch.fft.rfft2(rotated, s=(fs, fs))
    norm_rot = rotated.pow(2).sum((-1, -2)).sqrt()
    vol = translation_volume(
        prev.spectrum.repeat(nb, 1, 1), prev.norm.repeat(nb), spec_rot, norm_rot, fs, k
    )
    vol = vol.reshape(nb, b, 2 * k + 1, 2 * k + 1)
    branch_peaks = vol.reshape(nb, b, -1).amax(-1).T  # (B, nb)
    if nb > 1:
        choice = (branch_peaks[:, 1] > branch_peaks[:, 0] + settings.flip_margin).long()
    else:
        choice = torch.zeros(b, dtype=torch.long, device=vol.device)
    bi = torch.arange(b, device=vol.device)
    volume = vol[choice, bi]
    theta = theta_all.reshape(nb, b)[choice, bi]
    tr = estimate_translation(volume, settings.resolution, settings.temperature)
    if settings.subpixel.enabled:
        cross = prev.spectrum * torch.conj(spec_rot.reshape(nb, b, *spec_rot.shape[1:])[choice, bi])
        tr = replace(tr, t=_refine_translation(cross, volume, fs, k, settings))
    soft_s, theta_var = _spread_1d(rot.scores, rot.step, settings.rotation_temperature)
    # Soft θ = chosen θ (a constant here) + the circular offset of the expectation from
    # it, so that the 180° branch and the wrap at ±90° are those of the hard θ.
    half = torch.pi / 2.0
    offset = torch.remainder(soft_s - rot.theta.detach() + half, torch.pi) - half
    soft_theta = theta.detach() + offset
    pose = torch.cat([tr.t, theta[:, None]], -1)
    soft_pose = torch.cat([tr.soft_t, soft_theta[:, None]], -1)
    return MatchResult(
        pose=pose,
        soft_pose=soft_pose,
        theta_var=theta_var,
        volume=volume,
        translation=tr,
        rotation=rot,
        branch_peaks=branch_peaks,
        flipped=choice > 0,
    )


def match_images(prev: Tensor, cur: Tensor, settings: MatcherSettings) -> MatchResult:
    """Relative pose of ``cur`` in ``prev``'s frame for ``(B, N, N)`` (or ``(N, N)``) scans."""
    prev = _check_images(prev, "prev")
    cur = _check_images(cur, "cur")
    return match_features(scan_features(prev, settings), scan_features(cur, settings), settings)
