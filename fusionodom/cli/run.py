"""``fusionodom run LOG_DIR --out OUT_DIR``: odometry for one log."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from fusionodom.cli.options import add_progress_option, add_step_option
from fusionodom.errors import OutputExistsError
from fusionodom.io import RadarLog
from fusionodom.pipeline import Pipeline, PipelineConfig
from fusionodom.registry import list_estimators, list_fusers
from fusionodom.viz.report import OUTPUT_FILES, write_report

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``run`` subcommand."""
    p = sub.add_parser(
        "run",
        help="estimate odometry for one radar log",
        description=(
            "Run estimators and a fuser over a radar log and write OUT_DIR/odometry.csv "
            "(Oxford radar_odometry.csv columns, one row per consecutive scan pair), "
            "OUT_DIR/metrics.json when the log has ground truth, and plots "
            "(trajectory.png, forward_signal.png)."
        ),
    )
    p.add_argument("log_dir", metavar="LOG_DIR", help="radar log directory (real or simulated)")
    p.add_argument("--out", required=True, metavar="OUT_DIR", help="directory for the outputs")
    p.add_argument(
        "--estimators",
        default=None,
        metavar="NAMES",
        help=f"comma-separated estimators (default: correlative,doppler; "
        f"registered: {', '.join(list_estimators()) or 'none'})",
    )
    p.add_argument(
        "--fuser",
        default=None,
        metavar="NAME",
        help=f"fuser (default: softmax; registered: {', '.join(list_fusers()) or 'none'}); "
        "'none' passes the estimator through when only one is given (e.g. "
        "--estimators doppler --fuser none)",
    )
    p.add_argument(
        "--config",
        default=None,
        metavar="FILE",
        help="JSON pipeline config (keys: estimators, fuser, estimator_options, "
        "fuser_options, prior); --estimators/--fuser override it",
    )
    p.add_argument(
        "--max-scans", type=int, default=None, metavar="N", help="process only the first N scans"
    )
    add_step_option(p)
    p.add_argument("--no-plots", action="store_true", help="do not write the PNG plots")
    add_progress_option(p)
    p.add_argument(
        "--force", action="store_true", help="overwrite outputs of an earlier run in OUT_DIR"
    )
    p.set_defaults(func=_run)


def build_config(args: argparse.Namespace) -> PipelineConfig:
    """The pipeline config from --config, then --estimators / --fuser on top."""
    cfg = PipelineConfig.from_file(args.config) if args.config else PipelineConfig()
    over = {}
    if args.estimators:
        over["estimators"] = args.estimators
    if args.fuser:
        over["fuser"] = args.fuser
    if over:
        d = cfg.to_dict()
        if "estimators" in over:  # options for estimators no longer used would be an error
            names = [e.strip() for e in over["estimators"].split(",") if e.strip()]
            d["estimator_options"] = {k: v for k, v in d["estimator_options"].items() if k in names}
        if over.get("fuser", d["fuser"]) != d["fuser"]:
            d["fuser_options"] = {}  # options of the config file's fuser do not apply
        cfg = PipelineConfig.from_dict({**d, **over})
    # The baseline "one estimator, no fusion" needs no further option.
    if cfg.fuser == "none" and "source" not in cfg.fuser_options and len(cfg.estimators) == 1:
        cfg = PipelineConfig.from_dict(
            {**cfg.to_dict(), "fuser_options": {"source": cfg.estimators[0]}}
        )
    return cfg


def _run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    clash = [f for f in OUTPUT_FILES if (out / f).exists()]
    if clash and not args.force:
        raise OutputExistsError(
            f"{out} already holds {', '.join(clash)} from an earlier run; "
            "choose another --out or pass --force"
        )
    log = RadarLog(args.log_dir)
    cfg = build_config(args)
    pipe = Pipeline.from_config(cfg)
    t0 = time.perf_counter()
    traj = pipe.run(log, progress=not args.no_progress, max_scans=args.max_scans)
    wall = time.perf_counter() - t0
    report = write_report(
        out, traj, log, config=cfg, wall_s=wall, step=args.step, plots=not args.no_plots
    )
    rate = len(traj) / wall if wall > 0 else float("inf")
    print(f"{len(traj)} scans in {wall:.1f} s ({rate:.1f} scans/s) -> {out / 'odometry.csv'}")
    for i, reason in traj.skipped:
        print(f"skipped scan {i}: {reason}", file=sys.stderr)
    if report.metrics is not None:
        print(json.dumps(report.metrics, indent=2))
    else:
        print(f"no ground truth in {log.path}: odometry written without metrics")
    return 0
