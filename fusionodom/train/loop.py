"""One training loop for one CPU, one GPU (mixed precision) and many processes.

Launched plainly (``fusionodom train ...``) it runs in one process. Launched by
``torchrun --nproc_per_node N -m fusionodom train ...`` (environment ``WORLD_SIZE`` >
1) every process joins a process group (``gloo`` on the CPU, ``nccl`` on GPUs), wraps
the model in ``DistributedDataParallel`` and reads its share of the data through a
``DistributedSampler``; a single process uses the same sampler with one replica, so the
code path is the same. Across nodes nothing changes (torchrun sets the environment).

Each epoch: shuffled training (Adam; on CUDA with ``autocast`` and a ``GradScaler``),
then validation over the validation logs, summed over processes. Rank 0 writes
``OUT`` (the best validation loss so far), ``OUT.last.pt`` (the latest state, what
``--resume`` continues) and ``OUT.loss.png`` (the curves). A checkpoint holds the
weights, the optimiser and scaler states, the epoch, the history, the full config and
the package version, and torch's RNG state, so a resumed run continues the same loss
curve exactly (on the CPU, where the kernels are deterministic).

DAVE-NN (config ``calibration="validation"``, the default) is then calibrated: rank 0
fits its distributions' temperature and variance on the validation logs
(:func:`~fusionodom.train.calibrate.calibrate_checkpoint`) and writes the result into
``OUT`` (``calibration``; ``OUT.last.pt`` stays the raw training state a ``--resume``
continues, and a resumed run calibrates again at its end).

``max_minutes`` ends the run early: the current epoch stops after the step that
crosses the limit, is validated and saved like any other (marked ``partial``).
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
import torch.distributed as dist
from torch import nn
from torch.nn.parallel import DistributedDataParallel
from torch.utils.data import DataLoader, DistributedSampler, Sampler
from tqdm import tqdm

from fusionodom.errors import ConfigError
from fusionodom.estimators.learned.checkpoint import (
    as_plain,
    config_differences,
    load_checkpoint,
    load_weights,
    save_checkpoint,
)
from fusionodom.estimators.learned.device import resolve_device
from fusionodom.train.calibrate import calibrate_checkpoint
from fusionodom.train.config import RESUMABLE, DaveTrainConfig, MaskTrainConfig
from fusionodom.train.curves import plot_loss_curves
from fusionodom.train.datasets import EpochKeys, ShardSampler
from fusionodom.train.tasks import make_task

__all__ = ["FitResult", "fit", "last_path"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class FitResult:
    """What a run did.

    Attributes:
        best: path of the best checkpoint (lowest validation loss).
        last: path of the latest checkpoint.
        history: per epoch: ``epoch``, ``train_loss``, ``val_loss``, ``val_tx_rms_m``,
            ``val_bad_tx`` (frames with |t_x error| > 1 m), ``scans_per_s``,
            ``partial``, and ``step_losses``.
        epochs: epochs completed in total (including resumed ones).
        model: the trained network in this process (DAVE-NN, or G), on its device.
        calibration: DAVE-NN's fitted calibration as stored in ``best`` (per head the
            temperature, variance scale and floor, and the validation statistics before
            and after); ``None`` for G, with ``calibration="none"``, and on ranks > 0.
    """

    best: Path
    last: Path
    history: list[dict[str, Any]]
    epochs: int
    model: nn.Module
    calibration: dict[str, Any] | None = None


def last_path(out: str | Path) -> Path:
    """Where the latest state of a run writing ``out`` goes (``CKPT.last.pt``)."""
    out = Path(out)
    return out.with_name(out.stem + ".last" + (out.suffix or ".pt"))


def _distributed(device_opt: str) -> tuple[int, int, torch.device]:
    """Join the process group when launched by torchrun; ``(rank, world, device)``."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    device = resolve_device(device_opt)
    if world <= 1:
        return 0, 1, device
    local = int(os.environ.get("LOCAL_RANK", "0"))
    if device.type == "cuda":
        device = torch.device("cuda", local)
        torch.cuda.set_device(device)
    if not dist.is_initialized():
        dist.init_process_group("nccl" if device.type == "cuda" else "gloo")
    return dist.get_rank(), dist.get_world_size(), device


def _to(batch: Sequence[torch.Tensor], device: torch.device) -> list[torch.Tensor]:
    return [t.to(device, non_blocking=True) for t in batch]


def _check_resume(ck: dict[str, Any], config: Any, kind: str, path: Path) -> None:
    stored = dict(ck["train"])
    given = as_plain(config)
    for d in (stored, given):
        for key in RESUMABLE:
            d.get("optim", {}).pop(key, None)
        # Calibration runs after training and does not change the weights (checkpoints
        # from before the option have no such field).
        d.pop("calibration", None)
    diff = config_differences(stored, given)
    if diff:
        raise ConfigError(
            f"--resume {path}: the checkpoint was trained with another {kind} config; "
            f"differences: {'; '.join(diff[:6])}{' …' if len(diff) > 6 else ''}. Resume "
            "with the same options (only epochs, max-minutes, workers, device and amp "
            "may change) or start a new run"
        )


def fit(
    config: DaveTrainConfig | MaskTrainConfig,
    train_logs: Sequence[str | Path],
    val_logs: Sequence[str | Path],
    out: str | Path,
    *,
    resume: str | Path | None = None,
    max_minutes: float | None = None,
    max_steps: int | None = None,
    progress: bool = True,
) -> FitResult:
    """Train ``config``'s model on ``train_logs``, validating on ``val_logs`` each epoch.

    Args:
        config: a :class:`DaveTrainConfig` or :class:`MaskTrainConfig`.
        train_logs: training log directories (with ground truth).
        val_logs: validation log directories (with ground truth).
        out: path of the best checkpoint (``.pt``).
        resume: a checkpoint of this config to continue from.
        max_minutes: wall-clock budget of this run (minutes).
        max_steps: stop after this many optimiser steps in this run (tests, benchmarks).
        progress: show a tqdm bar (rank 0).

    Raises:
        ConfigError: bad logs, or a resume checkpoint of another config.
    """
    task = make_task(config)
    opt_cfg = config.optim
    rank, world, device = _distributed(opt_cfg.device)
    torch.manual_seed(opt_cfg.seed)
    if device.type == "cpu":
        torch.use_deterministic_algorithms(True, warn_only=True)
    model = task.build().to(device)
    train_set = task.dataset(train_logs, train=True)
    val_set = task.dataset(val_logs, train=False)
    params = [p for p in model.parameters() if p.requires_grad]
    optim = torch.optim.Adam(params, lr=opt_cfg.lr, weight_decay=opt_cfg.weight_decay)
    use_amp = bool(opt_cfg.amp and device.type == "cuda")
    scaler = torch.amp.GradScaler("cuda", enabled=use_amp)
    history: list[dict[str, Any]] = []
    start_epoch, best_val = 0, math.inf
    if resume is not None:
        ck = load_checkpoint(resume, task.kind)
        _check_resume(ck, config, task.kind, Path(resume))
        load_weights(task.saved(model), ck["state_dict"], str(resume))
        optim.load_state_dict(ck["optimizer"])
        if ck.get("scaler"):
            scaler.load_state_dict(ck["scaler"])
        torch.set_rng_state(ck["rng"])
        start_epoch, history = int(ck["epoch"]), list(ck["history"])
        best_val = float(ck["best_val"])
    ddp = DistributedDataParallel(model) if world > 1 else model
    out = Path(out)
    last = last_path(out)
    train_sampler = EpochKeys(
        DistributedSampler(train_set, num_replicas=world, rank=rank, shuffle=True,
                           seed=opt_cfg.seed)
    )
    val_sampler = EpochKeys(ShardSampler(len(val_set), rank, world))
    t_start = time.perf_counter()
    steps = 0
    stop = False

    def loader(ds: Any, sampler: Sampler, train: bool) -> DataLoader:
        # Created once: persistent workers keep their decoded-sample caches across epochs.
        # Training drops a last, short batch (BatchNorm cannot normalise one sample on a
        # 1 × 1 map; the shuffle changes which samples wait for the next epoch).
        return DataLoader(
            ds,
            batch_size=opt_cfg.batch_size,
            sampler=sampler,
            num_workers=opt_cfg.num_workers,
            pin_memory=device.type == "cuda",
            drop_last=train and len(sampler) >= opt_cfg.batch_size,
            generator=torch.Generator().manual_seed(opt_cfg.seed),
            persistent_workers=opt_cfg.num_workers > 0,
        )

    train_loader = loader(train_set, train_sampler, train=True)
    val_loader = loader(val_set, val_sampler, train=False)
    for epoch in range(start_epoch, opt_cfg.epochs):
        train_sampler.set_epoch(epoch)
        ddp.train()
        step_losses: list[float] = []
        seen, t_epoch = 0, time.perf_counter()
        bar = tqdm(
            train_loader,
            desc=f"{task.kind} epoch {epoch + 1}/{opt_cfg.epochs}",
            disable=not progress or rank != 0,
            unit="batch",
            leave=False,
        )
        for batch in bar:
            batch = _to(batch, device)
            optim.zero_grad(set_to_none=True)
            with torch.autocast(device.type, enabled=use_amp):
                loss, _ = task.loss(ddp, batch)
            scaler.scale(loss).backward()
            if opt_cfg.grad_clip > 0:
                scaler.unscale_(optim)
                nn.utils.clip_grad_norm_(params, opt_cfg.grad_clip)
            scaler.step(optim)
            scaler.update()
            step_losses.append(float(loss.detach()))
            seen += batch[0].shape[0] * world
            steps += 1
            rate = seen / max(time.perf_counter() - t_epoch, 1e-9)
            bar.set_postfix(loss=f"{step_losses[-1]:.3f}", scans_s=f"{rate:.1f}")
            over_time = max_minutes is not None and (
                time.perf_counter() - t_start > 60.0 * max_minutes
            )
            if over_time or (max_steps is not None and steps >= max_steps):
                stop = True
                break
        bar.close()
        train_rate = seen / max(time.perf_counter() - t_epoch, 1e-9)
        val = _validate(task, ddp, val_loader, device, use_amp)
        entry = {
            "epoch": epoch + 1,
            "train_loss": float(sum(step_losses) / max(len(step_losses), 1)),
            **val,
            "scans_per_s": train_rate,
            "partial": stop and len(step_losses) < len(train_loader),
            "step_losses": step_losses,
        }
        history.append(entry)
        improved = val["val_loss"] < best_val
        best_val = min(best_val, val["val_loss"])
        if rank == 0:
            payload = {
                "kind": task.kind,
                "model": task.model_spec(),
                "train": as_plain(config),
                "state_dict": {
                    k: v.detach().cpu() for k, v in task.saved(model).state_dict().items()
                },
                "optimizer": optim.state_dict(),
                "scaler": scaler.state_dict() if use_amp else {},
                "epoch": epoch + 1,
                "history": history,
                "best_val": best_val,
                "rng": torch.get_rng_state(),
                "logs": {"train": [str(p) for p in train_logs], "val": [str(p) for p in val_logs]},
            }
            save_checkpoint(last, payload)
            if improved or not out.exists():
                save_checkpoint(out, payload)
            plot_loss_curves(history, out.with_name(out.stem + ".loss.png"), title=task.kind)
            msg = (
                f"{task.kind} epoch {epoch + 1}: train {entry['train_loss']:.4f}, val "
                f"{val['val_loss']:.4f}, val t_x RMS {val['val_tx_rms_m']:.3f} m, "
                f"{int(val['val_bad_tx'])} frames > 1 m, {train_rate:.1f} scans/s"
                f"{' (best)' if improved else ''}{' (partial epoch)' if entry['partial'] else ''}"
            )
            if progress:
                tqdm.write(msg)
            log.info(msg)
        if stop:
            break
    calibration = None
    if rank == 0 and history and getattr(config, "calibration", "none") == "validation":
        # The validation loader's workers hold the decoded scans; with several processes
        # it holds only this rank's shard, so the logs are read again.
        cal = calibrate_checkpoint(
            out, val_logs, device=device, batches=val_loader if world == 1 else None,
            batch_size=opt_cfg.batch_size,
        )
        calibration = cal.to_plain()
        msg = f"{task.kind} calibration (validation logs): {cal.describe()}"
        if progress:
            tqdm.write(msg)
        log.info(msg)
    if world > 1:
        dist.barrier()
    return FitResult(
        best=out, last=last, history=history, epochs=len(history), model=task.saved(model),
        calibration=calibration,
    )


def _validate(
    task: Any, model: nn.Module, loader: DataLoader, device: torch.device, use_amp: bool
) -> dict[str, float]:
    """Loss and t_x errors over the validation set (summed over processes)."""
    model.eval()
    sums = torch.zeros(4, dtype=torch.float64, device=device)  # loss·n, n, Σ err², bad
    with torch.no_grad():
        for batch in loader:
            batch = _to(batch, device)
            with torch.autocast(device.type, enabled=use_amp):
                loss, extra = task.loss(model, batch)
            n = batch[0].shape[0]
            sums += torch.stack([
                loss.double() * n,
                torch.tensor(float(n), dtype=torch.float64, device=device),
                extra["sq_tx"].double().sum(),
                extra["bad_tx"].double().sum(),
            ])
    if dist.is_initialized():
        dist.all_reduce(sums)
    n = max(float(sums[1]), 1.0)
    return {
        "val_loss": float(sums[0]) / n,
        "val_tx_rms_m": math.sqrt(float(sums[2]) / n),
        "val_bad_tx": float(sums[3]),
        "val_samples": float(sums[1]),
    }
