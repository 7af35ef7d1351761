"""The default classical run end to end (PNG decoding included), and where its time goes.

``correlative`` + ``doppler`` + ``softmax`` over a log at the sensor's size, as
``fusionodom run`` does it. Reports:

* scans per second over the whole log (after a warm-up on its first scans) in the
  default configuration, with the run's KITTI accuracy against the log's ground truth
  (the accuracy of docs/results.md when the log is the demo's: mixed route, seed 0);
* the same on a prefix of the log for torch threads × read-ahead, round robin so the
  load of a shared machine hits every variant alike;
* a cProfile summary (top functions by cumulative time) of one run.

    python benchmarks/bench_end_to_end.py --log LOG [--log-2000 LOG] [--json out.json]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import pstats
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))

from measure import machine, summarise  # noqa: E402

from fusionodom.io import RadarLog  # noqa: E402
from fusionodom.pipeline import Pipeline, PipelineConfig, ground_truth_trajectory  # noqa: E402
from fusionodom.pipeline.evaluation import evaluate  # noqa: E402


def timed_run(log: RadarLog, max_scans: int | None, read_ahead: int):
    """(trajectory, wall s, cpu s, scans) of one default run, after a short warm-up."""
    pipe = Pipeline.from_config(PipelineConfig())
    pipe.run(log, progress=False, max_scans=3, read_ahead=read_ahead)  # tables, allocator
    c0, t0 = time.process_time(), time.perf_counter()
    traj = pipe.run(log, progress=False, max_scans=max_scans, read_ahead=read_ahead)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return traj, wall, cpu, len(traj.timestamps)


def accuracy(log: RadarLog, traj) -> dict[str, object]:
    gt = ground_truth_trajectory(log)
    if gt is None:
        return {}
    m = evaluate(gt, traj)
    keys = ("translation_error_pct", "rotation_error_deg_per_km", "catastrophic_frames", "frames")
    return {k: m[k] for k in keys if k in m}


def profile_run(log: RadarLog, max_scans: int, read_ahead: int, top: int) -> list[str]:
    pipe = Pipeline.from_config(PipelineConfig())
    pipe.run(log, progress=False, max_scans=3, read_ahead=read_ahead)
    prof = cProfile.Profile()
    prof.enable()
    pipe.run(log, progress=False, max_scans=max_scans, read_ahead=read_ahead)
    prof.disable()
    buf = io.StringIO()
    st = pstats.Stats(prof, stream=buf)
    st.sort_stats("cumulative").print_stats(top)
    lines = [ln.rstrip() for ln in buf.getvalue().splitlines()]
    start = next(i for i, ln in enumerate(lines) if ln.lstrip().startswith("ncalls"))
    root = str(Path(__file__).resolve().parents[1]) + "/"
    return [ln.replace(root, "") for ln in lines[start:] if ln.strip()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--log", required=True, help="a log at the sensor's size (400 × 3600)")
    ap.add_argument("--log-2000", default=None, help="a 400 × 2000 log")
    ap.add_argument("--prefix", type=int, default=60, help="scans per variant run")
    ap.add_argument("--rounds", type=int, default=3, help="round-robin rounds of the variants")
    ap.add_argument("--threads", type=int, default=1,
                    help="torch threads of the full run and the profile (default 1)")
    ap.add_argument("--top", type=int, default=25, help="profile lines")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    out: dict[str, object] = {"machine": machine()}
    log = RadarLog(args.log)
    shape = f"{log[0].num_azimuths}×{log[0].num_bins}"

    # Variants side by side on a prefix of the log.
    variants = {(th, ra): ([], []) for th in (1, 2) for ra in (0, 2)}
    ref_traj = None
    for _ in range(args.rounds):
        for (th, ra), (walls, cpus) in variants.items():
            torch.set_num_threads(th)
            traj, wall, cpu, n = timed_run(log, args.prefix, ra)
            walls.append(wall / n)
            cpus.append(cpu / n)
            if ref_traj is None:
                ref_traj = traj
            elif th == 1:  # same thread count: the read-ahead must not change a bit
                assert np.array_equal(traj.relative, ref_traj.relative), "read-ahead changed it"
    table = {}
    print(f"{shape}, first {args.prefix} scans, {args.rounds} rounds:")
    for (th, ra), (walls, cpus) in variants.items():
        t = summarise(walls, cpus)
        table[f"threads={th} read_ahead={ra}"] = t.to_dict()
        print(f"  torch threads {th}, read-ahead {ra}: {t.per_s:6.1f} scans/s "
              f"({t.ms()} ms/scan; cpu {t.cpu_median_s * 1e3:.1f} ms/scan)", flush=True)
    out["variants"] = table

    torch.set_num_threads(args.threads)
    full = {}
    for path in (args.log, args.log_2000):
        if path is None:
            continue
        lg = RadarLog(path)
        traj, wall, cpu, n = timed_run(lg, None, 2)
        sh = f"{lg[0].num_azimuths}×{lg[0].num_bins}"
        full[sh] = {"scans": n, "wall_s": wall, "cpu_s": cpu, "scans_per_s": n / wall,
                    "cpu_ms_per_scan": cpu / n * 1e3, "accuracy": accuracy(lg, traj),
                    "threads": args.threads, "read_ahead": 2}
        print(f"full run {sh}, {n} scans, torch threads {args.threads}, read-ahead 2: "
              f"{n / wall:.1f} scans/s (cpu {cpu / n * 1e3:.1f} ms/scan); "
              f"accuracy {full[sh]['accuracy']}", flush=True)
    out["full"] = full
    out["profile"] = profile_run(log, args.prefix, 0, args.top)
    print("\n".join(out["profile"]))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
