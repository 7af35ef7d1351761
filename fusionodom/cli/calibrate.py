"""``fusionodom calibrate LOG_DIR --out radar_config.json``: fit β (and a velocity fix).

From a log with ground truth, the Doppler velocity of every scan is compared with the
true forward speed (``gt/velocity.csv``, or the twist of the ground-truth relative
poses when the log has none): the slope gives the sensor's Doppler constant β, a
second fit Lisus et al.'s linear correction ``v ← a v̂ + b``
(:mod:`fusionodom.estimators.doppler.calibration`). β is written into a copy of the
log's ``radar_config.json`` (its other keys kept); the correction, off by default, is
printed, and written as a pipeline config (``estimator_options.doppler.
velocity_correction``) with ``--correction-out``.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from fusionodom.cli.options import add_max_scans_option, add_progress_option
from fusionodom.errors import ConfigError, OutputExistsError
from fusionodom.estimators.doppler import (
    DopplerConfig,
    linear_correction,
    scan_velocity,
    speed_scale,
)
from fusionodom.geometry import log as se2_log
from fusionodom.io import RadarLog

__all__ = ["add_arguments", "true_forward_speeds"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Fill the ``calibrate`` subcommand's parser: description, options, ``func``."""
    p.description = (
        "Compare each scan's Doppler forward velocity with the ground truth and fit the "
        "sensor's Doppler constant beta (slope of estimated against true speed times "
        "the configured beta) and Lisus et al.'s linear correction v <- a v + b. Prints "
        "both with standard errors and writes a radar_config.json with the fitted beta "
        "(the log's other settings kept)."
    )
    p.add_argument("log_dir", metavar="LOG_DIR", help="radar log with ground truth")
    p.add_argument(
        "--out",
        required=True,
        metavar="FILE",
        help="radar_config.json to write (the log's settings with the fitted beta); give "
        "LOG_DIR/radar_config.json with --force to update the log itself",
    )
    p.add_argument(
        "--correction-out",
        default=None,
        metavar="FILE",
        help="also write a JSON pipeline config that applies the linear correction "
        "(default: not written; the correction is off unless a config enables it)",
    )
    p.add_argument(
        "--min-speed",
        type=float,
        default=1.0,
        metavar="M_S",
        help="use scans whose true forward speed exceeds this (default 1 m/s)",
    )
    add_max_scans_option(p)
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    add_progress_option(p)
    p.set_defaults(func=_run)


def true_forward_speeds(log: RadarLog, count: int) -> np.ndarray:
    """``(count,)`` true forward speed per scan (m/s); NaN where the log has none.

    From ``gt/velocity.csv`` (the velocity at mid-sweep) when present, otherwise the
    forward twist ``log(T_{k,k+1}) / dt`` of the ground-truth relative pose that starts
    at the scan (its sweep covers that interval).
    """
    v = np.full(count, np.nan)
    for i in range(count):
        g = log.gt_velocity(i) if log.velocity is not None else None
        if g is not None:
            v[i] = g[0]
        elif i + 1 < len(log):
            rel = log.gt_relative(i + 1)
            if rel is not None:
                dt = (log.timestamps[i + 1] - log.timestamps[i]) * 1e-6
                v[i] = se2_log(rel)[0] / dt
    return v


def _write_json(path: Path, data: dict, force: bool) -> None:
    if path.exists() and not force:
        raise OutputExistsError(f"{path} exists; pass --force to overwrite it")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    tmp.replace(path)


def _run(args: argparse.Namespace) -> int:
    log = RadarLog(args.log_dir)
    if not log.has_ground_truth and log.velocity is None:
        raise ConfigError(
            f"{log.path} has no ground truth (gt/radar_odometry.csv or gt/velocity.csv); "
            "calibration needs one"
        )
    n = len(log) if args.max_scans is None else min(args.max_scans, len(log))
    cfg = DopplerConfig()
    est = np.full(n, np.nan)
    for i in tqdm(range(n), unit="scan", desc="doppler", disable=args.no_progress, leave=False):
        fit = scan_velocity(log[i], cfg)
        if fit.valid:
            est[i] = fit.v[0]
    true = true_forward_speeds(log, n)
    beta0 = float(log.config.doppler_beta_s)
    k = speed_scale(est, true, min_speed=args.min_speed)
    beta, beta_se = beta0 * k.slope, beta0 * k.slope_se
    corr = linear_correction(est / k.slope, true, min_speed=args.min_speed)
    print(f"log {log.path}: {k.total} scans with a Doppler fit and speed > {args.min_speed} m/s")
    print(
        f"speed scale (estimated / true)   {k.slope:.5f} ± {k.slope_se:.5f}  "
        f"({k.used} of {k.total} scans not outliers)"
    )
    print(f"Doppler constant beta            {beta:.6f} ± {beta_se:.6f} s  (config: {beta0:g} s)")
    print(
        f"linear correction (Lisus et al.) v <- {corr.slope:.5f} (± {corr.slope_se:.5f}) v "
        f"{corr.intercept:+.4f} (± {corr.intercept_se:.4f}) m/s, after the fitted beta; off "
        "unless enabled"
    )
    out = Path(args.out)
    _write_json(out, asdict(replace(log.config, doppler_beta_s=round(beta, 7))), args.force)
    print(f"wrote {out} (doppler_beta_s = {beta:.6f})")
    if args.correction_out:
        pipe = {
            "estimator_options": {
                "doppler": {"velocity_correction": [corr.slope, corr.intercept]}
            }
        }
        _write_json(Path(args.correction_out), pipe, args.force)
        print(f"wrote {args.correction_out} (use with fusionodom run --config)")
    return 0
