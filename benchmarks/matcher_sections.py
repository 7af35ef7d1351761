"""Raw matcher, median against another background, per section of a simulated mixed log.

Runs the ``correlative`` matcher (the lookahead default) pair by pair on contiguous
chunks of frames of a log written by ``fusionodom simulate --route mixed``, each chunk
from a cold start, every conditioning variant on the same pairs, and prints per section
(``benchmarks/fusion_by_section.py``'s sections) the t_x RMS, the median |Δt|, the yaw
RMS, the mean t_x error (the along-track bias) and the catastrophic frames (|t_x error|
> 1 m). A cheaper stand-in for whole-log ``fusionodom run`` comparisons of the sparse
sections (link, tunnel, car park). ``--settings`` takes any ConditioningSettings
overrides per variant; ``--deskew`` and ``--estimator`` apply DeskewSettings and
CorrelativeEstimator overrides to every variant (e.g. ``--estimator cart_pixels=512``):

    fusionodom simulate --route mixed --seed 21 --duration 90 --out /tmp/mixed21
    python benchmarks/matcher_sections.py /tmp/mixed21 --seed 21 --velocity previous \\
        --chunks 119:147 148:209 301:358 --windows 0 8
    python benchmarks/matcher_sections.py /tmp/mixed21 --seed 21 --chunks 301:330 \\
        --settings - background_quantile=0.75 --estimator cart_pixels=512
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


def _overrides(spec: str) -> dict[str, float]:
    """``'a=1,b=2'`` → ``{'a': 1.0, 'b': 2.0}``; ``'-'`` → ``{}`` (the defaults)."""
    if spec == "-":
        return {}
    return {k: float(v) for k, v in (item.split("=") for item in spec.split(","))}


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
    ap.add_argument(
        "--settings",
        nargs="+",
        default=None,
        help="instead of --windows: ConditioningSettings overrides per variant, each "
        "'field=value,field=value' ('-': the defaults), e.g. - background_quantile=0.75",
    )
    ap.add_argument(
        "--deskew",
        default="-",
        help="DeskewSettings overrides for every variant, 'field=value,...' (booleans as "
        "0/1; default '-': none beyond --velocity)",
    )
    ap.add_argument(
        "--estimator",
        default="-",
        help="CorrelativeEstimator overrides for every variant, 'field=value,...' "
        "(integers where whole, e.g. cart_pixels=512; default '-': none)",
    )
    args = ap.parse_args()
    extra = {k: int(v) if v == int(v) else v for k, v in _overrides(args.estimator).items()}
    deskew = {"velocity_source": args.velocity, **_overrides(args.deskew)}
    for k in ("enabled", "doppler_shift", "refine"):
        if k in deskew:
            deskew[k] = bool(deskew[k])
    if "lookahead" in deskew:
        deskew["lookahead"] = int(deskew["lookahead"])
    if args.settings is None:
        variants = {f"window {w:g} m": {"background_range_window_m": w} for w in args.windows}
    else:
        variants = {v: _overrides(v) for v in args.settings}
    torch.set_num_threads(1)
    log = RadarLog(args.log)
    gt = ground_truth_trajectory(log)
    kind = sections_of_frames(gt, "mixed", args.duration, args.seed)
    err: dict[str, dict[str, list]] = {v: {} for v in variants}
    for chunk in args.chunks:
        a, b = (int(v) for v in chunk.split(":"))
        ests = {
            v: CorrelativeEstimator(
                deskew=DeskewSettings(**deskew),
                conditioning=ConditioningSettings(**kw),
                **extra,
            )
            for v, kw in variants.items()
        }
        scans: dict[int, object] = {}
        for f in range(a, b + 1):  # frame f: scan f + 1 in scan f's frame
            prev, cur = (scans.setdefault(i, log[i]) for i in (f, f + 1))
            nxt = scans.setdefault(f + 2, log[f + 2]) if f + 2 < len(log) else None
            for w, est in ests.items():
                e = (
                    est.estimate(prev, cur, upcoming=nxt)
                    if est.lookahead
                    else est.estimate(prev, cur)
                )
                d = e.mean - gt.relative[f] if e.valid else np.full(3, np.nan)
                err[w].setdefault(str(kind[f]), []).append(d)
            scans.pop(f, None)
    print(
        "| velocity | conditioning | section (frames) | t_x RMS (m) | median Δt (m) "
        "| e_x mean (mm) | yaw RMS (°) | catastrophic | invalid |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for w in variants:
        for k, rows in err[w].items():
            r = np.asarray(rows)
            ex = r[:, 0]
            print(
                f"| {args.velocity} | {w} | {k} ({len(r)}) | {np.sqrt(np.nanmean(ex**2)):.4f} | "
                f"{np.nanmedian(np.hypot(r[:, 0], r[:, 1])):.4f} | {1e3 * np.nanmean(ex):+.1f} | "
                f"{np.degrees(np.sqrt(np.nanmean(r[:, 2] ** 2))):.3f} | "
                f"{int(np.sum(np.abs(ex) > CATASTROPHIC_TX_M))} | {int(np.isnan(ex).sum())} |"
            )


if __name__ == "__main__":
    main()
