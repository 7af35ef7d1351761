"""Ablation of the correlative matcher's input conditioning, sub-pixel peaks and de-skew.

Renders each simulated route once (cached under ``--cache``), then runs the raw
``correlative`` matcher with each variant on the same scans and prints, per route and
variant, the median per-frame translation error, the yaw RMS and the median time per
scan in a stream (the new scan's features + the match; the previous scan's are
cached; this shared 2-core machine):

    .venv/bin/python benchmarks/ablation_matcher.py --routes campus mixed --duration 20
"""

from __future__ import annotations

import argparse
import pickle
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from fusionodom.estimators.correlation import SubpixelSettings
from fusionodom.estimators.correlative import CorrelativeEstimator
from fusionodom.radar.conditioning import ConditioningSettings
from fusionodom.sim import simulate_route

#: name → CorrelativeEstimator keyword overrides (dotted names for nested settings).
VARIANTS: dict[str, dict] = {
    "raw input": {"conditioning": ConditioningSettings(enabled=False)},
    "no near blank": {"conditioning": ConditioningSettings(min_range_m=0.0)},
    "no background": {"conditioning": ConditioningSettings(background=False)},
    "speckle none": {"conditioning": ConditioningSettings(speckle="none")},
    "speckle cfar": {"conditioning": ConditioningSettings(speckle="cfar")},
    "quadratic peaks": {"subpixel": SubpixelSettings(upsample=1)},
    "default": {},
}


def load(route: str, duration: float, seed: int, cache: Path) -> list:
    path = cache / f"{route}_{duration:g}s_seed{seed}.pkl"
    if path.exists():
        return pickle.loads(path.read_bytes())
    items = list(tqdm(simulate_route(route, duration_s=duration, seed=seed), desc=route))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(pickle.dumps(items))
    return items


def evaluate(items: list, overrides: dict) -> tuple[float, float, float, int]:
    """(median |t| error m, yaw RMS deg, median s per scan, pairs) over consecutive pairs."""
    est = CorrelativeEstimator(**overrides)
    et, ey, dt = [], [], []
    for k in range(1, len(items)):
        prev, cur = items[k - 1].scan, items[k].scan
        rel = items[k].truth.relative
        t0 = time.perf_counter()
        e = est.estimate(prev, cur)
        dt.append(time.perf_counter() - t0)
        if not e.valid:
            continue
        et.append(np.hypot(*(e.mean[:2] - rel[:2])))
        ey.append(np.rad2deg(np.angle(np.exp(1j * (e.mean[2] - rel[2])))))
    return (
        float(np.median(et)),
        float(np.sqrt(np.mean(np.square(ey)))),
        float(np.median(dt)),
        len(et),
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--routes", nargs="+", default=["campus", "mixed"])
    ap.add_argument("--duration", type=float, default=20.0, help="seconds per route (default 20)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    ap.add_argument("--cache", type=Path, default=Path("/tmp/fusionodom_ablation"))
    args = ap.parse_args()
    print("| route | variant | median per-frame |Δt| (m) | yaw RMS (°) | time per scan (ms) |")
    print("|---|---|---|---|---|")
    for route in args.routes:
        items = load(route, args.duration, args.seed, args.cache)
        for name in args.variants:
            med, yaw, sec, n = evaluate(items, VARIANTS[name])
            print(f"| {route} ({n} pairs) | {name} | {med:.4f} | {yaw:.3f} | {1e3 * sec:.0f} |")


if __name__ == "__main__":
    main()
