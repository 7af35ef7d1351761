"""Accuracy of the estimators on synthetic scans with known motion (numbers for issue 4).

- correlative: pairs with |t| ≤ 3 m, |θ| ≤ 5° at 0.25 m/px (random first pose), and the
  along-track spread in a tunnel versus a feature-rich scene;
- doppler: v_x / v_y RMS at 2–20 m/s with lateral components, the bias caused by moving
  distractors (a chase car and oncoming traffic), and the real (stationary) Boreas scan.

    .venv/bin/python benchmarks/accuracy_estimators.py [--pairs 40] [--scans 40] [--sim ROUTE ...]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from tqdm import tqdm

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from synthetic_radar import Scene, render_scan, rich_scene, tunnel_scene  # noqa: E402

from fusionodom.estimators.correlative import CorrelativeEstimator  # noqa: E402
from fusionodom.estimators.doppler import DopplerConfig, scan_velocity  # noqa: E402
from fusionodom.geometry import between, compose  # noqa: E402
from fusionodom.io import RadarLog  # noqa: E402

T0 = 1_600_000_000_000_000


def correlative(n: int) -> None:
    rng = np.random.default_rng(7)
    est = CorrelativeEstimator(cart_resolution_m=0.25, cart_pixels=256)
    err = []
    for k in tqdm(range(n), desc="correlative pairs", leave=False):
        p0 = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-np.pi, np.pi)])
        rel = np.array([rng.uniform(-3, 3), rng.uniform(-3, 3), np.deg2rad(rng.uniform(-5, 5))])
        p1 = compose(p0, rel)
        sc = rich_scene(5000 + k)
        sc = Scene(sc.points + p0[:2], sc.amps, sc.velocity)
        a = render_scan(sc, p0, t0=T0, seed=2 * k)
        b = render_scan(sc, p1, t0=T0 + 250_000, seed=2 * k + 1)
        e = est.estimate(a, b)
        truth = between(p0, p1)
        d = e.mean - truth
        err.append([abs(d[0]), abs(d[1]), abs(np.rad2deg(np.angle(np.exp(1j * d[2]))))])
    err = np.asarray(err)
    print(f"correlative, {n} pairs (|t| ≤ 3 m, |θ| ≤ 5°, 256² at 0.25 m/px):")
    print(
        f"  t_x err rms {np.sqrt(np.mean(err[:, 0] ** 2)):.4f} max {err[:, 0].max():.4f} m; "
        f"t_y err rms {np.sqrt(np.mean(err[:, 1] ** 2)):.4f} max {err[:, 1].max():.4f} m; "
        f"θ err rms {np.sqrt(np.mean(err[:, 2] ** 2)):.4f} max {err[:, 2].max():.4f}°"
    )
    move = (2.0, 0.3, np.deg2rad(1.0))
    for name, sc in (("feature-rich", rich_scene(5)), ("tunnel", tunnel_scene())):
        a = render_scan(sc, (0, 0, 0), t0=T0, seed=1)
        b = render_scan(sc, move, t0=T0 + 250_000, seed=2)
        e = est.estimate(a, b)
        print(
            f"  {name:12s}: mean ({e.mean[0]:.3f}, {e.mean[1]:.3f}) m, "
            f"{np.rad2deg(e.mean[2]):.3f}°; σ = ({e.std[0]:.3f}, {e.std[1]:.3f}) m, "
            f"{np.rad2deg(e.std[2]):.3f}°; peak {e.info['peak']:.3f}, "
            f"sharpness {e.info['sharpness']:.1f}  (truth 2.0, 0.3 m, 1.0°)"
        )


def car(centre, velocity, seed, n=40):
    r = np.random.default_rng(seed)
    pts = np.asarray(centre, float) + r.uniform([-2.25, -0.9], [2.25, 0.9], (n, 2))
    return Scene(pts, np.full(n, 1.0), np.tile(np.asarray(velocity, float), (n, 1)))


def doppler(n: int) -> None:
    cfg = DopplerConfig()
    rng = np.random.default_rng(11)
    kw = dict(bins=1400, bin_size=0.0438, distort=True)
    err, bias = [], []
    for k in tqdm(range(n), desc="doppler scans", leave=False):
        v = np.array([rng.uniform(2, 20), rng.uniform(-2, 2)])
        base = rich_scene(6000 + k, radius=55.0, n_points=400)
        conv = ("even_up", "odd_up")[k % 2]
        s = render_scan(base, (0, 0, 0), body_velocity=v, chirp=conv, seed=k, **kw)
        f = scan_velocity(s, cfg)
        err.append(f.v - v)
        busy = (
            base
            + car((-12.0, 0.0), v, 3 * k)
            + car((-25.0, 3.5), v, 3 * k + 1)
            + car((20.0, -3.5), (-v[0], 0.0), 3 * k + 2)
            + car((-15.0, -3.5), (-v[0], 0.0), 3 * k + 3)
        )
        s2 = render_scan(busy, (0, 0, 0), body_velocity=v, chirp=conv, seed=k, **kw)
        bias.append(scan_velocity(s2, cfg).v - f.v)
    err, bias = np.asarray(err), np.asarray(bias)
    rms = np.sqrt(np.mean(err**2, axis=0))
    print(f"doppler, {n} scans at 2–20 m/s, |v_y| ≤ 2 m/s (motion-distorted sweeps):")
    print(
        f"  v_x rms {rms[0]:.4f} m/s, v_y rms {rms[1]:.4f} m/s, max |err| {np.abs(err).max():.4f}"
    )
    print(
        f"  distractors (2 co-moving + 2 oncoming cars): bias mean {bias.mean(0).round(4)}, "
        f"max |Δv| {np.abs(bias).max():.4f} m/s"
    )
    real = RadarLog(ROOT / "tests" / "data" / "boreas_log")[0]
    f = scan_velocity(real, cfg)
    print(
        f"  Boreas fixture (stationary): v = ({f.v[0]:.3f}, {f.v[1]:.3f}) m/s, |v| = "
        f"{np.hypot(*f.v):.3f}, σ = {np.sqrt(np.diag(f.cov)).round(3)}, "
        f"{f.inliers}/{f.measurements} inliers"
    )


def simulated(routes: list[str], duration_s: float) -> None:
    """Both estimators on the simulator's routes (speckle, traffic, motion distortion)."""
    from fusionodom.estimators.doppler import DopplerEstimator
    from fusionodom.sim import simulate_route

    def rms(a):
        return np.sqrt(np.mean(np.square(a), axis=0))

    for route in routes:
        items = list(
            tqdm(simulate_route(route, duration_s=duration_s, seed=1), desc=route, leave=False)
        )
        dop, cor = DopplerEstimator(), CorrelativeEstimator()
        ev, ed, ec, er, sx = [], [], [], [], []
        for k, it in enumerate(items):
            f = dop.velocity(it.scan)
            if f.valid:
                ev.append(f.v - it.truth.velocity[:2])
            if k == 0:
                continue
            prev, rel = items[k - 1].scan, it.truth.relative
            d = dop.estimate(prev, it.scan)
            c = cor.estimate(prev, it.scan)
            if d.valid:
                ed.append(d.mean[:2] - rel[:2])
            if c.valid:
                ec.append(c.mean[:2] - rel[:2])
                er.append(np.rad2deg(c.mean[2] - rel[2]))
                sx.append(c.std[0])
        print(
            f"simulated {route} ({len(items)} scans): doppler v rms {rms(ev).round(3)} m/s, "
            f"t rms {rms(ed).round(3)} m; correlative t rms {rms(ec).round(3)} m, "
            f"θ rms {rms(er):.3f}°, median σ_x {np.median(sx):.3f} m"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=40)
    ap.add_argument("--scans", type=int, default=40)
    ap.add_argument(
        "--sim",
        nargs="*",
        default=None,
        metavar="ROUTE",
        help="also run on simulated routes (e.g. --sim tunnel campus)",
    )
    ap.add_argument("--sim-duration", type=float, default=20.0)
    args = ap.parse_args()
    correlative(args.pairs)
    doppler(args.scans)
    if args.sim is not None:
        simulated(args.sim or ["tunnel", "campus"], args.sim_duration)


if __name__ == "__main__":
    main()
