"""Ablation of the correlative matcher: input conditioning, sub-pixel peaks, de-skew, grids.

Renders each simulated route once (cached under ``--cache``), then runs the raw
``correlative`` matcher in every variant on the same scans, round-robin per pair (so
the timings share the machine's load), and prints per route and variant the median
per-frame translation error, the yaw RMS, the median yaw error and the median time per
scan in a stream, wall and CPU (the new scan's image and features + the match; the
previous scan's are cached):

    .venv/bin/python benchmarks/ablation_matcher.py --routes campus mixed --duration 20

``--decompose`` also prints, per variant, the per-frame error split into bias and spread
per axis and its dependence on the speed (least-squares slope of the t_x error against
the true forward speed, and the median error above and below 6 m/s).

A variant with ``deskew.lookahead=1`` gets the next scan (``upcoming``) for every pair
but the last, as log replay gives it. ``--streams N`` also times each variant as a
stream of its own (N alternating rounds), the Doppler fit included.
"""

from __future__ import annotations

import argparse
import pickle
import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from fusionodom.core.options import parse_assignment
from fusionodom.estimators.correlative import CorrelativeEstimator, SubpixelSettings
from fusionodom.estimators.doppler import DopplerConfig
from fusionodom.estimators.motion_source import doppler_velocity
from fusionodom.radar.conditioning import ConditioningSettings
from fusionodom.radar.deskew import DeskewSettings
from fusionodom.sim import SensorConfig, simulate_route

RAW = ConditioningSettings(enabled=False)
QUAD = SubpixelSettings(upsample=1)
NO_DESKEW = DeskewSettings(enabled=False, doppler_shift=False)

#: name → CorrelativeEstimator keyword overrides.
VARIANTS: dict[str, dict] = {
    "old matcher (raw, quadratic, no de-skew)": dict(
        conditioning=RAW, subpixel=QUAD, deskew=NO_DESKEW
    ),
    "+ conditioning": dict(subpixel=QUAD, deskew=NO_DESKEW),
    "+ conditioning + sub-pixel": dict(deskew=NO_DESKEW),
    "+ conditioning + sub-pixel + de-skew": dict(
        deskew=DeskewSettings(refine=False, lookahead=0)
    ),
    "default (all three, refine when yaw rate changes > 0.25 °/s, one-scan lookahead)": {},
    "default − conditioning": dict(conditioning=RAW),
    "default − sub-pixel": dict(subpixel=QUAD),
    "default − de-skew": dict(deskew=NO_DESKEW),
    "default, de-skew without ±βu": dict(deskew=DeskewSettings(doppler_shift=False)),
    "default, velocity from previous estimate": dict(
        deskew=DeskewSettings(velocity_source="previous")
    ),
    "default, no near blanking": dict(conditioning=ConditioningSettings(min_range_m=0.0)),
    "default, no background": dict(conditioning=ConditioningSettings(background=False)),
    "default, speckle none": dict(conditioning=ConditioningSettings(speckle="none")),
    "default, speckle CA-CFAR": dict(conditioning=ConditioningSettings(speckle="cfar")),
    "default, upsample 4": dict(subpixel=SubpixelSettings(upsample=4)),
    "default, upsample 64": dict(subpixel=SubpixelSettings(upsample=64)),
    "default, 512 px at 0.25 m/px": dict(cart_pixels=512),
    "default, 1440 angles": dict(n_angles=1440),
    "default, always refine": dict(deskew=DeskewSettings(refine_min_yaw_rate_deg_s=0.0)),
    "default, refine when yaw rate changes > 1 °/s": dict(
        deskew=DeskewSettings(refine_min_yaw_rate_deg_s=1.0)
    ),
    "default, 2 row-search iterations": dict(deskew=DeskewSettings(iterations=2)),
    # 21–22: the causal matcher (the default before the lookahead; index 4 and 18 then).
    "causal: default with lookahead=0": dict(deskew=DeskewSettings(lookahead=0)),
    "causal, always refine": dict(
        deskew=DeskewSettings(lookahead=0, refine_min_yaw_rate_deg_s=0.0)
    ),
    "default, preview without refine": dict(deskew=DeskewSettings(refine=False)),
    # 24–26: the grid at 256 px (the default until session 8): a shorter range, finer
    # pixels; and 384 px (the default since session 8).
    "default, 48 m range (256 px at 0.375 m/px)": dict(cart_pixels=256, max_range_m=48.0),
    "default, 40 m range (256 px at 0.3125 m/px)": dict(cart_pixels=256, max_range_m=40.0),
    "default, 384 px at 0.333 m/px": dict(cart_pixels=384),
    # 27–29: the per-range background quantile over azimuth (0.5: the median).
    "default, background median (quantile 0.5)": dict(
        conditioning=ConditioningSettings(background_quantile=0.5)
    ),
    "default, background quantile 0.75": dict(
        conditioning=ConditioningSettings(background_quantile=0.75)
    ),
    "default, background quantile 0.9": dict(
        conditioning=ConditioningSettings(background_quantile=0.9)
    ),
    # 30–32: each row's own level along range (block median) where above the median.
    "default, range-local background 4 m": dict(
        conditioning=ConditioningSettings(background_range_window_m=4.0)
    ),
    "default, range-local background 8 m": dict(
        conditioning=ConditioningSettings(background_range_window_m=8.0)
    ),
    "default, range-local background 16 m": dict(
        conditioning=ConditioningSettings(background_range_window_m=16.0)
    ),
    # 33–34: the finer grid with a background that removes the shadows (at 0.5 m/px both
    # left the car park's t_x short by 2 %; at 0.25 m/px not).
    "default, 512 px at 0.25 m/px, background quantile 0.75": dict(
        cart_pixels=512, conditioning=ConditioningSettings(background_quantile=0.75)
    ),
    "default, 512 px at 0.25 m/px, range-local background 8 m": dict(
        cart_pixels=512, conditioning=ConditioningSettings(background_range_window_m=8.0)
    ),
    # 35: the same with the row level capped at the ring's upper quartile.
    "default, 512 px at 0.25 m/px, range-local background 8 m capped at q0.75": dict(
        cart_pixels=512,
        conditioning=ConditioningSettings(
            background_range_window_m=8.0, background_range_cap_quantile=0.75
        ),
    ),
    # 36: the grid of sessions 1–7.
    "default, 256 px at 0.5 m/px (the default until session 8)": dict(cart_pixels=256),
}


def load(route: str, duration: float, seed: int, cache: Path, artefacts: bool) -> list:
    tag = "" if artefacts else "_noart"
    path = cache / f"{route}_{duration:g}s_seed{seed}{tag}.pkl"
    if path.exists():
        return pickle.loads(path.read_bytes())
    sensor = SensorConfig(artefacts=artefacts)
    it = simulate_route(route, duration_s=duration, seed=seed, sensor=sensor)
    items = list(tqdm(it, desc=f"render {route}", leave=False))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(pickle.dumps(items))
    return items


def evaluate(
    items: list, names: list[str], errors: dict[str, list] | None = None
) -> dict[str, tuple[float, float, float, float, int]]:
    """Per variant: (median |Δt| m, yaw RMS °, median |Δyaw| °, median wall and CPU s
    per scan, pairs). ``errors``, when given, receives per variant the rows
    ``(e_x, e_y, true forward speed)`` of every valid pair (m, m, m/s)."""
    ests = {n: CorrelativeEstimator(**VARIANTS[n]) for n in names}
    # The de-skew's Doppler velocity fit is made once per scan and shared with the
    # `doppler` estimator (which the default run has): fit it here, untimed, so that every
    # variant's time is the matcher's alone (the fit's own cost is printed).
    fit_s = []
    for it in items:
        _ = it.scan.power_float  # cached on the scan: not the first variant's cost
        t0 = time.process_time()
        doppler_velocity(it.scan, DopplerConfig())
        fit_s.append(time.process_time() - t0)
    ms = 1e3 * np.median(fit_s)
    print(f"Doppler fit (shared, not in the times below): {ms:.0f} ms CPU per scan")
    et: dict[str, list] = {n: [] for n in names}
    ey: dict[str, list] = {n: [] for n in names}
    dt: dict[str, list] = {n: [] for n in names}
    cpu: dict[str, list] = {n: [] for n in names}
    for k in tqdm(range(1, len(items)), desc="pairs", leave=False):
        prev, cur = items[k - 1].scan, items[k].scan
        # The next scan, as log replay passes it to an estimator with lookahead (the
        # last pair gets none: its estimate is the causal one).
        nxt = items[k + 1].scan if k + 1 < len(items) else None
        rel = items[k].truth.relative
        # The shared store keeps the fits of the last 16 scans only: put this pair's
        # (and the next scan's) back, untimed, or whichever variant touches a scan first
        # pays its fit (a lookahead variant touches every scan first, a pair early).
        for s in (prev, cur, nxt):
            if s is not None:
                doppler_velocity(s, DopplerConfig())
        for n in names:
            t0, c0 = time.perf_counter(), time.process_time()
            if ests[n].lookahead:
                e = ests[n].estimate(prev, cur, upcoming=nxt)
            else:
                e = ests[n].estimate(prev, cur)
            dt[n].append(time.perf_counter() - t0)
            cpu[n].append(time.process_time() - c0)
            if e.valid:
                et[n].append(np.hypot(*(e.mean[:2] - rel[:2])))
                if errors is not None:
                    errors.setdefault(n, []).append(
                        (*(e.mean[:2] - rel[:2]), float(items[k].truth.velocity[0]))
                    )
                ey[n].append(np.rad2deg(np.angle(np.exp(1j * (e.mean[2] - rel[2])))))
    out = {}
    for n in names:
        y = np.asarray(ey[n])
        out[n] = (
            float(np.median(et[n])),
            float(np.sqrt(np.mean(y**2))),
            float(np.median(np.abs(y))),
            float(np.median(dt[n][1:])),
            float(np.median(cpu[n][1:])),
            len(et[n]),
        )
    return out


def decompose(rows: list) -> str:
    """Bias and spread per axis, and the speed dependence, of ``(e_x, e_y, v)`` rows."""
    a = np.asarray(rows, dtype=np.float64)
    ex, ey, v = a[:, 0] * 1e3, a[:, 1] * 1e3, a[:, 2]
    slope = np.polyfit(v, ex, 1)[0] if np.ptp(v) > 0 else float("nan")
    fast = v >= 6.0
    e = np.hypot(ex, ey)
    med = lambda m: f"{np.median(e[m]):.1f} ({m.sum()})" if m.any() else "–"  # noqa: E731
    return (
        f"e_x mean {ex.mean():+.1f} sd {ex.std():.1f} | e_y mean {ey.mean():+.1f} "
        f"sd {ey.std():.1f} mm | e_x slope {slope:+.2f} mm per m/s | median |e| "
        f"v ≥ 6 m/s {med(fast)}, below {med(~fast)} mm (pairs)"
    )


def time_streams(items: list, names: list[str], rounds: int) -> dict[str, float]:
    """Median CPU ms per scan of each variant as a whole stream of its own, in turn.

    Each variant runs over all pairs alone (fresh estimator), variants alternating over
    ``rounds`` rounds: the correlative estimator as it runs without a ``doppler``
    estimator beside it, so the Doppler fit of each scan is in (the shared store holds
    the last 16 scans' fits; a stream of 80 scans computes each one again).
    """
    cpu: dict[str, list] = {n: [] for n in names}
    for _ in range(rounds):
        for n in names:
            est = CorrelativeEstimator(**VARIANTS[n])
            for k in range(1, len(items)):
                nxt = items[k + 1].scan if est.lookahead and k + 1 < len(items) else None
                c0 = time.process_time()
                if est.lookahead:
                    est.estimate(items[k - 1].scan, items[k].scan, upcoming=nxt)
                else:
                    est.estimate(items[k - 1].scan, items[k].scan)
                if k > 1:
                    cpu[n].append(time.process_time() - c0)
    return {n: 1e3 * float(np.median(v)) for n, v in cpu.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--routes", nargs="+", default=["campus", "mixed"], help="default: campus mixed"
    )
    ap.add_argument("--duration", type=float, default=20.0, help="seconds per route (default 20)")
    ap.add_argument("--seed", type=int, default=1, help="route seed (default 1)")
    ap.add_argument(
        "--variants",
        nargs="+",
        type=int,
        default=None,
        help="indices into the variant list (default: all); 0 is the old matcher",
    )
    ap.add_argument(
        "--streams",
        type=int,
        default=0,
        help="also time each variant as a stream of its own, alternating, this many rounds "
        "(default 0: off)",
    )
    ap.add_argument(
        "--decompose",
        action="store_true",
        help="also print each variant's error bias, spread and speed dependence",
    )
    ap.add_argument("--no-artefacts", action="store_true", help="simulate without scan artefacts")
    ap.add_argument(
        "--estimator", action="append", default=[], type=parse_assignment, metavar="KEY=VALUE",
        help="a CorrelativeEstimator option under every variant, repeatable (a variant's own "
        "settings win); the tables before the eighth session were measured at 256 px: "
        "--estimator cart_pixels=256 --estimator covariance_temperature=0.002 (default: none)",
    )
    ap.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    ap.add_argument("--cache", type=Path, default=Path("/tmp/fusionodom_ablation"))
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    base = dict(args.estimator)
    for name, overrides in VARIANTS.items():
        VARIANTS[name] = {**base, **overrides}
    names = list(VARIANTS)
    if args.variants is not None:
        names = [names[i] for i in args.variants]
    print(
        "| route | variant | median Δt (m) | yaw RMS (°) | median Δyaw (°) "
        "| ms per scan (wall) | ms per scan (CPU) |"
    )
    print("|---|---|---|---|---|---|---|")
    for route in args.routes:
        items = load(route, args.duration, args.seed, args.cache, not args.no_artefacts)
        errors: dict[str, list] = {}
        res = evaluate(items, names, errors)
        for n in names:
            med, yaw, ymed, sec, cpu, k = res[n]
            row = f"{med:.4f} | {yaw:.3f} | {ymed:.3f} | {1e3 * sec:.0f} | {1e3 * cpu:.0f}"
            print(f"| {route} ({k} pairs) | {n} | {row} |")
        if args.decompose:
            for n in names:
                if errors.get(n):
                    print(f"| {route}, decomposed | {n} | {decompose(errors[n])} |")
        if args.streams:
            for n, ms in time_streams(items, names, args.streams).items():
                print(f"| {route}, separate streams | {n} | CPU {ms:.0f} ms per scan |")


if __name__ == "__main__":
    main()
