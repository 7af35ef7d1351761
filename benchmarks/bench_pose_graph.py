"""Is the pose-graph fuser's cost per step flat over a long drive? Step 100 vs 10,000.

Feeds ``--steps`` synthetic steps (estimates shaped like the real ones: a 129² score
volume and a 127-bin Doppler grid; a pool of 200 cycled) to one ``pose-graph`` fuser
and times every ``update``. A fixed-lag smoother should cost the same at step 10,000
as at step 100; a graph that keeps growing would not. Reports the median time per
step in a window of ±50 steps around each probe, and the process's resident memory.

    python benchmarks/bench_pose_graph.py [--steps 10100] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_fusers import make_steps  # noqa: E402
from measure import current_rss_mib  # noqa: E402

from fusionodom import create_fuser  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10_100)
    ap.add_argument("--probes", type=int, nargs="+", default=[100, 1_000, 10_000])
    ap.add_argument("--fuser", default="pose-graph")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    pool = make_steps(200)
    fuser = create_fuser(args.fuser)
    times = np.zeros(args.steps)  # wall s per step
    cpu = np.zeros(args.steps)  # CPU s per step (this process): less moved by other jobs
    rss = {}
    for k in tqdm(range(args.steps), desc=args.fuser, unit="step", mininterval=2):
        c0, t0 = time.process_time(), time.perf_counter()
        fuser.update(pool[k % len(pool)], 0.25)
        times[k] = time.perf_counter() - t0
        cpu[k] = time.process_time() - c0
        if k + 1 in args.probes:
            rss[k + 1] = current_rss_mib()
    out = {"fuser": args.fuser, "steps": args.steps, "probes": {}}
    for p in args.probes:
        if p + 50 > args.steps:
            continue
        w = times[max(0, p - 50) : p + 50]
        c = cpu[max(0, p - 50) : p + 50]
        out["probes"][str(p)] = {"median_ms": float(np.median(w) * 1e3),
                                 "cpu_median_ms": float(np.median(c) * 1e3),
                                 "q1_ms": float(np.percentile(w, 25) * 1e3),
                                 "q3_ms": float(np.percentile(w, 75) * 1e3),
                                 "rss_mib": rss.get(p)}
        print(f"step {p:6d}: median {np.median(w) * 1e3:.3f} ms/step "
              f"[{np.percentile(w, 25) * 1e3:.3f}–{np.percentile(w, 75) * 1e3:.3f}], "
              f"cpu {np.median(c) * 1e3:.3f} ms, "
              f"RSS {rss.get(p, float('nan')):.0f} MiB", flush=True)
    pr = out["probes"]
    if "100" in pr and "10000" in pr:
        out["ratio_10000_over_100"] = pr["10000"]["median_ms"] / pr["100"]["median_ms"]
        out["cpu_ratio_10000_over_100"] = (
            pr["10000"]["cpu_median_ms"] / pr["100"]["cpu_median_ms"]
        )
        print(f"step 10,000 / step 100: {out['ratio_10000_over_100']:.2f}× wall, "
              f"{out['cpu_ratio_10000_over_100']:.2f}× cpu")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
