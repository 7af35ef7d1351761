"""``fusionodom info LOG_DIR``: what a log holds."""

from __future__ import annotations

import argparse
import json
from datetime import datetime, timezone

from fusionodom.io import RadarLog

__all__ = ["register", "log_summary"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``info`` subcommand."""
    p = sub.add_parser(
        "info",
        help="print what a radar log holds",
        description=(
            "Print what a radar log directory holds: number of scans, azimuths x bins, "
            "bin size, chirp convention (and what 'auto' detected), time span, and how "
            "many scan pairs have ground truth."
        ),
    )
    p.add_argument(
        "log_dir", metavar="LOG_DIR", help="a log directory (radar.timestamps, radar/*.png)"
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON instead of text")
    p.set_defaults(func=_run)


def log_summary(log: RadarLog) -> dict[str, object]:
    """A dictionary describing ``log`` (reads its first scan)."""
    first = log[0]
    t0, t1 = int(log.timestamps[0]), int(log.timestamps[-1])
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
    }


def _run(args: argparse.Namespace) -> int:
    s = log_summary(RadarLog(args.log_dir))
    if args.json:
        print(json.dumps(s, indent=2))
        return 0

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
    )
    return 0
