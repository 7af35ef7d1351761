"""Training configs of the two learned estimators, and the ``paper`` / ``cpu`` profiles.

Choices the paper leaves open are fields here, each with the value used and why:

- ``lr`` / ``batch_size`` / ``epochs``: Adam at 1e-3 (``cpu``) or 1e-4 (``paper``);
  batches of 16 / 32 scans (pairs for G); the ``cpu`` profile is meant to be stopped
  by ``--max-minutes``.
- ``rotation_weight``: weight of the θ L1 term against the translation terms (rad vs
  m); 1 for DAVE-NN (the paper regresses all three), 10 for G (a 0.1 rad error moves
  a point at 10 m by 1 m, the size of a translation error that matters).
- ``mirror_prob``: probability of the lateral mirror augmentation (flip y; the labels
  ``t_y`` and ``θ`` change sign; up/down chirp rows are never exchanged).
- Targets: DAVE-NN's target for scan k is the ground-truth motion over its own sweep,
  ``T_k → T_{k+1}`` (see :mod:`fusionodom.estimators.dave`); G is trained on the pair
  ``(k−1, k)`` against ``T_{k−1,k}``.
- ``max_translation_m`` (G's matcher window) and the soft-argmax ``temperature``: the
  matcher's settings (``matcher``); ``cpu`` uses 180 rotation bins at 128 px.
- G's images are the correlative estimator's own (:func:`~fusionodom.estimators.
  correlative.scan_image`) with the same ``conditioning`` and ``deskew`` settings as at
  inference; the checkpoint records them and ``create_estimator("correlative",
  mask=CKPT)`` adopts them. Both profiles de-skew with the matcher's previous estimate
  (``velocity_source="previous"``): the paper's masks use no Doppler velocity, and the
  benchmark's scan-matching rows are configured so. Both keep the second (``refine``)
  pass, which re-images the current scan with the pair's own estimate: without it a
  failed frame's motion distorts the next image, which then fails too (the ``cpu``
  profile trained without it, and its masks diverged: ``docs/results.md``, benchmark
  section). It costs little next to DAVE-NN: 5.8 against 6.0 scans/s for G's matcher
  plus DAVE-NN at the ``cpu`` profile (``benchmarks/bench_learned.py --profiles
  --threads 1``, a checkpoint with refine against one without, one torch thread, on
  the shared 2-core machine at load ≈ 6).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from fusionodom.errors import CheckedSettings, ConfigError, check_choice, setting
from fusionodom.estimators.correlative import CORRELATIVE_MODES, MatcherSettings
from fusionodom.estimators.learned import DaveInputConfig, DaveNetConfig, MaskNetConfig
from fusionodom.estimators.learned.checkpoint import as_plain
from fusionodom.estimators.learned.device import resolve_device
from fusionodom.radar.conditioning import ConditioningSettings
from fusionodom.radar.deskew import DeskewSettings

__all__ = ["PROFILES", "TASKS", "OptimConfig", "DaveTrainConfig", "MaskTrainConfig", "profile"]

PROFILES = ("paper", "cpu")
TASKS = ("dave", "mask")
#: Choices of :attr:`DaveTrainConfig.calibration`.
CALIBRATIONS = ("validation", "none")

#: Fields that may change between a run and its ``--resume`` without changing the model.
RESUMABLE = ("epochs", "num_workers", "device", "amp", "cache_samples")


@dataclass(frozen=True, kw_only=True)
class OptimConfig(CheckedSettings):
    """How a model is fitted (shared by both tasks).

    Attributes:
        lr: Adam learning rate.
        weight_decay: Adam weight decay.
        batch_size: scans (DAVE-NN) or scan pairs (G) per step and process.
        epochs: passes over the training set.
        seed: seeds the weights, the shuffling and the augmentation.
        num_workers: DataLoader worker processes decoding scans.
        device: ``cpu``, ``cuda`` or ``auto``.
        amp: automatic mixed precision on CUDA (ignored on the CPU).
        grad_clip: clip of the gradient norm (0: none).
        mirror_prob: probability of the lateral mirror augmentation.
        cache_samples: keep decoded samples in memory (per process) so that only the
            first epoch decodes scans; off for data sets larger than memory.
    """

    lr: float = setting(1e-3, above=0)
    weight_decay: float = 0.0
    batch_size: int = setting(16, above=0, integer=True)
    epochs: int = setting(30, above=0, integer=True)
    seed: int = 0
    num_workers: int = setting(0, at_least=0, integer=True)
    device: str = "auto"
    amp: bool = True
    grad_clip: float = 5.0
    mirror_prob: float = setting(0.5, at_least=0, at_most=1)
    cache_samples: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        resolve_device(self.device)


@dataclass(frozen=True, kw_only=True)
class DaveTrainConfig(CheckedSettings):
    """Training DAVE-NN.

    Attributes:
        net: the architecture.
        input: the input form.
        optim: the fitting.
        rotation_weight: weight of the θ L1 term.
        calibration: ``"validation"`` (default): after training, fit the calibration of
            the best checkpoint's distributions on the validation logs and store it in
            the checkpoint (:mod:`fusionodom.estimators.learned.calibration`);
            ``"none"``: leave them raw (the estimator then warns).
    """

    net: DaveNetConfig = field(default_factory=DaveNetConfig)
    input: DaveInputConfig = field(default_factory=DaveInputConfig)
    optim: OptimConfig = field(default_factory=OptimConfig)
    rotation_weight: float = setting(1.0, at_least=0)
    calibration: str = setting("validation", choices=CALIBRATIONS)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.input.channels != self.net.in_chans:
            object.__setattr__(
                self, "net", dataclasses.replace(self.net, in_chans=self.input.channels)
            )


@dataclass(frozen=True, kw_only=True)
class MaskTrainConfig(CheckedSettings):
    """Training the masking network G through the matcher.

    Attributes:
        net: the architecture of G.
        mode: the input variant (``2-channel-doppler`` is the paper's method).
        cart_pixels: Cartesian image size.
        resolution_m: Cartesian resolution (m/pixel).
        antialias_range: range anti-aliasing of the Cartesian conversion.
        conditioning: cleaning of the polar scan before the projection, as the
            correlative estimator's ``conditioning``.
        deskew: motion compensation of the images, as the estimator's ``deskew``; the
            body velocity is the scan's own Doppler fit (``velocity_source="auto"``)
            with the yaw rate of the ground truth where inference uses its estimate
            (:func:`fusionodom.train.datasets.training_twist`).
        matcher: the matcher's settings (its ``temperature`` is the soft-argmax τ).
        optim: the fitting.
        rotation_weight: weight of the θ L1 term.
    """

    net: MaskNetConfig = field(default_factory=MaskNetConfig)
    mode: str = setting("2-channel-doppler", choices=CORRELATIVE_MODES)
    cart_pixels: int = 128
    resolution_m: float = 0.5
    antialias_range: bool = True
    conditioning: ConditioningSettings = field(default_factory=ConditioningSettings)
    deskew: DeskewSettings = field(default_factory=DeskewSettings)
    matcher: MatcherSettings = field(default_factory=MatcherSettings)
    optim: OptimConfig = field(default_factory=OptimConfig)
    rotation_weight: float = setting(10.0, at_least=0)

    def __post_init__(self) -> None:
        super().__post_init__()
        for name, cls in (("conditioning", ConditioningSettings), ("deskew", DeskewSettings)):
            value = getattr(self, name)
            if isinstance(value, Mapping):  # from a checkpoint's plain config
                object.__setattr__(self, name, cls(**value))
            elif not isinstance(value, cls):
                raise ConfigError(f"mask training {name} must be a {cls.__name__}")
        chans = 2 if self.mode == "2-channel-doppler" else 1
        if self.net.in_chans != chans:
            object.__setattr__(self, "net", dataclasses.replace(self.net, in_chans=chans))
        m = dataclasses.replace(self.matcher, resolution_m=float(self.resolution_m))
        m.max_shift_px(self.cart_pixels)
        object.__setattr__(self, "matcher", m)

    def image_spec(self) -> dict[str, Any]:
        """The image settings a checkpoint records for the correlative estimator."""
        return {
            "mode": self.mode,
            "cart_pixels": self.cart_pixels,
            "resolution_m": float(self.resolution_m),
            "antialias_range": self.antialias_range,
            "conditioning": as_plain(self.conditioning),
            "deskew": as_plain(self.deskew),
        }


def profile(task: str, name: str) -> DaveTrainConfig | MaskTrainConfig:
    """The default config of ``task`` (``dave`` / ``mask``) for profile ``name``.

    ``paper``: the paper's sizes (EfficientNet-B0, 255 px, for a GPU). ``cpu``: small
    enough that the comparison trains on two CPU cores within an hour: DAVE-NN on the
    ``ncc`` front end (50 rows, each 4 azimuth pairs) with timm's small
    ``test_efficientnet`` (0.1 M weights; ``resnet10t`` trained at a quarter of the
    speed on this shared machine); G with timm's ``test_resnet`` encoder (BatchNorm: a
    batch of 8 pairs is 16 images) at 128 px, 0.5 m/px, 180 rotation bins and no 180°
    test (at 4 Hz no vehicle turns by more than 90° between scans).
    """
    check_choice("task", task, TASKS)
    check_choice("profile (--profile)", name, PROFILES)
    if task == "dave":
        if name == "paper":
            return DaveTrainConfig(
                net=DaveNetConfig(backbone="efficientnet_b0", norm="batch"),
                input=DaveInputConfig(kind="cartesian", cart_pixels=255, max_range_m=64.0),
                optim=OptimConfig(lr=1e-4, batch_size=32, epochs=50, num_workers=4),
            )
        return DaveTrainConfig(
            net=DaveNetConfig(backbone="test_efficientnet", norm="batch"),
            input=DaveInputConfig(kind="ncc", n_rows=50),
            optim=OptimConfig(lr=1e-3, batch_size=16, epochs=100, num_workers=1),
        )
    if name == "paper":
        return MaskTrainConfig(
            net=MaskNetConfig(backbone="efficientnet_b0", stride=8, aspp_channels=128),
            cart_pixels=255,
            resolution_m=0.5,
            deskew=DeskewSettings(velocity_source="previous"),
            matcher=MatcherSettings(max_translation_m=8.0, n_angles=720),
            optim=OptimConfig(lr=1e-4, batch_size=8, epochs=50, num_workers=4),
        )
    return MaskTrainConfig(
        net=MaskNetConfig(backbone="test_resnet", stride=8, aspp_channels=32, norm="batch"),
        cart_pixels=128,
        resolution_m=0.5,
        deskew=DeskewSettings(velocity_source="previous"),
        matcher=MatcherSettings(max_translation_m=8.0, n_angles=180, resolve_180=False),
        optim=OptimConfig(lr=1e-3, batch_size=8, epochs=100, num_workers=1),
    )
