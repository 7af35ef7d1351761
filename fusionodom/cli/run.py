"""``fusionodom run LOG_DIR --out OUT_DIR``: odometry for one log."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from fusionodom.cli.degraded import (
    PARITY_PREFIX,
    STRICT_EXIT,
    preflight_warnings,
    print_warnings,
)
from fusionodom.cli.export import parse_exports, write_exports
from fusionodom.cli.options import (
    add_dataset_option,
    add_max_scans_option,
    add_progress_option,
    add_step_option,
    add_strict_option,
)
from fusionodom.cli.outputs import atomic_output_dir
from fusionodom.errors import ConfigError
from fusionodom.io import RadarLog
from fusionodom.io.trajectory_formats import EXPORT_FORMATS, EXPORT_SUFFIXES
from fusionodom.pipeline import Pipeline, PipelineConfig
from fusionodom.pipeline.config import with_checkpoints, with_options
from fusionodom.pipeline.health import assess
from fusionodom.pipeline.steps import StepRecorder
from fusionodom.registry import list_estimators, list_fusers
from fusionodom.viz.report import OUTPUT_FILES, write_report

__all__ = ["add_arguments"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Fill the ``run`` subcommand's parser: description, options, ``func``."""
    p.description = (
        "Run estimators and a fuser over a radar log and write OUT_DIR/odometry.csv (Oxford "
        "radar_odometry.csv columns, one row per consecutive scan pair), OUT_DIR/steps.csv "
        "(per step: each estimator's mean and sigma, the fuser's weights and gate decisions),"
        " OUT_DIR/metrics.json when the log has ground truth (KITTI errors and per-estimator "
        "NEES), OUT_DIR/run.json, and plots (trajectory.png, forward_signal.png with the "
        "fuser's weights underneath). The run ends with a summary line; a degraded run (an "
        "estimator invalid for more than 20 % of frames, more than 20 % of frames coasted, "
        "unreadable scans, a chirp parity the data contradicts, sensor defaults used) prints "
        'WARNING: lines and says "degraded": true in run.json and metrics.json. Outputs are '
        "written beside OUT_DIR and renamed into place at the end."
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
        "fuser_options, prior, dataset); --estimators/--fuser/--dataset override it "
        "(default: none, i.e. correlative,doppler fused by softmax)",
    )
    p.add_argument(
        "--checkpoint",
        action="append",
        default=[],
        metavar="NAME=PATH",
        help="trained weights for an estimator, repeatable: dave=PATH (DAVE-NN) and "
        "correlative=PATH (its mask G); from `fusionodom train` (default: none)",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="COMPONENT:KEY=VALUE",
        help="one option of an estimator or of the fuser, repeatable, on top of --config; "
        "KEY may be dotted for a nested setting: doppler:fit.seed=1, "
        "correlative:matcher.max_translation_m=6, fuser:tau_s=0.5 (default: none)",
    )
    add_max_scans_option(p)
    add_step_option(p)
    add_dataset_option(p)
    p.add_argument(
        "--skip-bad-gt",
        action="store_true",
        help="skip (and count) malformed ground-truth rows instead of refusing the log "
        "(default: a bad row is an error naming file and line)",
    )
    p.add_argument(
        "--export",
        default=None,
        metavar="FORMATS",
        help="also write the absolute trajectory in these comma-separated formats "
        f"({', '.join(f'{k}: {v}' for k, v in EXPORT_SUFFIXES.items())}; default: none)",
    )
    add_strict_option(p)
    p.add_argument("--no-plots", action="store_true", help="do not write the PNG plots")
    add_progress_option(p)
    p.add_argument(
        "--force",
        action="store_true",
        help="replace the outputs of an earlier run in OUT_DIR (written beside it and renamed "
        "into place at the end; default: refuse)",
    )
    p.set_defaults(func=_run)


def build_config(args: argparse.Namespace) -> PipelineConfig:
    """The pipeline config from --config, then --estimators / --fuser on top."""
    cfg = PipelineConfig.from_file(args.config) if args.config else PipelineConfig()
    over = {}
    if args.estimators is not None:  # "" is an empty list (an error), not "the default"
        over["estimators"] = args.estimators
    if args.fuser is not None:
        over["fuser"] = args.fuser
    if over:
        d = cfg.to_dict()
        if "estimators" in over:  # options for estimators no longer used would be an error
            names = [e.strip() for e in over["estimators"].split(",") if e.strip()]
            d["estimator_options"] = {k: v for k, v in d["estimator_options"].items() if k in names}
        if over.get("fuser", d["fuser"]) != d["fuser"]:
            d["fuser_options"] = {}  # options of the config file's fuser do not apply
        cfg = PipelineConfig.from_dict({**d, **over})
    if getattr(args, "checkpoint", None):
        cfg = with_checkpoints(cfg, _checkpoint_args(args.checkpoint))
    if getattr(args, "set", None):
        cfg = with_options(cfg, args.set)
    # softmax's velocity estimator defaults to doppler; with dave instead, DAVE-NN is it.
    ests, fo = cfg.estimators, cfg.fuser_options
    if cfg.fuser == "softmax" and "dave" in ests and "doppler" not in ests and "velocity" not in fo:
        cfg = PipelineConfig.from_dict(
            {**cfg.to_dict(), "fuser_options": {**dict(fo), "velocity": "dave"}}
        )
    return cfg


def _checkpoint_args(items: list[str]) -> dict[str, str]:
    """``["dave=a.pt", ...]`` as ``{"dave": "a.pt"}``; malformed or repeated names refused."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, path = item.partition("=")
        if not sep or not name.strip() or not path.strip():
            raise ConfigError(f"--checkpoint expects NAME=PATH (e.g. dave=dave.pt), got {item!r}")
        if name.strip() in out:
            raise ConfigError(f"--checkpoint given twice for {name.strip()!r}")
        out[name.strip()] = path.strip()
    return out


def _run(args: argparse.Namespace) -> int:
    exports = parse_exports(args.export)
    owned = (*OUTPUT_FILES, *(EXPORT_SUFFIXES[f] for f in EXPORT_FORMATS))
    # Everything that can be refused is refused before the first scan is read.
    output = atomic_output_dir(args.out, owned=owned, force=args.force, marker="run.json")
    cfg = build_config(args)
    dataset = args.dataset if args.dataset is not None else cfg.dataset
    log = RadarLog(args.log_dir, dataset=dataset, skip_bad_gt=args.skip_bad_gt)
    pipe = Pipeline.from_config(cfg)
    pipe.check_log(log)
    before = preflight_warnings(log)
    if args.strict and any(w.startswith(PARITY_PREFIX) for w in before):
        print_warnings(before)
        print("fusionodom run: refused under --strict (chirp parity)", file=sys.stderr)
        return STRICT_EXIT
    print_warnings(before)
    steps = StepRecorder(pipe.estimators)  # steps.csv: per-step estimates and fuser weights
    with output as tmp:
        t0 = time.perf_counter()
        traj = pipe.run(
            log, progress=not args.no_progress, max_scans=args.max_scans, on_step=steps
        )
        wall = time.perf_counter() - t0
        listed = len(log) if args.max_scans is None else min(args.max_scans, len(log))
        health = assess(traj, scans_listed=listed, extra_warnings=before)
        report = write_report(
            tmp,
            traj,
            log,
            config=cfg,
            wall_s=wall,
            step=args.step,
            plots=not args.no_plots,
            health=health.to_dict(),
            steps=steps,
        )
        write_exports(tmp, traj, exports)
    out = Path(args.out)
    rate = len(traj) / wall if wall > 0 else float("inf")
    print(f"{len(traj)} scans in {wall:.1f} s ({rate:.1f} scans/s) -> {out / 'odometry.csv'}")
    for i, reason in traj.skipped:
        print(f"skipped scan {i}: {reason}", file=sys.stderr)
    if report.metrics is not None:
        print(json.dumps(report.metrics, indent=2))
    elif len(traj) < 2:
        print(f"only {len(traj)} scan: no scan pair to score, odometry written without metrics")
    else:
        print(f"no ground truth in {log.path}: odometry written without metrics")
    print(f"summary: {health.summary()}", file=sys.stderr)
    print_warnings(health.warnings[len(before) :])
    if health.degraded:
        print(f"the run is degraded: see the WARNING lines and {out / 'run.json'}", file=sys.stderr)
        if args.strict:
            return STRICT_EXIT
    return 0
