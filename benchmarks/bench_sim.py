"""Simulator throughput at the full 400 × 3600 configuration, PNG writing included.

Usage::

    .venv/bin/python benchmarks/bench_sim.py [--routes tunnel campus mixed wall]
        [--seconds 15] [--azimuths 400 --bins 3600]

For each route it writes a log of ``--seconds`` to a temporary directory with
``fusionodom.sim.write_log`` (the same code path as ``fusionodom simulate``), timing
every scan from one written scan to the next, and reports the median seconds per
scan, its inverse (scans per second), the overall rate including world generation,
and the CPU time per scan. A second pass renders the same route in memory
(``simulate_route``) to separate rendering from PNG encoding. The load average is
printed because the machine may be shared.
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

from fusionodom.sim import SensorConfig, build_route, simulate, write_log


def cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def bench(route: str, seconds: float, sensor: SensorConfig, seed: int) -> dict[str, float]:
    stamps: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        c0 = cpu_s()
        summary = write_log(
            Path(tmp) / "log",
            route=route,
            duration_s=seconds,
            seed=seed,
            sensor=sensor,
            progress=lambda d, n: stamps.append(time.perf_counter()),
        )
        wall = time.perf_counter() - t0
        cpu = cpu_s() - c0
    per_scan = np.diff(stamps)[1:]  # skip the first (world generation, warm-up)
    scene = build_route(route, duration_s=seconds, seed=seed)
    r_stamps = []
    for _ in simulate(scene, sensor=sensor, seed=seed):
        r_stamps.append(time.perf_counter())
    render = np.diff(r_stamps)[1:]
    return {
        "scans": summary.scans,
        "median_s_per_scan": float(np.median(per_scan)),
        "p90_s_per_scan": float(np.percentile(per_scan, 90)),
        "overall_scans_per_s": summary.scans / wall,
        "cpu_s_per_scan": cpu / summary.scans,
        "render_median_s": float(np.median(render)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--routes", nargs="+", default=["tunnel", "campus", "mixed", "wall"])
    ap.add_argument("--seconds", type=float, default=15.0)
    ap.add_argument("--azimuths", type=int, default=400)
    ap.add_argument("--bins", type=int, default=3600)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    sensor = SensorConfig(num_azimuths=args.azimuths, num_bins=args.bins)
    print(
        f"sensor {sensor.num_azimuths} x {sensor.num_bins}, {args.seconds:g} s per route, "
        f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}"
    )
    print(
        f"{'route':8s} {'scans':>5s} {'median s/scan':>13s} {'scans/s':>8s} {'p90 s':>7s} "
        f"{'overall/s':>9s} {'cpu s/scan':>10s} {'render s':>9s}"
    )
    for route in args.routes:
        r = bench(route, args.seconds, sensor, args.seed)
        med = r["median_s_per_scan"]
        print(
            f"{route:8s} {r['scans']:5d} {med:13.4f} {1 / med:8.2f} {r['p90_s_per_scan']:7.4f} "
            f"{r['overall_scans_per_s']:9.2f} {r['cpu_s_per_scan']:10.4f} "
            f"{r['render_median_s']:9.4f}"
        )
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
