"""Time per ``Fuser.update`` for every registered fuser, and per KITTI evaluation.

Synthetic estimates shaped like the real ones (a 129×129 correlation volume, 127-bin
Doppler grids). Reports medians over repeated runs and ratios to the ``none`` fuser.

    .venv/bin/python benchmarks/bench_fusers.py [--steps 400] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from fusionodom import create_fuser, list_fusers
from fusionodom.core import Estimate, ScoreGrid2D, gaussian_grid
from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.geometry import integrate
from fusionodom.metrics import evaluate_relative


def make_steps(n: int, seed: int = 0) -> list[dict[str, Estimate]]:
    rng = np.random.default_rng(seed)
    sxy = np.linspace(-8.0, 8.0, 129)
    tx_support = np.linspace(-1.0, 5.0, 127)
    steps = []
    for _ in range(n):
        tx, ty, th = 2.5 + rng.normal(0, 0.1), rng.normal(0, 0.05), rng.normal(0, 0.01)
        vol = -((sxy[:, None] - tx) ** 2 + (sxy[None, :] - ty) ** 2) / 0.05
        s = Estimate(mean=[tx, ty, th], cov=np.diag([4e-3, 4e-3, 1e-5]), name="correlative",
                     grids={"txy": ScoreGrid2D(sxy, sxy, vol)})
        d = Estimate(mean=[tx, ty, 0.0], cov=np.diag([2e-3, 5e-3, UNOBSERVED_VARIANCE]),
                     name="doppler", grids={"tx": gaussian_grid(tx, 2e-3, tx_support)})
        steps.append({"correlative": s, "doppler": d})
    return steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    steps = make_steps(args.steps)
    med: dict[str, float] = {}
    for name in list_fusers():
        runs = []
        for _ in range(args.repeats):
            f = create_fuser(name)
            t0 = time.perf_counter()
            for s in steps:
                f.update(s, 0.25)
            runs.append((time.perf_counter() - t0) / len(steps))
        med[name] = statistics.median(runs)
    base = med["none"]
    print(f"{'fuser':12s} {'median ms/update':>17s} {'x none':>8s}")
    for name, t in med.items():
        print(f"{name:12s} {t * 1e3:17.3f} {t / base:8.1f}")

    rng = np.random.default_rng(1)
    n = 4000  # ~1000 s of driving at 4 Hz, ~10 km
    gt = np.column_stack([2.5 + rng.normal(0, 0.2, n), rng.normal(0, 0.02, n),
                          0.01 * np.sin(np.arange(n) / 50)])
    est = gt + rng.normal(0, [0.03, 0.02, 0.002], (n, 3))
    integrate(gt)  # warm-up
    runs = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        m = evaluate_relative(gt, est)
        runs.append(time.perf_counter() - t0)
    print(f"KITTI metrics, {n} frames ({m.path_length_m / 1000:.1f} km, {m.segments} segments): "
          f"median {statistics.median(runs) * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
