"""``fusionodom evaluate --gt GT.csv --est EST.csv``: score any two odometry files."""

from __future__ import annotations

import argparse
import json

from fusionodom.cli.options import add_step_option
from fusionodom.pipeline import Trajectory
from fusionodom.pipeline.evaluation import evaluate

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``evaluate`` subcommand."""
    p = sub.add_parser(
        "evaluate",
        help="KITTI metrics of an odometry file against ground truth",
        description=(
            "Compare two Oxford-format odometry CSVs (radar_odometry.csv columns): KITTI "
            "translational error (%) and rotational error (deg/km) over segments of "
            "100..800 m along the ground-truth path, catastrophic frames (|t_x error| > "
            "1 m) and the frame count. Rows are matched by their scan timestamps; an "
            "estimate covering part of the ground truth is scored on its longest unbroken "
            "run, and the output says how many frames matched."
        ),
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
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    gt = Trajectory.from_csv(args.gt, name="ground truth")
    est = Trajectory.from_csv(args.est, name="estimate")
    m = evaluate(gt, est, step=args.step, catastrophic_m=args.catastrophic_m)
    if args.json:
        print(json.dumps(m, indent=2))
    else:
        for k, v in m.items():
            print(f"{k:28s} {v}")
    return 0
