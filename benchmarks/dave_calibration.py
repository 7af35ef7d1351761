"""DAVE-NN's calibration before and after, per scan and fused.

Calibrates a raw ``dave`` checkpoint on its validation logs (``--val``; never test
logs) into ``--out`` (:func:`fusionodom.train.calibrate_checkpoint`, what training now
does at its end), then prints

1. per log (the validation logs and ``--dev`` logs not used for fitting) and head:
   NEES, fraction inside 2σ, largest |err|/σ, RMS error and median σ of each scan's
   own-sweep motion, raw and calibrated;
2. with ``--fused LOG ... --mask M``: the benchmark's learned rows (2-channel mask +
   DAVE-NN with its ``cpu`` scan-matching options) under each fuser with the raw and
   the calibrated checkpoint (:func:`fusionodom.pipeline.comparison.compare`: the
   matcher runs once per log), KITTI error and catastrophic frames, and the softmax
   weight of DAVE-NN averaged over frames.

    python benchmarks/dave_calibration.py RAW.pt --val V1 V2 --dev D1 D2 --out CAL.pt \
        [--fused LOG --mask MASK.pt --fusers softmax kalman pose-graph]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from torch.utils.data import DataLoader

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fusionodom.benchmark.config import benchmark_profile  # noqa: E402
from fusionodom.estimators.learned import AXES, load_dave  # noqa: E402
from fusionodom.estimators.learned.calibration import (  # noqa: E402
    calibration_stats,
    network_moments,
)
from fusionodom.io import RadarLog  # noqa: E402
from fusionodom.pipeline.comparison import compare  # noqa: E402
from fusionodom.pipeline.config import PipelineConfig  # noqa: E402
from fusionodom.train import calibrate_checkpoint  # noqa: E402
from fusionodom.train.calibrate import network_outputs  # noqa: E402
from fusionodom.train.datasets import DaveScanDataset  # noqa: E402


def per_scan(cal_path: str, logs: list[str], tag: str) -> None:
    """Per-scan statistics, raw and calibrated, for each log."""
    net, inp, cal = load_dave(cal_path)
    supports = net.config.supports().double().numpy()
    for lg in logs:
        logits, targets = network_outputs(
            net, DataLoader(DaveScanDataset([lg], inp), batch_size=32), net.support.device
        )
        for i, axis in enumerate(AXES):
            if axis == "ty":
                continue
            mean, spread = network_moments(logits[:, i], supports[i])
            cells = []
            for var in (spread, cal.axis(i).variance(spread)):
                s = calibration_stats(mean, var, targets[:, i])
                cells.append(f"{s['nees']:.2f} | {s['in_2sigma']:.2f} | "
                             f"{s['max_abs_z']:.1f} | {s['median_sigma']:.3f}")
            print(f"| {tag} | {Path(lg).name} | {axis} | {s['rms']:.3f} | {cells[0]} | "
                  f"{cells[1]} |", flush=True)


def fused(raw: str, cal: str, mask: str, logs: list[str], fusers: list[str]) -> None:
    """The learned rows under each fuser with the raw and the calibrated checkpoint."""
    opts = {k: dict(v) for k, v in benchmark_profile("cpu").estimator_options.items()}
    opts["correlative"] = {**opts.get("correlative", {}), "mask": mask}
    print("\n| log | fuser | checkpoint | trans. err % | rot. err °/km | catastrophic | "
          "frames | mean w_dave |")
    print("|---|---|---|---:|---:|---:|---:|---:|")
    for lg in logs:
        methods = {}
        for f in fusers:
            for tag, ck in (("raw", raw), ("calibrated", cal)):
                fo = {"velocity": "dave"} if f == "softmax" else {}
                methods[f"{f}|{tag}"] = PipelineConfig(
                    estimators=("correlative", "dave"), fuser=f, fuser_options=fo,
                    estimator_options={**opts, "dave": {"checkpoint": ck}},
                )
        for r in compare(RadarLog(lg), methods, progress=False):
            f, tag = r.name.split("|")
            m = r.metrics or {}
            w = [i["w_dave"] for i in r.fuser_info if "w_dave" in i]
            wd = f"{np.mean(w):.3f}" if w else "–"
            print(f"| {Path(lg).name} | {f} | {tag} | "
                  f"{m.get('translation_error_pct', float('nan')):.2f} | "
                  f"{m.get('rotation_error_deg_per_km', float('nan')):.2f} | "
                  f"{m.get('catastrophic_frames', '–')} | {m.get('frames', '–')} | {wd} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("raw", help="an uncalibrated dave checkpoint")
    ap.add_argument("--val", nargs="+", required=True, help="its validation logs (fit)")
    ap.add_argument("--dev", nargs="*", default=[], help="other non-test logs (check)")
    ap.add_argument("--out", required=True, help="where the calibrated checkpoint goes")
    ap.add_argument("--fused", nargs="*", default=[], help="logs for the fused check")
    ap.add_argument("--mask", help="the 2-channel-doppler mask checkpoint (fused check)")
    ap.add_argument("--fusers", nargs="+", default=["softmax", "kalman", "pose-graph"])
    args = ap.parse_args()
    cal = calibrate_checkpoint(args.raw, args.val, args.out)
    print(f"calibration of {args.raw}: {cal.describe()}\n")
    print("| split | log | head | RMS err | raw: NEES | in 2σ | max |z| | median σ | "
          "calibrated: NEES | in 2σ | max |z| | median σ |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    per_scan(args.out, args.val, "val (fit)")
    per_scan(args.out, args.dev, "dev")
    if args.fused:
        if not args.mask:
            ap.error("--fused needs --mask")
        fused(args.raw, args.out, args.mask, args.fused, args.fusers)


if __name__ == "__main__":
    main()
