"""Differentiable peak location on score curves and volumes.

The integer arg-max of a score is piecewise constant, so its gradient is zero almost
everywhere. Sub-bin refinement makes the location a smooth function of the scores next
to the peak: fitting a parabola through the peak value ``y₀`` and its neighbours
``y₋``, ``y₊`` gives the offset

    δ = ½ (y₋ − y₊) / (y₋ − 2 y₀ + y₊),   clamped to [−½, ½],

which is differentiable in the three scores (and so in the images that produced them).
In 2-D the same idea uses the full quadratic (with the cross term) through the 3 × 3
neighbourhood (:func:`refine_peak_2d`). The soft alternatives (softmax expectation and
second moments) describe the whole surface and are used for the covariance.
"""

from __future__ import annotations

import torch
from torch import Tensor

__all__ = ["parabolic_offset", "refine_peak_1d", "refine_peak_2d", "softmax_moments_2d"]


def parabolic_offset(ym: Tensor, y0: Tensor, yp: Tensor) -> Tensor:
    """Sub-bin offset of a parabola's vertex through ``(−1, ym), (0, y0), (1, yp)``.

    Returns ``0`` where the three points are not concave (a flat or ill-posed peak), and
    clamps to ``[−0.5, 0.5]`` (the true peak is within half a bin of the arg-max).
    """
    denom = ym - 2.0 * y0 + yp
    concave = denom < 0
    safe = torch.where(concave, denom, -torch.ones_like(denom))
    delta = 0.5 * (ym - yp) / safe
    return torch.where(concave, delta.clamp(-0.5, 0.5), torch.zeros_like(delta))


def refine_peak_1d(scores: Tensor, circular: bool = False) -> tuple[Tensor, Tensor, Tensor]:
    """Arg-max of ``(B, n)`` scores with parabolic sub-bin refinement.

    Args:
        scores: ``(B, n)`` scores.
        circular: neighbours wrap around (a periodic axis such as rotation).

    Returns:
        ``(index, offset, peak)``: the ``(B,)`` integer arg-max (long), the ``(B,)``
        sub-bin offset in ``[−0.5, 0.5]`` (differentiable), and the ``(B,)`` peak score.
        At a non-circular border the offset is 0.
    """
    n = scores.shape[-1]
    k = scores.argmax(dim=-1)
    if circular:
        km, kp = (k - 1) % n, (k + 1) % n
    else:
        km, kp = (k - 1).clamp(0, n - 1), (k + 1).clamp(0, n - 1)
    g = lambda idx: scores.gather(-1, idx[:, None])[:, 0]  # noqa: E731
    y0, ym, yp = g(k), g(km), g(kp)
    off = parabolic_offset(ym, y0, yp)
    if not circular:
        inside = (k > 0) & (k < n - 1)
        off = torch.where(inside, off, torch.zeros_like(off))
    return k, off, y0


def refine_peak_2d(volume: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Arg-max of ``(B, h, w)`` volumes with a 2-D quadratic sub-pixel refinement.

    Around the integer peak the volume is approximated by the quadratic with the same
    central finite differences: gradient ``g = (∂_r, ∂_c)`` and Hessian
    ``H = [[∂_rr, ∂_rc], [∂_rc, ∂_cc]]`` from the 3 × 3 neighbourhood. Its vertex
    ``δ = −H⁻¹ g`` (clamped to ±1 pixel) also locates peaks elongated along a diagonal
    (a wall at 45°), where separable 1-D parabolas are biased. Where ``H`` is not
    negative definite, or at the border, the separable parabolic offsets are used.

    Returns:
        ``(index, offset, peak)``: ``(B, 2)`` integer (row, col) of the arg-max, ``(B, 2)``
        sub-pixel offsets along (row, col), and the ``(B,)`` peak value.
    """
    b, h, w = volume.shape
    flat = volume.reshape(b, -1).argmax(dim=-1)
    r, c = flat // w, flat % w
    bi = torch.arange(b, device=volume.device)

    def at(dr: int, dc: int) -> Tensor:
        return volume[bi, (r + dr).clamp(0, h - 1), (c + dc).clamp(0, w - 1)]

    y0 = at(0, 0)
    inside = (r > 0) & (r < h - 1) & (c > 0) & (c < w - 1)
    off_r = parabolic_offset(at(-1, 0), y0, at(1, 0))
    off_c = parabolic_offset(at(0, -1), y0, at(0, 1))
    gr = 0.5 * (at(1, 0) - at(-1, 0))
    gc = 0.5 * (at(0, 1) - at(0, -1))
    hrr = at(1, 0) - 2.0 * y0 + at(-1, 0)
    hcc = at(0, 1) - 2.0 * y0 + at(0, -1)
    hrc = 0.25 * (at(1, 1) - at(1, -1) - at(-1, 1) + at(-1, -1))
    det = hrr * hcc - hrc * hrc
    quad = inside & (hrr < 0) & (det > 0)
    sd = torch.where(quad, det, torch.ones_like(det))
    q_r = (-(hcc * gr - hrc * gc) / sd).clamp(-1.0, 1.0)
    q_c = (-(hrr * gc - hrc * gr) / sd).clamp(-1.0, 1.0)
    zero = torch.zeros_like(off_r)
    off_r = torch.where(quad, q_r, torch.where(inside, off_r, zero))
    off_c = torch.where(quad, q_c, torch.where(inside, off_c, zero))
    return torch.stack([r, c], -1), torch.stack([off_r, off_c], -1), y0


def softmax_moments_2d(
    logits: Tensor, coords_r: Tensor, coords_c: Tensor, temperature: float
) -> tuple[Tensor, Tensor]:
    """Mean and covariance of ``p = softmax(logits / τ)`` over a 2-D grid.

    Args:
        logits: ``(B, h, w)``.
        coords_r: ``(h,)`` coordinate of each row.
        coords_c: ``(w,)`` coordinate of each column.
        temperature: softmax temperature τ > 0.

    Returns:
        ``(mean, cov)``: ``(B, 2)`` ``E[(r, c)]`` and ``(B, 2, 2)`` covariance in the
        coordinates' units.
    """
    b, h, w = logits.shape
    p = torch.softmax(logits.reshape(b, -1) / temperature, dim=-1).reshape(b, h, w)
    pr, pc = p.sum(-1), p.sum(-2)  # marginals (B, h), (B, w)
    mr = (pr * coords_r).sum(-1)
    mc = (pc * coords_c).sum(-1)
    dr = coords_r[None, :] - mr[:, None]
    dc = coords_c[None, :] - mc[:, None]
    vrr = (pr * dr * dr).sum(-1)
    vcc = (pc * dc * dc).sum(-1)
    vrc = (p * dr[:, :, None] * dc[:, None, :]).sum((-1, -2))
    cov = torch.stack([torch.stack([vrr, vrc], -1), torch.stack([vrc, vcc], -1)], -2)
    return torch.stack([mr, mc], -1), cov
