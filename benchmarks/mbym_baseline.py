"""A Masking-by-Moving-style matcher, for the speed benchmark only.

Barnes et al. (2020) search the rotation exhaustively: for every angle of a grid the
current scan is rotated and cross-correlated with the previous one (one FFT
correlation per angle), and the pose is the best (angle, shift). Fast-MbyM replaces the
search with the Fourier-magnitude rotation. This re-implements the exhaustive search
with the same building blocks as ``fusionodom.estimators.correlative`` (window, rotation
by ``grid_sample``, FFT translation volume, parabolic refinement, here also over the
angle grid), batched over angles, so the comparison measures the algorithm, not the
implementation. Not part of the library.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from fusionodom.estimators.correlative import (
    MatcherSettings,
    prepare_images,
    rotate_images,
    translation_volume,
)
from fusionodom.estimators.correlative.peaks import parabolic_offset, refine_peak_2d


def mbym_match(
    prev: Tensor,
    cur: Tensor,
    settings: MatcherSettings,
    max_rotation_deg: float,
    step_deg: float,
    chunk: int = 32,
) -> Tensor:
    """``(3,)`` pose ``(t_x, t_y, θ)`` of ``cur`` in ``prev``'s frame by exhaustive search.

    Args:
        prev, cur: ``(N, N)`` Cartesian scans.
        settings: resolution, translation window and taper (as the Fourier matcher).
        max_rotation_deg: the search covers ``[−max, max]``.
        step_deg: angle grid step.
        chunk: angles per batch (memory bound).
    """
    n = prev.shape[-1]
    k = settings.max_shift_px(n)
    a = prepare_images(prev[None], settings.taper_inner_frac)
    b = prepare_images(cur[None], settings.taper_inner_frac)
    spec_a = torch.fft.rfft2(a)
    norm_a = a.pow(2).sum((-1, -2)).sqrt()
    m = int(math.floor(max_rotation_deg / step_deg))
    angles = torch.arange(-m, m + 1, dtype=prev.dtype) * math.radians(step_deg)
    peaks, vols = [], []
    for i in range(0, angles.numel(), chunk):
        th = angles[i : i + chunk]
        rot = rotate_images(b.expand(th.numel(), -1, -1), th)
        spec_b = torch.fft.rfft2(rot)
        norm_b = rot.pow(2).sum((-1, -2)).sqrt()
        vol = translation_volume(
            spec_a.expand(th.numel(), -1, -1), norm_a.expand(th.numel()), spec_b, norm_b, n, k
        )
        peaks.append(vol.reshape(th.numel(), -1).amax(-1))
        vols.append(vol)
    peak = torch.cat(peaks)
    j = int(peak.argmax())
    off = torch.zeros((), dtype=prev.dtype)
    if 0 < j < peak.numel() - 1:
        off = parabolic_offset(peak[j - 1], peak[j], peak[j + 1])
    theta = (angles[j] + off * math.radians(step_deg)).to(prev.dtype)
    vol = torch.cat(vols)[j : j + 1]
    idx, o, _ = refine_peak_2d(vol)
    t = ((idx.to(prev.dtype) + o) - k)[0] * settings.resolution_m
    return torch.stack([t[0], t[1], theta])
