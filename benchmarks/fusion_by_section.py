"""Fusion per scene section: softmax weights and lateral error in turns, from run outputs.

Reads a ``fusionodom run`` output's ``steps.csv`` (softmax weights per step) and a
``fusionodom demo`` output's ``odometry_*.csv`` (one per method), rebuilds the
simulated route's sections (campus, link, tunnel, wall) from the same arguments and
prints, per section, the mean t_x weight each estimator got, the per-frame t_x RMS error
of each estimator and of the fused output (the run's ``odometry.csv``) and, for every
demo method, the RMS lateral (t_y) per-frame error in turns (|θ_gt| above a threshold)
and elsewhere.

    fusionodom demo --out demo_out                       # the mixed route, seed 0
    fusionodom run demo_out/log --out demo_run           # softmax: steps.csv
    python benchmarks/fusion_by_section.py demo_out/log --run demo_run --demo demo_out
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fusionodom.io import RadarLog  # noqa: E402
from fusionodom.metrics import path_distances  # noqa: E402
from fusionodom.pipeline import Trajectory, ground_truth_trajectory  # noqa: E402
from fusionodom.pipeline.steps import StepRecorder  # noqa: E402
from fusionodom.sim.routes import build_route  # noqa: E402


def section_kinds(dist: np.ndarray, route: str, duration: float, seed: int) -> np.ndarray:
    """The section kind (campus, link, tunnel, wall) at each distance travelled (m)."""
    scene = build_route(route, duration_s=duration, seed=seed)
    starts = np.array([s for s, _ in scene.sections])
    kinds = [k for _, k in scene.sections]
    return np.array([kinds[i] for i in np.searchsorted(starts, dist, side="right") - 1])


def sections_of_frames(gt: Trajectory, route: str, duration: float, seed: int) -> np.ndarray:
    """The section kind of each frame (scan pair), by its end point's distance travelled."""
    return section_kinds(path_distances(gt.poses)[1:], route, duration, seed)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", type=Path)
    ap.add_argument("--run", type=Path, help="fusionodom run output (softmax) with steps.csv")
    ap.add_argument("--demo", type=Path, help="fusionodom demo output with odometry_*.csv")
    ap.add_argument("--route", default="mixed")
    ap.add_argument("--duration", type=float, default=90.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--turn-deg", type=float, default=1.0, help="|θ_gt| per frame of a turn")
    args = ap.parse_args()
    log = RadarLog(args.log)
    gt = ground_truth_trajectory(log)
    kind = sections_of_frames(gt, args.route, args.duration, args.seed)
    if args.run is not None:
        steps = StepRecorder.from_csv(args.run / "steps.csv")
        by_ts = {int(t): i for i, t in enumerate(gt.timestamps[1:])}
        idx = np.array([by_ts[int(t)] for t in steps.column("source_radar_timestamp")])
        names = steps.estimators
        head = [f"mean w_{n}" for n in names] + [f"c_{n} (10–90 %)" for n in names]
        print("| section | frames | " + " | ".join(head) + " |")
        print("|---|---:|" + "---:|" * len(head))
        for k in dict.fromkeys(kind):
            m = kind[idx] == k
            ws = [f"{np.nanmean(steps.column(f'fuser_w_{n}')[m]):.3f}" for n in names]
            cs = []
            for n in names:
                c = steps.column(f"fuser_c_{n}")[m]
                lo, hi = np.nanpercentile(c, [10, 90]) if np.isfinite(c).any() else (np.nan,) * 2
                cs.append(f"{lo:.3f}–{hi:.3f}")
            print(f"| {k} | {int(m.sum())} | " + " | ".join(ws + cs) + " |")
        fused = Trajectory.from_csv(args.run / "odometry.csv").relative[:, 0]
        true = gt.relative[:, 0]
        cols = [f"{n} t_x RMS (m)" for n in names] + ["fused t_x RMS (m)"]
        print("\n| section | " + " | ".join(cols) + " |")
        print("|---|" + "---:|" * len(cols))
        for k in dict.fromkeys(kind):
            m = kind[idx] == k
            errs = [steps.column(f"{n}_x")[m] - true[idx[m]] for n in names]
            errs.append(fused[idx[m]] - true[idx[m]])
            rms = [f"{np.sqrt(np.nanmean(e**2)):.4f}" for e in errs]
            print(f"| {k} | " + " | ".join(rms) + " |")
    if args.demo is not None:
        turn = np.abs(np.degrees(gt.relative[:, 2])) > args.turn_deg
        print(f"\n| method | lateral RMS in turns (m, {int(turn.sum())} frames) | elsewhere (m) |")
        print("|---|---:|---:|")
        for f in sorted(args.demo.glob("odometry_*.csv")):
            est = Trajectory.from_csv(f)
            e = est.relative[:, 1] - gt.relative[:, 1]
            print(
                f"| {f.stem[len('odometry_'):]} | {np.sqrt(np.nanmean(e[turn] ** 2)):.4f} | "
                f"{np.sqrt(np.nanmean(e[~turn] ** 2)):.4f} |"
            )


if __name__ == "__main__":
    main()
