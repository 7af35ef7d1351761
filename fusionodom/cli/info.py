"""``fusionodom info LOG_DIR``: what a log holds."""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from datetime import datetime, timezone

from fusionodom.cli.degraded import print_warnings
from fusionodom.cli.options import add_dataset_option
from fusionodom.errors import LogFormatError
from fusionodom.io import RadarLog

__all__ = ["add_arguments", "log_summary"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Fill the ``info`` subcommand's parser: description, options, ``func``."""
    p.description = (
        "Print what a radar log directory holds: number of scans, azimuths x bins, "
        "bin size, chirp convention (and what 'auto' detected), time span, how "
        "many scan pairs have ground truth, and where every sensor setting came from "
        "(radar_config.json, a --dataset preset, or the defaults)."
    )
    p.add_argument(
        "log_dir", metavar="LOG_DIR", help="a log directory (radar.timestamps, radar/*.png)"
    )
    add_dataset_option(p)
    p.add_argument("--json", action="store_true", help="print the summary as JSON instead of text")
    p.set_defaults(func=_run)


def log_summary(log: RadarLog) -> dict[str, object]:
    """A dictionary describing ``log`` (reads its first scan)."""
    first = next((s for _, s in log.scans()), None)
    if first is None:
        raise LogFormatError(f"{log.path}: none of its {len(log)} scans can be read")
    t0, t1 = int(log.timestamps[0]), int(log.timestamps[-1])
    check = log.chirp_check
    return {
        "path": str(log.path),
        "scans": len(log),
        "invalid_listed": log.invalid_listed,
        "azimuths": first.num_azimuths,
        "bins": first.num_bins,
        "bin_size_m": log.config.bin_size_m,
        "max_range_m": round(first.max_range_m, 2),
        "doppler_beta_s": log.config.doppler_beta_s,
        "chirp_configured": log.chirp.configured,
        "chirp_resolved": log.chirp.resolved,
        "chirp_how": log.chirp.how,
        "start_us": t0,
        "end_us": t1,
        "duration_s": (t1 - t0) / 1e6,
        "gt_pairs": log.gt_count,
        "gt_possible_pairs": max(len(log) - 1, 0),
        "has_velocity_gt": log.velocity is not None,
        "dataset": log.dataset,
        "range_offset_m": log.config.range_offset_m,
        "encoder_size": log.config.encoder_size,
        "config": asdict(log.config),
        "sources": dict(log.config_sources),
        "gt_file": log.odometry.path if log.odometry is not None else None,
        "gt_skipped_rows": len(log.odometry.skipped_rows) if log.odometry is not None else 0,
        "chirp_check": None
        if check is None
        else {"declared": check.declared, "detected": check.detected, "agrees": check.agrees},
        "warnings": [*log.warnings, *([log.gt_problem] if log.gt_problem else [])],
    }


def _run(args: argparse.Namespace) -> int:
    s = log_summary(RadarLog(args.log_dir, dataset=args.dataset))
    if args.json:
        print(json.dumps(s, indent=2))
        return 0
    print_warnings(s["warnings"])  # type: ignore[arg-type]

    def iso(us: int) -> str:
        return datetime.fromtimestamp(us / 1e6, tz=timezone.utc).isoformat(timespec="milliseconds")

    print(f"log           {s['path']}")
    print(
        f"scans         {s['scans']}"
        + (f" ({s['invalid_listed']} listed invalid, skipped)" if s["invalid_listed"] else "")
    )
    print(f"scan shape    {s['azimuths']} azimuths x {s['bins']} bins")
    print(f"bin size      {s['bin_size_m']} m (max range {s['max_range_m']} m)")
    print(f"doppler beta  {s['doppler_beta_s']} s")
    print(f"chirp         {s['chirp_configured']} -> {s['chirp_resolved']} ({s['chirp_how']})")
    print(f"time span     {iso(s['start_us'])} .. {iso(s['end_us'])} ({s['duration_s']:.2f} s)")
    print(
        f"ground truth  {s['gt_pairs']} of {s['gt_possible_pairs']} scan pairs"
        + ("; velocity per scan" if s["has_velocity_gt"] else "")
        + (f" ({s['gt_file']})" if s["gt_file"] else "")
    )
    chk = s["chirp_check"]
    if chk is not None:
        if chk["detected"] == "none":  # type: ignore[index]
            verdict = "not checked: no zig-zag in the first scans (vehicle still?)"
        elif chk["agrees"]:  # type: ignore[index]
            verdict = f"agrees with the data ({chk['detected']})"  # type: ignore[index]
        else:
            verdict = f"CONTRADICTED by the data ({chk['detected']})"  # type: ignore[index]
        print(f"chirp check   declared {chk['declared']}: {verdict}")  # type: ignore[index]
    print(f"dataset       {s['dataset'] or '(none)'}")
    print("settings from")
    for k, src in s["sources"].items():  # type: ignore[attr-defined]
        print(f"  {k:15s} {s['config'][k]!s:>8}  <- {src}")  # type: ignore[index]
    return 0
