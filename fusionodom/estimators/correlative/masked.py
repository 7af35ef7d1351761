"""The batched, differentiable seam of the correlative matcher: masks in, poses out.

:class:`MaskedMatcher` is an ``nn.Module`` whose :meth:`~MaskedMatcher.forward` takes
two ``(B, C, H, W)`` image batches (the previous and the current scans), masks each
*on its own* with the same mask network (Siamese, shared weights), and matches them
with :func:`~fusionodom.estimators.correlative.matcher.match_features`. Everything is a
torch operation, so an L1 loss on ``MatchResult.soft_pose`` (the soft-argmax pose)
trains the mask from odometry alone, as in Masking by Moving and the paper's Sec. IV-A.

Masking rule (the paper's ``2-channel-doppler``): the mask sees all ``C`` channels and
returns ``(B, 1, H, W)`` (or ``(B, C, H, W)``, of which channel 0 is used) in [0, 1];
it multiplies channel 0, the image that is matched. Without a mask, channel 0 is
matched as it is (the ``raw`` baseline).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import torch
from torch import Tensor, nn

from fusionodom.errors import EstimatorError
from fusionodom.estimators.correlative.matcher import (
    MatcherSettings,
    MatchResult,
    ScanFeatures,
    match_features,
    scan_features,
)

__all__ = ["MaskedMatcher", "apply_mask"]


def apply_mask(
    images: Tensor, mask: Callable[[Tensor], Tensor] | None, check_range: bool = False
) -> Tensor:
    """The ``(B, H, W)`` image to match: channel 0 of ``(B, C, H, W)`` times the mask.

    Args:
        images: ``(B, C, H, W)`` scans.
        mask: the mask hook or network, or ``None`` (channel 0 as it is).
        check_range: also check that the mask lies in [0, 1] (a device sync; for
            inference on hooks of unknown origin).

    Raises:
        EstimatorError: the mask returns something other than a tensor of the image's
            batch and size (or, with ``check_range``, values outside [0, 1]).
    """
    if images.ndim != 4:
        raise EstimatorError(f"images must be (B, C, H, W), got {tuple(images.shape)}")
    if mask is None:
        return images[:, 0]
    m = mask(images)
    if not isinstance(m, Tensor):
        raise EstimatorError(f"the mask returned {type(m).__name__}, expected a torch.Tensor")
    if m.ndim == 3:
        m = m[:, None]
    if m.ndim != 4 or m.shape[0] != images.shape[0] or m.shape[-2:] != images.shape[-2:]:
        raise EstimatorError(
            f"the mask must return (B, 1, H, W) masks of the image size {tuple(images.shape)}, "
            f"got {tuple(m.shape)}"
        )
    if check_range:
        lo, hi = float(m.min()), float(m.max())
        if not (math.isfinite(lo + hi) and lo >= 0.0 and hi <= 1.0):
            raise EstimatorError(f"the mask must return values in [0, 1], got [{lo}, {hi}]")
    return images[:, 0] * m[:, 0].to(images.dtype)


class MaskedMatcher(nn.Module):
    """Mask both scans of a pair with one network, then match them (differentiable).

    Args:
        settings: the matcher's settings (``resolution_m`` set).
        mask: the mask network (an ``nn.Module``, so its parameters are this module's),
            or ``None`` for raw scans.
    """

    def __init__(self, settings: MatcherSettings, mask: nn.Module | None = None) -> None:
        super().__init__()
        settings.resolution  # noqa: B018 - raises if the resolution is not set
        self.settings = settings
        self.mask = mask

    def masked(self, images: Tensor) -> Tensor:
        """``(B, H, W)`` masked channel 0 of ``(B, C, H, W)`` images."""
        return apply_mask(images, self.mask)

    def features(self, images: Tensor) -> ScanFeatures:
        """Per-scan matcher features of masked ``(B, C, H, W)`` images (cacheable)."""
        return scan_features(self.masked(images), self.settings)

    def forward(self, prev: Tensor, cur: Tensor) -> MatchResult:
        """Pose of each ``cur`` scan in its ``prev`` scan's frame, ``(B, C, H, W)`` each."""
        if prev.shape != cur.shape:
            raise EstimatorError(
                f"previous and current batches differ: {tuple(prev.shape)} vs {tuple(cur.shape)}"
            )
        # One pass of the mask over both batches (the Siamese pair shares weights).
        both = self.features(torch.cat([prev, cur]))
        b = prev.shape[0]
        fp = ScanFeatures(both.prepared[:b], both.spectrum[:b], both.norm[:b], both.polar[:b])
        fc = ScanFeatures(both.prepared[b:], both.spectrum[b:], both.norm[b:], both.polar[b:])
        return match_features(fp, fc, self.settings)
