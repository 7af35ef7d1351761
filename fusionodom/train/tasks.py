"""What differs between training DAVE-NN and G: model, data, loss, checkpoint spec.

The loop (:mod:`.loop`) is shared; a task supplies the pieces. Both losses are L1 on
the regression output, as in the paper: DAVE-NN's soft-argmax means of its bins, and
the soft-argmax pose of the correlative matcher fed with G's masked scans.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch
from torch import Tensor, nn

from fusionodom.estimators.correlative import CorrelativeConfig, MaskedMatcher
from fusionodom.estimators.learned import DaveNet, MaskNet
from fusionodom.estimators.learned.checkpoint import as_plain
from fusionodom.metrics import CATASTROPHIC_TX_M
from fusionodom.train.config import DaveTrainConfig, MaskTrainConfig
from fusionodom.train.datasets import DaveScanDataset, MaskPairDataset

__all__ = ["DaveTask", "MaskTask", "make_task"]


def _weighted_l1(pred: Tensor, target: Tensor, rotation_weight: float) -> Tensor:
    w = torch.tensor([1.0, 1.0, rotation_weight], dtype=pred.dtype, device=pred.device)
    return ((pred - target).abs() * w).sum(-1).mean()


class DaveTask:
    """DAVE-NN on single scans."""

    kind = "dave"

    def __init__(self, config: DaveTrainConfig) -> None:
        self.config = config

    def build(self) -> nn.Module:
        """The model trained (and saved)."""
        return DaveNet(self.config.net)

    @staticmethod
    def saved(model: nn.Module) -> nn.Module:
        """The part of ``model`` whose weights the checkpoint holds."""
        return model

    def dataset(self, logs: Sequence[str | Path], train: bool) -> DaveScanDataset:
        """Training (augmented) or validation samples from ``logs``."""
        c = self.config
        return DaveScanDataset(
            logs,
            c.input,
            seed=c.optim.seed,
            mirror_prob=c.optim.mirror_prob if train else 0.0,
            cache=c.optim.cache_samples,
        )

    def loss(self, model: nn.Module, batch: Sequence[Tensor]) -> tuple[Tensor, dict[str, Tensor]]:
        """Mean weighted L1 of the soft-argmax, and per-sample errors for validation."""
        x, target = batch
        logits = model(x)
        net = model.module if hasattr(model, "module") else model
        pred = net.expectation(logits)
        err = (pred.detach() - target).abs()
        return _weighted_l1(pred, target, self.config.rotation_weight), {
            "sq_tx": err[:, 0] ** 2,
            "bad_tx": (err[:, 0] > CATASTROPHIC_TX_M).float(),
        }

    def model_spec(self) -> dict[str, Any]:
        """What inference needs to rebuild the model."""
        return {"net": as_plain(self.config.net), "input": as_plain(self.config.input)}


class MaskTask:
    """G trained through the differentiable correlative matcher on scan pairs."""

    kind = "mask"

    def __init__(self, config: MaskTrainConfig) -> None:
        self.config = config

    def build(self) -> nn.Module:
        """The matcher with G inside (only G has parameters)."""
        return MaskedMatcher(self.config.matcher, MaskNet(self.config.net))

    @staticmethod
    def saved(model: nn.Module) -> nn.Module:
        """G itself."""
        inner = model.module if hasattr(model, "module") else model
        return inner.mask

    def image_config(self) -> CorrelativeConfig:
        """The correlative estimator's image settings for this training."""
        c = self.config
        return CorrelativeConfig(
            mode=c.mode,
            cart_pixels=c.cart_pixels,
            cart_resolution_m=c.resolution_m,
            antialias_range=c.antialias_range,
            conditioning=c.conditioning,
            deskew=c.deskew,
            matcher=c.matcher,
        )

    def dataset(self, logs: Sequence[str | Path], train: bool) -> MaskPairDataset:
        """Training (augmented) or validation pairs from ``logs``."""
        c = self.config
        return MaskPairDataset(
            logs,
            self.image_config(),
            seed=c.optim.seed,
            mirror_prob=c.optim.mirror_prob if train else 0.0,
            cache=c.optim.cache_samples,
        )

    def loss(self, model: nn.Module, batch: Sequence[Tensor]) -> tuple[Tensor, dict[str, Tensor]]:
        """Weighted L1 of the matcher's soft-argmax pose; hard-pose errors for validation."""
        prev, cur, target = batch
        res = model(prev, cur)
        pred = res.soft_pose.float()
        err = (res.pose.detach().float() - target).abs()
        return _weighted_l1(pred, target, self.config.rotation_weight), {
            "sq_tx": err[:, 0] ** 2,
            "bad_tx": (err[:, 0] > CATASTROPHIC_TX_M).float(),
        }

    def model_spec(self) -> dict[str, Any]:
        """What inference needs: G's architecture and the images it was trained on."""
        return {"net": as_plain(self.config.net), "input": self.config.image_spec()}


def make_task(config: DaveTrainConfig | MaskTrainConfig) -> DaveTask | MaskTask:
    """The task of a config."""
    return DaveTask(config) if isinstance(config, DaveTrainConfig) else MaskTask(config)
