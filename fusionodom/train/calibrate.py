"""Calibrating a trained DAVE-NN on validation logs (run at the end of every training).

:func:`calibrate_checkpoint` runs the checkpoint's network over the validation scans,
fits :func:`~fusionodom.estimators.learned.calibration.fit_dave_calibration` and writes
the result into the checkpoint (``calibration``). :func:`fusionodom.train.fit` calls it
on the best checkpoint when the config's ``calibration`` is ``"validation"``; it also
serves a checkpoint trained before calibration existed (on the validation logs its
``logs["val"]`` records, or others given). Never give it test logs: what it fits on is
what the calibration promises for.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn
from torch.utils.data import DataLoader

from fusionodom.errors import ConfigError
from fusionodom.estimators.learned import DaveCalibration, fit_dave_calibration
from fusionodom.estimators.learned.checkpoint import load_checkpoint, save_checkpoint
from fusionodom.estimators.learned.dave_net import dave_from_data
from fusionodom.train.datasets import DaveScanDataset

__all__ = ["calibrate_checkpoint", "network_outputs"]

log = logging.getLogger(__name__)


def network_outputs(
    net: nn.Module, batches: Iterable[Sequence[torch.Tensor]], device: torch.device
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(N, 3, B)`` logits (float32 inference, no autocast) and ``(N, 3)`` targets."""
    net.eval()
    logits, targets = [], []
    with torch.no_grad():
        for x, y in batches:
            logits.append(net(x.to(device)).float().cpu().double().numpy())
            targets.append(y.double().numpy())
    if not logits:
        raise ConfigError("no validation samples to calibrate on")
    return np.concatenate(logits), np.concatenate(targets)


def calibrate_checkpoint(
    path: str | Path,
    val_logs: Sequence[str | Path] | None = None,
    out: str | Path | None = None,
    *,
    device: str | torch.device = "cpu",
    batches: Iterable[Sequence[torch.Tensor]] | None = None,
    batch_size: int = 32,
) -> DaveCalibration:
    """Fit DAVE-NN's calibration on validation logs and store it in the checkpoint.

    Args:
        path: a ``dave`` checkpoint.
        val_logs: validation logs with ground truth; default the ones the checkpoint
            records (``logs["val"]``). Never test logs.
        out: where to write the calibrated checkpoint (default: over ``path``,
            atomically).
        device: torch device of the network.
        batches: ``(x, target)`` batches of those logs' scans to use instead of reading
            them (the training loop passes its validation loader, whose workers hold
            the decoded scans).
        batch_size: scans per forward pass when reading the logs.

    Returns:
        The fitted calibration (also in the checkpoint's ``calibration``).

    Raises:
        ConfigError: not a dave checkpoint, or no validation logs.
    """
    ck = load_checkpoint(path, "dave")
    if val_logs is None:
        val_logs = list(ck.get("logs", {}).get("val", []))
    if not val_logs:
        raise ConfigError(f"{path}: no validation logs given or recorded to calibrate on")
    dev = torch.device(device)
    net, inp = dave_from_data(ck, str(path))
    net.to(dev)
    if batches is None:
        batches = DataLoader(DaveScanDataset(val_logs, inp), batch_size=batch_size)
    logits, targets = network_outputs(net, batches, dev)
    cal = fit_dave_calibration(
        logits, net.config.supports().double().numpy(), targets, [str(p) for p in val_logs]
    )
    save_checkpoint(out if out is not None else path, {**ck, "calibration": cal.to_plain()})
    log.info("dave calibration on %d validation scans: %s", logits.shape[0], cal.describe())
    return cal
