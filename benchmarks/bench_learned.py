"""Speed of the learned estimators, measured in one run.

1. Inference at the ``cpu`` profile: ``correlative`` with the learned mask G plus
   ``dave`` on consecutive scans of a log (each scan's network outputs computed once,
   as in a pipeline), in scans per second; the sensor produces 4 scans per second.
2. Training throughput (scans or scan pairs per second over ``--steps`` optimiser steps,
   decoding included as with ``--workers 0``, validation excluded) of both tasks at
   both profiles.

Weights do not change the speed: without ``--dave`` / ``--mask`` checkpoints, models of
the profile's architecture with their initial weights are saved to a temporary folder.
Times are medians over repeats (a shared 2-core machine: single runs are noisy).

    PYTHONPATH=. .venv/bin/python benchmarks/bench_learned.py --log data/sim/test/tunnel_s3001 \\
        --val-log SHORT_LOG [--dave D.pt --mask M.pt] [--scans 24] [--steps 3] [--threads 1 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import tempfile
import time
from pathlib import Path

import torch

import fusionodom
from fusionodom.estimators.learned import DaveNet, MaskNet, save_checkpoint
from fusionodom.estimators.learned.checkpoint import as_plain
from fusionodom.io import RadarLog
from fusionodom.train import fit, profile
from fusionodom.train.tasks import make_task


def initial_checkpoints(tmp: Path) -> tuple[str, str]:
    out = []
    for task in ("dave", "mask"):
        cfg = profile(task, "cpu")
        t = make_task(cfg)
        net = DaveNet(cfg.net) if task == "dave" else MaskNet(cfg.net)
        p = tmp / f"{task}.pt"
        save_checkpoint(p, {"kind": task, "model": t.model_spec(), "state_dict": net.state_dict(),
                            "train": as_plain(cfg)})
        out.append(str(p))
    return out[0], out[1]


def inference(log: RadarLog, dave: str, mask: str, n: int, repeats: int, threads: int) -> dict:
    # torch's intra-op threads: on 2 cores, 2 threads thrash as soon as any other
    # process runs (0.3 against 1.9 scans/s at load 6, the checkpoints' refine=True).
    torch.set_num_threads(threads)
    scans = [log[i] for i in range(min(n, len(log)))]
    rates = []
    for _ in range(repeats):
        est_d = fusionodom.create_estimator("dave", checkpoint=dave)
        est_m = fusionodom.create_estimator("correlative", mask=mask)
        t0 = time.perf_counter()
        for a, b in zip(scans[:-1], scans[1:], strict=True):
            est_m.estimate(a, b)
            est_d.estimate(a, b)
        rates.append((len(scans) - 1) / (time.perf_counter() - t0))
    return {"scans_per_s_median": statistics.median(rates), "runs": rates,
            "scans": len(scans), "threads": torch.get_num_threads()}


def training(task: str, prof: str, logs: list[str], val: list[str], steps: int) -> dict:
    cfg = profile(task, prof)
    cfg = dataclasses.replace(cfg, optim=dataclasses.replace(
        cfg.optim, num_workers=0, epochs=1, device="cpu", cache_samples=False))
    with tempfile.TemporaryDirectory() as tmp:
        r = fit(cfg, logs, val, Path(tmp) / "a.pt", progress=False, max_steps=steps)
    h = r.history[-1]
    # The loop's own rate: samples over the training part of the epoch (decoding in the
    # loop, as with --workers 0; validation excluded).
    return {"batch": cfg.optim.batch_size, "steps": len(h["step_losses"]),
            "samples_per_s": h["scans_per_s"],
            "unit": "scans" if task == "dave" else "scan pairs"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--log", required=True, help="a log with ground truth (simulated or real)")
    ap.add_argument("--val-log", required=True,
                    help="a short log for the (untimed) validation pass of each training run")
    ap.add_argument("--dave", default=None)
    ap.add_argument("--mask", default=None)
    ap.add_argument("--scans", type=int, default=24)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--profiles", nargs="*", default=["cpu", "paper"],
                    help="training profiles timed (none: inference only); default cpu paper")
    ap.add_argument("--json", default=None, help="also write the results to this file")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2],
                    help="torch intra-op thread counts the inference is timed with; default 1 2")
    args = ap.parse_args()
    log = RadarLog(args.log)
    result: dict = {"log": args.log, "torch_threads": torch.get_num_threads()}
    with tempfile.TemporaryDirectory() as tmp:
        dave, mask = args.dave, args.mask
        if dave is None or mask is None:
            d0, m0 = initial_checkpoints(Path(tmp))
            dave, mask = dave or d0, mask or m0
        for n in args.threads:
            result[f"inference_cpu_profile_threads{n}"] = inference(
                log, dave, mask, args.scans, args.repeats, n
            )
            print(json.dumps(result, indent=2), flush=True)
    torch.set_num_threads(args.threads[0])
    result["training"] = {}
    for prof in args.profiles:
        for task in ("dave", "mask"):
            r = training(task, prof, [args.log], [args.val_log], args.steps)
            result["training"][f"{task}/{prof}"] = r
            print(json.dumps({f"training {task}/{prof}": r}), flush=True)
    print(json.dumps(result, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
