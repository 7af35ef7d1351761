"""Tiny configurations and a tiny simulated log for the learned-estimator tests."""

from __future__ import annotations

from pathlib import Path

import torch

from fusionodom.estimators.correlative import MatcherSettings
from fusionodom.estimators.learned import (
    DaveInputConfig,
    DaveNet,
    DaveNetConfig,
    MaskNetConfig,
    save_checkpoint,
)
from fusionodom.estimators.learned.checkpoint import as_plain
from fusionodom.sim import SensorConfig, write_log
from fusionodom.train import DaveTrainConfig, MaskTrainConfig, OptimConfig

TINY_SENSOR = SensorConfig(num_azimuths=128, num_bins=512, bin_size_m=0.2)


def tiny_log(path: Path, seed: int, seconds: float = 2.5, route: str = "tunnel") -> Path:
    write_log(path, route=route, duration_s=seconds, seed=seed, sensor=TINY_SENSOR)
    return path


def tiny_optim(**kw) -> OptimConfig:
    base = dict(lr=3e-3, batch_size=4, epochs=2, seed=0, num_workers=0, device="cpu",
                mirror_prob=0.5)
    return OptimConfig(**{**base, **kw})


def tiny_dave(**optim) -> DaveTrainConfig:
    return DaveTrainConfig(
        net=DaveNetConfig(backbone="test_resnet", hidden=(32, 32), head_hidden=16, bins=31,
                          norm="batch"),
        input=DaveInputConfig(kind="ncc", n_rows=16, max_range_m=40.0, range_step_m=0.2,
                              max_lag=12),
        optim=tiny_optim(**optim),
    )


def tiny_mask(**optim) -> MaskTrainConfig:
    return MaskTrainConfig(
        net=MaskNetConfig(backbone="test_resnet", stride=8, aspp_channels=8, norm="group"),
        mode="2-channel-doppler",
        cart_pixels=64,
        resolution_m=0.5,
        matcher=MatcherSettings(max_translation_m=6.0, n_angles=90),
        optim=tiny_optim(**optim),
    )


def save_random_dave(path: Path, cfg: DaveTrainConfig, seed: int = 0) -> DaveNet:
    """An untrained DAVE-NN of ``cfg`` saved as a checkpoint without a calibration."""
    torch.manual_seed(seed)
    net = DaveNet(cfg.net)
    save_checkpoint(path, {"kind": "dave", "model": {"net": as_plain(cfg.net),
                                                      "input": as_plain(cfg.input)},
                           "state_dict": net.state_dict(), "train": as_plain(cfg)})
    return net.eval()
