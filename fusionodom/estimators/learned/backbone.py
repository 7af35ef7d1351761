"""timm backbones by name for the learned estimators (never downloaded: ``pretrained=False``).

Two forms: a pooled feature vector (DAVE-NN, ``num_classes=0``) and a feature map at a
chosen stride (the mask network's encoder, ``features_only``). ``norm="group"`` swaps
every BatchNorm for a GroupNorm: with the small batches a CPU can afford, batch
statistics are too noisy (the issue's prototypes diverged at batch 8) while GroupNorm
does not depend on the batch at all, and it keeps training and evaluation identical.
"""

from __future__ import annotations

from torch import nn

from fusionodom.errors import ConfigError, check_choice

__all__ = ["NORMS", "pooled_backbone", "feature_backbone", "batchnorm_to_groupnorm"]

NORMS = ("batch", "group")


def _groups(channels: int, max_groups: int = 8) -> int:
    # At least two channels per group: a 1 × 1 map (ASPP's pooling branch) still normalises.
    g = max(1, min(max_groups, channels // 2))
    while channels % g:
        g -= 1
    return g


def batchnorm_to_groupnorm(module: nn.Module) -> nn.Module:
    """Replace every ``BatchNorm2d`` in ``module`` (in place) by a ``GroupNorm``.

    timm's fused ``BatchNormAct2d`` becomes a ``GroupNormAct`` that keeps its activation.
    """
    from timm.layers import BatchNormAct2d, GroupNormAct  # timm loads only when a model does
    for name, child in module.named_children():
        if isinstance(child, BatchNormAct2d):
            c = child.num_features
            gn = GroupNormAct(c, num_groups=_groups(c), apply_act=False)
            gn.act, gn.drop = child.act, child.drop
            setattr(module, name, gn)
        elif isinstance(child, nn.BatchNorm2d):
            c = child.num_features
            setattr(module, name, nn.GroupNorm(_groups(c), c, affine=True))
        else:
            batchnorm_to_groupnorm(child)
    return module


def _create(name: str, norm: str, **kwargs: object) -> nn.Module:
    check_choice("norm", norm, NORMS)
    import timm  # here, not at module level: importing fusionodom must not pay for timm

    try:
        model = timm.create_model(name, pretrained=False, **kwargs)
    except (RuntimeError, ValueError, TypeError) as exc:
        raise ConfigError(
            f"timm cannot build backbone {name!r} ({exc}); use a timm model name such as "
            "efficientnet_b0, mobilenetv3_small_100 or resnet10t"
        ) from exc
    return batchnorm_to_groupnorm(model) if norm == "group" else model


def pooled_backbone(name: str, in_chans: int, norm: str = "batch") -> tuple[nn.Module, int]:
    """A timm model that maps ``(B, in_chans, H, W)`` to ``(B, F)`` pooled features."""
    model = _create(name, norm, num_classes=0, in_chans=in_chans)
    # Models with a conv head after pooling (MobileNetV3) output head_hidden_size.
    width = getattr(model, "head_hidden_size", None) or model.num_features
    return model, int(width)


def feature_backbone(
    name: str, in_chans: int, stride: int, norm: str = "batch"
) -> tuple[nn.Module, int]:
    """A timm ``features_only`` encoder returning the one feature map at ``stride``.

    Returns:
        The encoder (its forward returns a list of one tensor) and its channel count.
    """
    probe = _create(name, "batch", features_only=True, in_chans=in_chans)
    reductions = list(probe.feature_info.reduction())
    if stride not in reductions:
        raise ConfigError(
            f"backbone {name!r} has feature maps at strides {reductions}, not {stride}"
        )
    idx = reductions.index(stride)
    model = _create(name, norm, features_only=True, in_chans=in_chans, out_indices=(idx,))
    return model, int(model.feature_info.channels()[0])
