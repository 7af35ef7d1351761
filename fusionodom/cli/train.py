"""``fusionodom train dave|mask``: train DAVE-NN or the masking network G on radar logs."""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

from fusionodom.cli.options import add_progress_option
from fusionodom.errors import ConfigError, OutputExistsError
from fusionodom.estimators.correlative import CORRELATIVE_MODES
from fusionodom.estimators.learned import DAVE_INPUTS
from fusionodom.io import is_log_dir
from fusionodom.train import PROFILES, DaveTrainConfig, MaskTrainConfig, fit, last_path, profile

__all__ = ["add_arguments", "config_from_args"]


def _log_dirs(paths: list[str], what: str) -> list[Path]:
    """Each argument is a log, or a directory of logs (e.g. ``data/sim/train``)."""
    out: list[Path] = []
    for p in map(Path, paths):
        if is_log_dir(p):
            out.append(p)
        elif p.is_dir() and (found := sorted(c for c in p.iterdir() if is_log_dir(c))):
            out.extend(found)
        else:
            raise ConfigError(f"{what} {p}: not a radar log nor a directory of logs")
    return out


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--logs", nargs="+", required=True, metavar="DIR",
                   help="training logs (each a log, or a directory of logs), with gt/")
    p.add_argument("--val", nargs="+", required=True, metavar="DIR",
                   help="validation logs (other seeds than --logs; never the test logs)")
    p.add_argument("--out", required=True, metavar="CKPT.pt",
                   help="best checkpoint; CKPT.last.pt (latest state) and CKPT.loss.png "
                   "(loss curves) are written next to it")
    p.add_argument("--profile", choices=PROFILES, default="cpu",
                   help="sizes: 'paper' (EfficientNet-B0, 255 px, for a GPU) or 'cpu' (small "
                   "backbone and input for 2 CPU cores); default cpu")
    p.add_argument("--max-minutes", type=float, default=None, metavar="M",
                   help="stop after M minutes (the epoch is validated and saved); default: none")
    p.add_argument("--epochs", type=int, default=None, metavar="N",
                   help="epochs (default: the profile's, 100 for cpu, 50 for paper)")
    p.add_argument("--batch-size", type=int, default=None, metavar="B",
                   help="samples per step and process (default: the profile's)")
    p.add_argument("--lr", type=float, default=None, help="Adam learning rate (default: profile's)")
    p.add_argument("--backbone", default=None, metavar="NAME",
                   help="timm backbone name, pretrained=False (default: the profile's)")
    p.add_argument("--norm", choices=("batch", "group"), default=None,
                   help="normalisation layers (default: the profile's)")
    p.add_argument("--seed", type=int, default=None, help="seed of weights, shuffling and "
                   "augmentation (default 0)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="DataLoader workers decoding scans (default: the profile's)")
    p.add_argument("--device", choices=("cpu", "cuda", "auto"), default=None,
                   help="where to train (default auto: the GPU if there is one)")
    p.add_argument("--no-amp", action="store_true", help="no mixed precision on CUDA")
    p.add_argument("--resume", default=None, metavar="CKPT",
                   help="continue the run saved in CKPT (normally OUT.last.pt) with the same "
                   "options")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out")
    add_progress_option(p)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Fill the ``train`` subcommand's parser: description, options, ``func``."""
    p.description = (
        "Train a learned estimator on radar logs with ground truth (simulated or real). "
        "One code path for a CPU, a GPU (mixed precision) and many processes: "
        "`torchrun --nproc_per_node N -m fusionodom train ...` trains with "
        "DistributedDataParallel (gloo on CPU, NCCL on GPUs)."
    )
    tsub = p.add_subparsers(dest="task", metavar="TASK", required=True)
    d = tsub.add_parser("dave", help="DAVE-NN: motion from one Doppler scan",
                        description="Train DAVE-NN (L1 on the soft-argmax of its bins).")
    _add_common(d)
    d.add_argument("--input", choices=DAVE_INPUTS, default=None,
                   help="input form: cartesian (the paper's 2-channel image), polar "
                   "(2-channel, range at fine resolution) or ncc (up/down channels compared "
                   "explicitly first); default: the profile's (ncc for cpu, cartesian for paper)")
    d.set_defaults(func=_train)
    m = tsub.add_parser("mask", help="the masking network G, trained through the matcher",
                        description="Train G through the differentiable correlative matcher "
                        "(L1 on its soft-argmax pose).")
    _add_common(m)
    m.add_argument("--input", choices=CORRELATIVE_MODES, default=None,
                   help="variant: 2-channel-doppler (the paper's method; default), "
                   "no-doppler-400, no-doppler-200 or full-scan")
    m.set_defaults(func=_train)


def config_from_args(args: argparse.Namespace) -> DaveTrainConfig | MaskTrainConfig:
    """The profile's config with the command-line options applied."""
    cfg = profile(args.task, args.profile)
    optim = {k: v for k, v in {
        "epochs": args.epochs, "batch_size": args.batch_size, "lr": args.lr, "seed": args.seed,
        "num_workers": args.workers, "device": args.device,
    }.items() if v is not None}
    if args.no_amp:
        optim["amp"] = False
    net = {k: v for k, v in {"backbone": args.backbone, "norm": args.norm}.items()
           if v is not None}
    changes: dict = {"optim": dataclasses.replace(cfg.optim, **optim)}
    if net:
        changes["net"] = dataclasses.replace(cfg.net, **net)
    if args.input is not None:
        if isinstance(cfg, DaveTrainConfig):
            changes["input"] = dataclasses.replace(cfg.input, kind=args.input)
        else:
            changes["mode"] = args.input
    return dataclasses.replace(cfg, **changes)


def _train(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if out.exists() and not args.force and args.resume is None:
        raise OutputExistsError(f"{out} exists; choose another --out, pass --force or --resume")
    cfg = config_from_args(args)
    result = fit(
        cfg,
        _log_dirs(args.logs, "--logs"),
        _log_dirs(args.val, "--val"),
        out,
        resume=args.resume,
        max_minutes=args.max_minutes,
        progress=not args.no_progress,
    )
    h = result.history[-1] if result.history else {}
    summary = {k: v for k, v in h.items() if k != "step_losses"}
    if result.calibration is not None:
        summary["calibration"] = result.calibration
    print(json.dumps(summary, indent=2))
    print(f"best checkpoint: {result.best}; latest state: {last_path(out)}")
    return 0
