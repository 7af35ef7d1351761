"""Differentiable rotation of Cartesian scans about the sensor (``affine_grid``/``grid_sample``).

Pixel ``(row, col)`` is the point ``x = (c − row)·res`` (forward, up the page),
``y = (col − c)·res`` (right), ``c = (N − 1)/2`` (``docs/conventions.md``). PyTorch's
normalised sampling coordinates are ``u = y / h`` (along columns) and ``v = −x / h``
(along rows), ``h = N·res/2``, with ``align_corners=False``.
"""

from __future__ import annotations

import torch
import torch.nn.functional as nnf
from torch import Tensor

__all__ = ["rotate_images"]


def rotate_images(images: Tensor, theta: Tensor) -> Tensor:
    """Resample ``(B, N, N)`` images so that ``out(q) = img(R(θ)ᵀ q)``.

    ``R(θ) = [[cos θ, −sin θ], [sin θ, cos θ]]`` acts on body ``(x, y)``, θ clockwise
    seen from above. If ``img`` is the scan of a sensor with pose ``(0, 0, θ)`` in a
    frame P, the output is the same scene expressed with P's orientation. The map is
    bilinear and differentiable in both ``images`` and ``theta``; outside the image is 0.

    Derivation: an output point q = (x, y) has normalised ``(u, v) = (y, −x)/h``; the
    sample point ``p = Rᵀq = (c x + s y, −s x + c y)`` has ``u' = p_y/h = c·u + s·v`` and
    ``v' = −p_x/h = −s·u + c·v``.

    Args:
        images: ``(B, N, N)``.
        theta: ``(B,)`` angles (rad).
    """
    c, s = torch.cos(theta), torch.sin(theta)
    z = torch.zeros_like(c)
    mat = torch.stack([torch.stack([c, s, z], -1), torch.stack([-s, c, z], -1)], -2)
    grid = nnf.affine_grid(mat.to(images.dtype), list(images[:, None].shape), align_corners=False)
    out = nnf.grid_sample(
        images[:, None], grid, mode="bilinear", padding_mode="zeros", align_corners=False
    )
    return out[:, 0]
