"""``fusionodom evaluate --gt GT.csv --est EST.csv``: score any two odometry files."""

from __future__ import annotations

import argparse
import json

from fusionodom.cli.options import add_step_option
from fusionodom.pipeline import Trajectory
from fusionodom.pipeline.evaluation import evaluate
from fusionodom.pipeline.steps import StepRecorder

__all__ = ["add_arguments"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Fill the ``evaluate`` subcommand's parser: description, options, ``func``."""
    p.description = (
        "Compare two Oxford-format odometry CSVs (radar_odometry.csv columns): KITTI "
        "translational error (%) and rotational error (deg/km) over segments of "
        "100..800 m along the ground-truth path, catastrophic frames (|t_x error| > "
        "1 m) and the frame count. Rows are matched by their scan timestamps; an "
        "estimate covering part of the ground truth is scored on its longest unbroken "
        "run, and the output says how many frames matched. With "
        "--steps (a run's steps.csv), also each estimator's calibration per axis: the "
        "mean normalised error squared NEES = mean((error/sigma)^2), 1 when its "
        "covariance is honest, and the fraction of frames inside 2 sigma (0.95)."
    )
    p.add_argument("--gt", required=True, metavar="GT.csv", help="ground-truth odometry CSV")
    p.add_argument("--est", required=True, metavar="EST.csv", help="estimated odometry CSV")
    add_step_option(p)
    p.add_argument(
        "--catastrophic-m",
        type=float,
        default=1.0,
        metavar="M",
        help="a frame whose |t_x error| exceeds M metres is catastrophic (default 1)",
    )
    p.add_argument(
        "--steps",
        default=None,
        metavar="STEPS.csv",
        help="a run's steps.csv: also report each estimator's NEES and 2-sigma coverage "
        "against GT.csv (default: not reported)",
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    gt = Trajectory.from_csv(args.gt, name="ground truth")
    est = Trajectory.from_csv(args.est, name="estimate")
    m = evaluate(gt, est, step=args.step, catastrophic_m=args.catastrophic_m)
    cal = StepRecorder.from_csv(args.steps).calibration(gt) if args.steps else None
    if args.json:
        print(json.dumps(m if cal is None else {**m, "calibration": cal}, indent=2))
        return 0
    for k, v in m.items():
        print(f"{k:28s} {v}")
    if cal is not None:
        print(f"\n{'estimator':14s} {'axis':6s} {'NEES':>8s} {'in 2σ':>7s} {'RMS err':>9s} "
              f"{'median σ':>9s} {'frames':>7s}")
        for name, axes in cal.items():
            for axis, c in axes.items():
                if c["frames"]:
                    print(
                        f"{name:14s} {axis:6s} {c['nees']:8.2f} {c['within_2sigma']:7.2f} "
                        f"{c['rms_error']:9.4f} {c['median_sigma']:9.4f} {c['frames']:7d}"
                    )
    return 0
