"""Speed (and accuracy) of the estimators, measured side by side in one run.

1. Correlative matching at 256² (0.25 m/px) on synthetic pairs with known motion
   (up to ±3 m, ±5°): the Fourier matcher (Fast-MbyM style) against a
   Masking-by-Moving-style exhaustive rotation search (``mbym_baseline.py``) at several
   angle steps; the ratio is taken against the coarsest step that is at least as
   accurate in rotation (RMS) as the Fourier matcher.
2. The Doppler estimator on a 400 × 3600 scan (CTS350-X size): time per scan (each scan
   is processed once; the pair step reuses the previous scan's cached velocity).

Times are medians over repeats (this is a shared 2-core machine: single runs are noisy).

    .venv/bin/python benchmarks/bench_estimators.py [--pairs 12] [--repeats 7]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the synthetic scan renderer of the tests
sys.path.insert(0, str(Path(__file__).resolve().parent))

from mbym_baseline import mbym_match  # noqa: E402
from synthetic_radar import render_scan, rich_scene  # noqa: E402

from fusionodom.estimators.correlative import (  # noqa: E402  # noqa: E402
    CorrelativeEstimator,
    match_features,
    match_images,
    scan_features,
    scan_image,
)
from fusionodom.estimators.doppler import DopplerConfig, DopplerEstimator, scan_velocity  # noqa: E402


def median_time(fn, repeats: int) -> float:
    fn()  # warm-up (lazy tables, allocator)
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t0)
    return statistics.median(runs)


def make_pairs(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    est = CorrelativeEstimator(cart_resolution_m=0.25, cart_pixels=256)
    out = []
    for k in tqdm(range(n), desc="rendering pairs", leave=False):
        pose = np.array([rng.uniform(-3, 3), rng.uniform(-3, 3), np.deg2rad(rng.uniform(-5, 5))])
        sc = rich_scene(1000 + k)
        a = render_scan(sc, (0, 0, 0), seed=2 * k)
        b = render_scan(sc, pose, t0=1_600_000_000_250_000, seed=2 * k + 1)
        ia = torch.from_numpy(scan_image(a, est.config)[0])
        ib = torch.from_numpy(scan_image(b, est.config)[0])
        out.append((a, b, ia, ib, pose))
    return est, out


def errors(poses, truth):
    e = np.asarray(poses) - np.asarray(truth)
    t = np.abs(e[:, :2])
    r = np.abs(np.rad2deg(e[:, 2]))
    return {
        "t_rms": float(np.sqrt(np.mean(t**2))),
        "t_max": float(t.max()),
        "r_rms": float(np.sqrt(np.mean(r**2))),
        "r_max": float(r.max()),
    }


def bench_correlative(n_pairs: int, repeats: int) -> None:
    est, pairs = make_pairs(n_pairs)
    s = est.settings
    truth = [p[4] for p in pairs]
    steps = (0.5, 0.25, 0.1)
    with torch.no_grad():
        fourier = [match_images(p[2], p[3], s).pose[0].double().numpy() for p in pairs]
        fe = errors(fourier, truth)
        mbym_err = {
            st: errors([mbym_match(p[2], p[3], s, 6.0, st).double().numpy() for p in pairs], truth)
            for st in steps
        }
        feats = [scan_features(p[2][None], s) for p in pairs]
        methods = {"fourier (both scans' features)": None, "fourier (streaming)": None}
        methods.update({f"MbyM ±6°, step {st}°": st for st in steps})
        times: dict[str, list[float]] = {m: [] for m in methods}
        # Round robin: every repeat times every method on the same pair back to back, so
        # the load of this shared machine hits all methods alike; ratios are paired.
        for _ in tqdm(range(repeats), desc="timing rounds", leave=False):
            for p, f in zip(pairs, feats, strict=True):
                for name, st in methods.items():
                    if name.startswith("fourier (both"):
                        fn = lambda p=p: match_images(p[2], p[3], s)  # noqa: E731
                    elif name.startswith("fourier"):
                        fn = lambda p=p, f=f: match_features(  # noqa: E731
                            f, scan_features(p[3][None], s), s
                        )
                    else:
                        fn = lambda p=p, st=st: mbym_match(p[2], p[3], s, 6.0, st)  # noqa: E731
                    t0 = time.perf_counter()
                    fn()
                    times[name].append(time.perf_counter() - t0)
    med = {m: statistics.median(v) for m, v in times.items()}
    # Full estimator per pair in a stream (polar → Cartesian of the new scan included).
    scans = [p[0] for p in pairs]

    def stream():
        e = CorrelativeEstimator(cart_resolution_m=0.25, cart_pixels=256)
        for a, b in zip(scans[:-1], scans[1:], strict=True):
            e.estimate(a, b)

    t_est = median_time(stream, max(3, repeats // 2)) / (len(scans) - 1)
    print(
        f"\nCorrelative matching, 256² at 0.25 m/px, {n_pairs} pairs (|t| ≤ 3 m, |θ| ≤ 5°), "
        f"{repeats} rounds"
    )
    head = ("median ms", "t rms m", "t max m", "θ rms °", "θ max °")
    print(
        f"{'method':34s} "
        + " ".join(f"{h:>10s}" if i == 0 else f"{h:>8s}" for i, h in enumerate(head))
    )
    for name, st in methods.items():
        e = fe if st is None else mbym_err[st]
        print(
            f"{name:34s} {med[name] * 1e3:10.1f} {e['t_rms']:8.3f} {e['t_max']:8.3f} "
            f"{e['r_rms']:8.3f} {e['r_max']:8.3f}"
        )
    print(f"{'estimator.estimate (streaming)':34s} {t_est * 1e3:10.1f}  (incl. polar→Cartesian)")
    full = np.asarray(times["fourier (both scans' features)"])
    stream_t = np.asarray(times["fourier (streaming)"])
    for st in steps:
        tm = np.asarray(times[f"MbyM ±6°, step {st}°"])
        e = mbym_err[st]
        verdict = "as accurate" if e["r_rms"] <= fe["r_rms"] else "less accurate"
        print(
            f"MbyM step {st}° / Fourier: paired median ratio {np.median(tm / full):5.1f}× "
            f"(streaming {np.median(tm / stream_t):5.1f}×); MbyM θ rms {e['r_rms']:.3f}° vs "
            f"{fe['r_rms']:.3f}°: {verdict}"
        )
    ok = [st for st in steps if mbym_err[st]["r_rms"] <= fe["r_rms"]]
    st = max(ok) if ok else min(steps)
    tm = np.asarray(times[f"MbyM ±6°, step {st}°"])
    note = "" if ok else " (no step reaches the Fourier rotation accuracy; the finest is used)"
    print(
        f"equal accuracy: MbyM step {st}°{note}: Fourier {np.median(tm / full):.1f}× faster "
        f"(streaming: {np.median(tm / stream_t):.1f}×)"
    )


def bench_doppler(repeats: int) -> None:
    sc = rich_scene(0, radius=150.0, n_points=1500)
    v = (12.0, 0.8)
    kw = dict(body_velocity=v, chirp="even_up", bins=3600, bin_size=0.0438, distort=True)
    s0 = render_scan(sc, (0, 0, 0), seed=0, **kw)
    s1 = render_scan(sc, (3, 0.2, 0), seed=1, t0=1_600_000_000_250_000, **kw)
    cfg = DopplerConfig()
    # The same fit without the two guards (moving objects, 2r ghosts), timed side by
    # side (alternating, CPU time of this process) for what the guards cost.
    bare = DopplerConfig(
        radial=dataclasses.replace(cfg.radial, ghost_2r_guard_bins=0),
        fit=dataclasses.replace(cfg.fit, moving_guard_deg=0.0),
    )
    runs, cpu, cpu_bare = [], [], []
    scan_velocity(s0, cfg)
    scan_velocity(s0, bare)
    for _ in range(repeats * 5):
        t0, c0 = time.perf_counter(), time.process_time()
        scan_velocity(s0, cfg)
        runs.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        c0 = time.process_time()
        scan_velocity(s0, bare)
        cpu_bare.append(time.process_time() - c0)
    t_scan, t_min = statistics.median(runs), min(runs)
    c_med, c_bare = statistics.median(cpu), statistics.median(cpu_bare)

    def pair():
        # Fresh scan objects: the per-scan store shared by the estimators (keyed by
        # scan identity) would otherwise answer from the fits timed above.
        DopplerEstimator().estimate(dataclasses.replace(s0), dataclasses.replace(s1))

    t_pair = median_time(pair, repeats * 2)
    fit = scan_velocity(s0, cfg)
    size = f"{s0.num_azimuths} × {s0.num_bins}"
    print(f"\nDoppler on a {size} scan ({torch.get_num_threads()} torch threads)")
    print(
        f"  per scan (radial velocities + fit): median {t_scan * 1e3:.1f} ms, "
        f"fastest {t_min * 1e3:.1f} ms of {len(runs)}  (target < 20 ms)"
    )
    print(
        f"  CPU per scan, default {c_med * 1e3:.1f} ms against {c_bare * 1e3:.1f} ms without "
        f"the moving-object guard and the 2r ghost gate ({c_med / c_bare:.2f}×, alternating)"
    )
    print(f"  per pair with both scans uncached:  {t_pair * 1e3:.1f} ms")
    print(
        f"  fit: v = ({fit.v[0]:.3f}, {fit.v[1]:.3f}) m/s, truth {v}, "
        f"inliers {fit.inliers}/{fit.measurements}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=12)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--only", choices=("correlative", "doppler"), default=None)
    ap.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    args = ap.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    print(f"torch threads: {torch.get_num_threads()}")
    if args.only in (None, "correlative"):
        bench_correlative(args.pairs, args.repeats)
    if args.only in (None, "doppler"):
        bench_doppler(args.repeats)


if __name__ == "__main__":
    main()
