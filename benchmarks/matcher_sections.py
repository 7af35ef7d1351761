"""Raw matcher, median against another background, per section of a simulated mixed log.

Runs the ``correlative`` matcher (the lookahead default) pair by pair on contiguous
chunks of frames of a log written by ``fusionodom simulate --route mixed``, each chunk
from a cold start, every conditioning variant on the same pairs, and prints per section
(``benchmarks/fusion_by_section.py``'s sections) the t_x RMS, the median |Δt|, the yaw
RMS and the catastrophic frames (|t_x error| > 1 m). A cheaper stand-in for whole-log
``fusionodom run`` comparisons of the sparse sections (link, tunnel, car park):

    fusionodom simulate --route mixed --seed 21 --duration 90 --out /tmp/mixed21
    python benchmarks/matcher_sections.py /tmp/mixed21 --seed 21 --velocity previous \\
        --chunks 119:147 148:209 301:358 --windows 0 8
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fusion_by_section import sections_of_frames  # noqa: E402

from fusionodom.estimators.correlative import CorrelativeEstimator  # noqa: E402
from fusionodom.io import RadarLog  # noqa: E402
from fusionodom.metrics.frame_errors import CATASTROPHIC_TX_M  # noqa: E402
from fusionodom.pipeline import ground_truth_trajectory  # noqa: E402
from fusionodom.radar.conditioning import ConditioningSettings  # noqa: E402
from fusionodom.radar.deskew import DeskewSettings  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", type=Path)
    ap.add_argument("--seed", type=int, required=True, help="the log's simulation seed")
    ap.add_argument("--duration", type=float, default=90.0, help="its duration (default 90)")
    ap.add_argument("--velocity", default="auto", help="deskew.velocity_source (default auto)")
    ap.add_argument("--chunks", nargs="+", required=True, help="frame ranges FIRST:LAST")
    ap.add_argument(
        "--windows",
        nargs="+",
        type=float,
        default=[0.0, 8.0],
        help="background_range_window_m values (default 0 8; 0: the median alone)",
    )
    args = ap.parse_args()
    torch.set_num_threads(1)
    log = RadarLog(args.log)
    gt = ground_truth_trajectory(log)
    kind = sections_of_frames(gt, "mixed", args.duration, args.seed)
    err: dict[float, dict[str, list]] = {w: {} for w in args.windows}
    for chunk in args.chunks:
        a, b = (int(v) for v in chunk.split(":"))
        ests = {
            w: CorrelativeEstimator(
                deskew=DeskewSettings(velocity_source=args.velocity),
                conditioning=ConditioningSettings(background_range_window_m=w),
            )
            for w in args.windows
        }
        scans: dict[int, object] = {}
        for f in range(a, b + 1):  # frame f: scan f + 1 in scan f's frame
            prev, cur = (scans.setdefault(i, log[i]) for i in (f, f + 1))
            nxt = scans.setdefault(f + 2, log[f + 2]) if f + 2 < len(log) else None
            for w, est in ests.items():
                e = est.estimate(prev, cur, upcoming=nxt)
                d = e.mean - gt.relative[f] if e.valid else np.full(3, np.nan)
                err[w].setdefault(str(kind[f]), []).append(d)
            scans.pop(f, None)
    print(
        "| velocity | window (m) | section (frames) | t_x RMS (m) | median Δt (m) "
        "| yaw RMS (°) | catastrophic | invalid |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for w in args.windows:
        for k, rows in err[w].items():
            r = np.asarray(rows)
            ex = r[:, 0]
            print(
                f"| {args.velocity} | {w:g} | {k} ({len(r)}) | {np.sqrt(np.nanmean(ex**2)):.4f} | "
                f"{np.nanmedian(np.hypot(r[:, 0], r[:, 1])):.4f} | "
                f"{np.degrees(np.sqrt(np.nanmean(r[:, 2] ** 2))):.3f} | "
                f"{int(np.sum(np.abs(ex) > CATASTROPHIC_TX_M))} | {int(np.isnan(ex).sum())} |"
            )


if __name__ == "__main__":
    main()
