"""The masking network G: a timm encoder with a DeepLabv3 ASPP decoder, sigmoid output.

The paper (Sec. IV) uses EfficientNet-B0 with an ASPP head. Here the encoder is any timm
model (``features_only``) read at one stride (8 by default: at 255 px a stride-32 map
is 8 × 8, too coarse for a per-pixel mask), torchvision's ``ASPP`` decodes it, a 1 × 1
convolution gives one logit per cell, and a bilinear upsampling to the input size and a
sigmoid give the mask in [0, 1]. Input channels follow the variant: 2 for
``2-channel-doppler`` (the mask sees both modulations), 1 otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
import torch.nn.functional as nnf
from torch import Tensor, nn

from fusionodom.errors import CheckedSettings, ConfigError, setting
from fusionodom.estimators.learned.backbone import NORMS, batchnorm_to_groupnorm, feature_backbone
from fusionodom.estimators.learned.checkpoint import load_checkpoint, load_weights

__all__ = ["MaskNetConfig", "MaskNet", "mask_from_checkpoint"]


@dataclass(frozen=True, kw_only=True)
class MaskNetConfig(CheckedSettings):
    """Architecture of G.

    Attributes:
        backbone: timm model name (``efficientnet_b0`` in the paper).
        in_chans: input channels (2 for ``2-channel-doppler``, else 1).
        stride: output stride of the encoder feature map used (2, 4, 8, 16 or 32).
        aspp_channels: channels of the ASPP branches.
        atrous_rates: dilation rates of the three ASPP 3 × 3 branches.
        norm: ``batch`` or ``group`` normalisation (in the encoder and the ASPP).
        init_bias: initial bias of the output logit (sigmoid(2) ≈ 0.88: the untrained
            mask passes most of the scan, so training starts at the raw matcher).
    """

    backbone: str = "efficientnet_b0"
    in_chans: int = setting(2, choices=(1, 2))
    stride: int = 8
    aspp_channels: int = setting(64, at_least=4, integer=True)
    atrous_rates: tuple[int, int, int] = (2, 4, 6)
    norm: str = setting("batch", choices=NORMS)
    init_bias: float = 2.0

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "atrous_rates", tuple(int(r) for r in self.atrous_rates))
        if len(self.atrous_rates) != 3 or min(self.atrous_rates) < 1:
            raise ConfigError(f"atrous_rates must be three rates >= 1, got {self.atrous_rates}")


class MaskNet(nn.Module):
    """``(B, in_chans, H, W)`` scans in [0, 1] → ``(B, 1, H, W)`` mask in [0, 1]."""

    def __init__(self, config: MaskNetConfig) -> None:
        # torchvision loads here, not when fusionodom is imported.
        from torchvision.models.segmentation.deeplabv3 import ASPP

        super().__init__()
        self.config = config
        self.encoder, ch = feature_backbone(config.backbone, config.in_chans, config.stride,
                                            config.norm)
        aspp = ASPP(ch, list(config.atrous_rates), config.aspp_channels)
        self.decoder = batchnorm_to_groupnorm(aspp) if config.norm == "group" else aspp
        self.head = nn.Conv2d(config.aspp_channels, 1, kernel_size=1)
        nn.init.normal_(self.head.weight, std=0.01)
        nn.init.constant_(self.head.bias, config.init_bias)

    def logits(self, images: Tensor) -> Tensor:
        """``(B, 1, H, W)`` mask logits."""
        if images.ndim != 4 or images.shape[1] != self.config.in_chans:
            raise ConfigError(
                f"the mask network takes (B, {self.config.in_chans}, H, W) images, got "
                f"{tuple(images.shape)}"
            )
        feats = self.encoder(images)[0]
        z = self.head(self.decoder(feats))
        return nnf.interpolate(z, size=images.shape[-2:], mode="bilinear", align_corners=False)

    def forward(self, images: Tensor) -> Tensor:
        """The mask ``sigmoid(logits)``."""
        return torch.sigmoid(self.logits(images))


def mask_from_checkpoint(path: str | Path) -> tuple[MaskNet, dict[str, Any]]:
    """The trained G of a ``mask`` checkpoint, in eval mode, and its image settings.

    Returns:
        The network and the ``model.input`` dict of the checkpoint (the correlative
        ``mode``, ``cart_pixels``, ``resolution_m``, ``antialias_range`` it was trained on).

    Raises:
        ConfigError: not a mask checkpoint, or weights that do not fit its architecture.
    """
    ck = load_checkpoint(path, "mask")
    try:
        net = MaskNet(MaskNetConfig(**ck["model"]["net"]))
    except (KeyError, TypeError) as exc:
        raise ConfigError(
            f"{path}: the checkpoint's model config is not a mask network ({exc})"
        ) from exc
    load_weights(net, ck["state_dict"], str(path))
    return net.eval(), dict(ck["model"]["input"])
