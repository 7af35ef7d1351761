"""Preparation of Cartesian scans for Fourier matching: mean removal and a radial taper.

The discrete Fourier transform treats an image as periodic. A radar image cut by the
square border would put the border's straight edges into the spectrum, where they do
not rotate with the scene and pull the rotation estimate towards 0°, and the circular
correlation would wrap content across the border. A radially symmetric taper ``w``
(1 inside, a cosine roll-off to 0 at the inscribed circle) removes both: the prepared
image is

    a = w · (Z − Σ w Z / Σ w),

i.e. the image minus its window-weighted mean (the noise floor, which carries no
motion information), then tapered. Because ``w`` is rotation invariant, rotating a
prepared image equals preparing the rotated image inside the circle.
"""

from __future__ import annotations

from functools import lru_cache

import torch
from torch import Tensor

__all__ = ["radial_taper", "prepare_images"]


@lru_cache(maxsize=16)
def _taper_cpu(size: int, inner_frac: float) -> Tensor:
    c = (size - 1) / 2.0
    ax = torch.arange(size, dtype=torch.float64) - c
    r = torch.sqrt(ax[:, None] ** 2 + ax[None, :] ** 2) / (size / 2.0)
    t = ((r - inner_frac) / max(1.0 - inner_frac, 1e-6)).clamp(0.0, 1.0)
    return 0.5 * (1.0 + torch.cos(torch.pi * t))  # 1 → 0 between inner_frac and 1


def radial_taper(
    size: int, inner_frac: float, *, device: torch.device, dtype: torch.dtype
) -> Tensor:
    """``(size, size)`` window: 1 for radius ≤ ``inner_frac``·size/2, cosine to 0 at size/2."""
    return _taper_cpu(int(size), float(inner_frac)).to(device=device, dtype=dtype)


def prepare_images(images: Tensor, inner_frac: float) -> Tensor:
    """``(B, N, N)`` images → mean-removed, radially tapered images (same shape)."""
    w = radial_taper(images.shape[-1], inner_frac, device=images.device, dtype=images.dtype)
    mean = (images * w).sum((-1, -2), keepdim=True) / w.sum()
    return (images - mean) * w
