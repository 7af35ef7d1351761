"""One hour of scans through the default pipeline: does resident memory stay flat?

Streams ``--scans`` (default 14,160: 59 minutes at 4 Hz) 400 × 3600 scans through
``Pipeline.run`` (``correlative`` + ``doppler`` + ``softmax``) without touching disk.
The scans come from the simulator's API in memory: rendering an hour of scans would
take longer than the pipeline itself, so ``--segment-s`` seconds of the ``mixed``
route are rendered once (``simulate_route``) and replayed in a loop, each scan a fresh
copy of its power array with its timestamps moved on by the loop's length, so every
scan is a new allocation with new timestamps, as a decoded PNG would be (at each
loop's seam the motion jumps back to the segment's start: memory, not accuracy, is
measured here). Records the peak and the current RSS at each probe; the result is
written (atomically) after every probe, so an interrupted run still leaves its
figures.

    python benchmarks/bench_soak.py [--scans 14160] [--json benchmarks/results/soak.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from pathlib import Path

import torch
from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parent))

from measure import current_rss_mib, machine, peak_rss_mib  # noqa: E402

from fusionodom.pipeline import Pipeline, PipelineConfig  # noqa: E402
from fusionodom.sim import simulate_route  # noqa: E402


def _commit() -> str:
    """The checked-out commit (the soak takes an hour: the page says what it measured)."""
    import subprocess

    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True, cwd=Path(__file__).parent).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scans", type=int, default=14_160)
    ap.add_argument("--segment-s", type=float, default=30.0, help="rendered once, looped")
    ap.add_argument("--route", default="mixed")
    ap.add_argument("--probes", type=int, nargs="+",
                    default=[100, 1_000, 2_000, 4_000, 6_000, 8_000, 10_000, 12_000, 14_000])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    t_start = time.perf_counter()
    segment = [item.scan for item in simulate_route(args.route, duration_s=args.segment_s,
                                                    seed=0)]
    loop_us = int(segment[-1].timestamp - segment[0].timestamp) + 250_000
    render_s = time.perf_counter() - t_start
    out: dict[str, object] = {
        "machine": machine(), "scans": args.scans, "segment_scans": len(segment),
        "shape": f"{segment[0].num_azimuths}×{segment[0].num_bins}",
        "render_s": render_s, "rss_after_render_mib": current_rss_mib(), "probes": {},
        "command": "python " + " ".join([Path(sys.argv[0]).as_posix(), *sys.argv[1:]]),
        "commit": _commit(),
    }
    probes: dict[str, dict] = out["probes"]  # type: ignore[assignment]
    t0 = time.perf_counter()

    def save() -> None:
        if args.json:
            tmp = Path(args.json).with_suffix(".tmp")
            tmp.parent.mkdir(parents=True, exist_ok=True)
            tmp.write_text(json.dumps(out, indent=1))
            os.replace(tmp, args.json)

    def scans():
        for k in range(args.scans):
            s = segment[k % len(segment)]
            shift = (k // len(segment)) * loop_us
            yield dataclasses.replace(
                s, power=s.power.copy(), timestamps=s.timestamps + shift,
                timestamp=int(s.timestamp + shift), source=None,
            )
            n = k + 1
            if n in args.probes:
                probes[str(n)] = {"peak_rss_mib": peak_rss_mib(), "rss_mib": current_rss_mib(),
                                  "elapsed_s": time.perf_counter() - t0}
                save()

    pipe = Pipeline.from_config(PipelineConfig())
    traj = pipe.run(tqdm(scans(), total=args.scans, unit="scan", mininterval=5),
                    progress=False)
    wall = time.perf_counter() - t0
    out.update(wall_s=wall, scans_per_s=args.scans / wall, poses=len(traj.timestamps),
               final_peak_rss_mib=peak_rss_mib())
    p = probes
    if "1000" in p and "14000" in p:
        out["peak_growth_1000_to_14000_pct"] = 100.0 * (
            p["14000"]["peak_rss_mib"] / p["1000"]["peak_rss_mib"] - 1.0)
    save()
    for k, v in p.items():
        print(f"after {int(k):6d} scans: peak RSS {v['peak_rss_mib']:.0f} MiB, "
              f"now {v['rss_mib']:.0f} MiB ({v['elapsed_s']:.0f} s)")
    if "peak_growth_1000_to_14000_pct" in out:
        growth = out["peak_growth_1000_to_14000_pct"]
        print(f"peak RSS growth 1,000 → 14,000 scans: {growth:+.1f} %")


if __name__ == "__main__":
    main()
