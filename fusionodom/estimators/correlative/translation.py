"""Translation by normalised FFT cross-correlation of rotation-compensated scans.

Once the current scan is rotated into the previous scan's orientation,
``Z'_t(q) = Z_t(Rᵀ q)``, the static scene obeys ``Z'_t(q) = Z_{t−1}(q + t)``: a pure shift
by the translation ``t = (t_x, t_y)`` of the relative pose. The correlation volume

    C_xy(t) = Σ_q a(q + t) · b(q) / (‖a‖ ‖b‖),   a = prep(Z_{t−1}), b = prep(Z'_t),

(the paper's ``T_{[R|t]}(Z_{t−1}) ⋆ Z_t``, Eq. 3, at the found R) peaks at the true
``t`` and lies in ``[−1, 1]``; it is computed for all shifts at once as
``irfft2(rfft2(a) · conj(rfft2(b)))`` and cut to the search window ``|t_x|, |t_y| ≤ K``
pixels. In pixel indices a shift ``t`` is ``(Δrow, Δcol) = (−t_x, t_y) / res``.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from fusionodom.estimators.correlative.peaks import refine_peak_2d, softmax_moments_2d

__all__ = ["translation_volume", "TranslationResult", "estimate_translation"]


def translation_volume(
    spectrum_prev: Tensor,
    norm_prev: Tensor,
    spectrum_cur: Tensor,
    norm_cur: Tensor,
    size: int,
    max_shift_px: int,
) -> Tensor:
    """The normalised correlation volume ``C_xy`` over ``|shift| ≤ max_shift_px``.

    Args:
        spectrum_prev: ``(B, N, N/2+1)`` ``rfft2`` of the prepared previous scan.
        norm_prev: ``(B,)`` its L2 norm ``‖a‖``.
        spectrum_cur: ``(B, N, N/2+1)`` ``rfft2`` of the prepared, rotated current scan.
        norm_cur: ``(B,)`` its L2 norm ``‖b‖``.
        size: ``N``.
        max_shift_px: ``K``.

    Returns:
        ``(B, 2K+1, 2K+1)`` volume; entry ``[i, j]`` is the shift
        ``t_x = (i − K)·res`` (forward), ``t_y = (j − K)·res`` (right), both ascending.
    """
    corr = torch.fft.irfft2(spectrum_prev * torch.conj(spectrum_cur), s=(size, size))
    k = int(max_shift_px)
    steps = torch.arange(-k, k + 1, device=corr.device)
    rows = (-steps) % size  # t_x ascending ⇔ Δrow = −t_x/res descending
    cols = steps % size
    vol = corr[:, rows][:, :, cols]
    return vol / (norm_prev * norm_cur).clamp_min(1e-12)[:, None, None]


@dataclass(frozen=True, eq=False)
class TranslationResult:
    """Translation search of a batch (all in metres, previous scan's frame).

    Attributes:
        t: ``(B, 2)`` refined peak ``(t_x, t_y)`` (m).
        soft_t: ``(B, 2)`` expectation of ``softmax(C_xy / τ)`` (m).
        cov: ``(B, 2, 2)`` covariance of ``softmax(C_xy / τ)`` about its mean, plus the
            grid quantisation ``res²/12`` on the diagonal (m²).
        peak: ``(B,)`` the maximum of ``C_xy`` (a normalised correlation).
        sharpness: ``(B,)`` the peak of the standardised volume ``(C − mean) / std``
            (the normalisation of the paper's fusion, Section IV-C).
        support: ``(2K+1,)`` shift values (m) of the volume's rows and columns.
    """

    t: Tensor
    soft_t: Tensor
    cov: Tensor
    peak: Tensor
    sharpness: Tensor
    support: Tensor


def estimate_translation(
    volume: Tensor, resolution: float, temperature: float
) -> TranslationResult:
    """Peak and spread of a correlation volume from :func:`translation_volume`.

    The spread reads the volume as a distribution over the shift,
    ``p(t) = softmax(C_xy(t) / τ)`` (τ in correlation units), and takes its second
    moments about its mean. A single sharp peak concentrates ``p`` within a pixel; a
    ridge (a tunnel: walls without structure along the track) spreads it along the
    ridge, so the variance along the track becomes large instead of the peak being
    trusted. ``τ`` sets the scale of this confidence; it is not a calibrated noise model.
    """
    b, h, w = volume.shape
    k = (h - 1) // 2
    support = (torch.arange(h, device=volume.device, dtype=volume.dtype) - k) * resolution
    idx, off, peak = refine_peak_2d(volume)
    t = ((idx.to(volume.dtype) + off) - k) * resolution
    soft_t, cov = softmax_moments_2d(volume, support, support, temperature)
    cov = cov + torch.eye(2, dtype=cov.dtype, device=cov.device) * (resolution**2 / 12.0)
    flat = volume.reshape(b, -1)
    sharp = (peak - flat.mean(-1)) / flat.std(-1).clamp_min(1e-12)
    return TranslationResult(
        t=t, soft_t=soft_t, cov=cov, peak=peak, sharpness=sharp, support=support
    )
