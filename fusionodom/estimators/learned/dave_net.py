"""DAVE-NN: motion from one Doppler scan by classification over bins, then soft-argmax.

After the paper (Sec. IV-B, after Ruiz et al. 2018): a timm backbone's pooled features
→ linear layers ``[512, 1024, 512, 256, 128]`` with ReLU → three heads (one per
``t_x``, ``t_y``, ``θ``), each ``Linear(128, 256) → ReLU → Linear(256, 127)``, whose
outputs are logits over 127 bins on the supports t_x ∈ [−1, 5] m, t_y ∈ [−1, 1] m,
θ ∈ [−0.5, 0.5] rad. The estimate of each component is the softmax-weighted mean of
the bin centres, trained with L1 on that mean (no classification loss).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import torch
from torch import Tensor, nn

from fusionodom.errors import CheckedSettings, ConfigError, setting
from fusionodom.estimators.learned.backbone import NORMS, pooled_backbone
from fusionodom.estimators.learned.calibration import AXES, DaveCalibration
from fusionodom.estimators.learned.checkpoint import load_checkpoint, load_weights
from fusionodom.estimators.learned.dave_input import DaveInputConfig

__all__ = [
    "AXES", "DaveNetConfig", "DaveNet", "dave_from_checkpoint", "dave_from_data", "load_dave",
]

log = logging.getLogger(__name__)


@dataclass(frozen=True, kw_only=True)
class DaveNetConfig(CheckedSettings):
    """Architecture of DAVE-NN.

    Attributes:
        backbone: timm model name (``efficientnet_b0`` in the paper).
        in_chans: input channels (2 for the Cartesian/polar forms, 1 for ``ncc``).
        hidden: sizes of the shared linear layers.
        head_hidden: hidden size of each head.
        bins: bins per head.
        tx_support_m, ty_support_m, theta_support_rad: ``(low, high)`` bin-centre range.
        norm: ``batch`` or ``group`` normalisation in the backbone.
    """

    backbone: str = "efficientnet_b0"
    in_chans: int = 2
    hidden: tuple[int, ...] = (512, 1024, 512, 256, 128)
    head_hidden: int = 256
    bins: int = setting(127, at_least=2, integer=True)
    tx_support_m: tuple[float, float] = (-1.0, 5.0)
    ty_support_m: tuple[float, float] = (-1.0, 1.0)
    theta_support_rad: tuple[float, float] = (-0.5, 0.5)
    norm: str = setting("batch", choices=NORMS)

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        for name in ("tx_support_m", "ty_support_m", "theta_support_rad"):
            lo, hi = (float(v) for v in getattr(self, name))
            if not hi > lo:
                raise ConfigError(f"{name} must be (low, high) with high > low, got {(lo, hi)}")
            object.__setattr__(self, name, (lo, hi))
        if not self.hidden or min(self.hidden) < 1:
            raise ConfigError(f"hidden must be positive layer sizes, got {self.hidden}")

    def supports(self) -> Tensor:
        """``(3, bins)`` bin centres of t_x (m), t_y (m), θ (rad)."""
        return torch.stack(
            [
                torch.linspace(*self.tx_support_m, self.bins),
                torch.linspace(*self.ty_support_m, self.bins),
                torch.linspace(*self.theta_support_rad, self.bins),
            ]
        )


class DaveNet(nn.Module):
    """``(B, in_chans, H, W)`` → ``(B, 3, bins)`` logits over ``(t_x, t_y, θ)``."""

    def __init__(self, config: DaveNetConfig) -> None:
        super().__init__()
        self.config = config
        self.backbone, feat = pooled_backbone(config.backbone, config.in_chans, config.norm)
        layers: list[nn.Module] = []
        width = feat
        for h in config.hidden:
            layers += [nn.Linear(width, h), nn.ReLU(inplace=True)]
            width = h
        self.trunk = nn.Sequential(*layers)
        self.heads = nn.ModuleList(
            nn.Sequential(
                nn.Linear(width, config.head_hidden),
                nn.ReLU(inplace=True),
                nn.Linear(config.head_hidden, config.bins),
            )
            for _ in AXES
        )
        self.register_buffer("support", config.supports(), persistent=False)

    def forward(self, x: Tensor) -> Tensor:
        """The ``(B, 3, bins)`` logits."""
        if x.ndim != 4 or x.shape[1] != self.config.in_chans:
            raise ConfigError(
                f"DAVE-NN takes (B, {self.config.in_chans}, H, W) inputs, got {tuple(x.shape)}"
            )
        z = self.trunk(self.backbone(x))
        return torch.stack([head(z) for head in self.heads], 1)

    def expectation(self, logits: Tensor) -> Tensor:
        """``(B, 3)`` softmax-weighted mean of the bin centres (the regression output)."""
        p = torch.softmax(logits.float(), dim=-1)
        return (p * self.support).sum(-1)


def dave_from_checkpoint(path: str | Path) -> tuple[DaveNet, DaveInputConfig]:
    """The trained DAVE-NN of a ``dave`` checkpoint, in eval mode, and its input config.

    Raises:
        ConfigError: not a DAVE-NN checkpoint, or weights that do not fit its architecture.
    """
    net, inp, _ = load_dave(path)
    return net, inp


def dave_from_data(ck: dict, where: str) -> tuple[DaveNet, DaveInputConfig]:
    """The DAVE-NN (eval mode, weights loaded) and input config of a loaded checkpoint.

    Raises:
        ConfigError: a model config that is not DAVE-NN's, or weights that do not fit.
    """
    try:
        net = DaveNet(DaveNetConfig(**ck["model"]["net"]))
        inp = DaveInputConfig(**ck["model"]["input"])
    except (KeyError, TypeError) as exc:
        raise ConfigError(
            f"{where}: the checkpoint's model config is not DAVE-NN's ({exc})"
        ) from exc
    if inp.channels != net.config.in_chans:
        raise ConfigError(
            f"{where}: input {inp.kind!r} has {inp.channels} channels but the network takes "
            f"{net.config.in_chans}"
        )
    load_weights(net, ck["state_dict"], where)
    return net.eval(), inp


def load_dave(path: str | Path) -> tuple[DaveNet, DaveInputConfig, DaveCalibration]:
    """:func:`dave_from_checkpoint` and the checkpoint's calibration.

    A checkpoint written before calibration existed gives the identity (the network's
    raw distributions) and logs a ``WARNING:`` line.

    Raises:
        ConfigError: not a DAVE-NN checkpoint, weights that do not fit its architecture,
            or an unreadable calibration.
    """
    ck = load_checkpoint(path, "dave")
    net, inp = dave_from_data(ck, str(path))
    stored = ck.get("calibration")
    if stored is None:
        log.warning(
            "WARNING: dave checkpoint %s is uncalibrated (written before the validation "
            "calibration existed): its covariances are the network's raw bin spreads, "
            "over-confident where it fails; retrain it, or calibrate it with "
            "fusionodom.train.calibrate_checkpoint", path,
        )
        calibration = DaveCalibration()
    else:
        calibration = DaveCalibration.from_plain(stored, str(path))
    return net.eval(), inp, calibration
