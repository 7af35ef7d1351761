"""Doppler v_x scale bias per simulated route: slope of fitted v_x against the true v_x.

The scale bias is ``Σ v̂ v / Σ v² − 1`` over the scans with a valid fit (forward speed
above 1 m/s), in per cent, with its standard error.

``--residuals`` also breaks the bias down per radial measurement (every accepted
up/down pair, within 1 m/s of the truth ``u = v_x cos α + v_y sin α``): the same slope
per correlation-peak band and per range band (energy-weighted range of the pair), and
the least-squares regression ``u − u_true = u_true · (a + b·(peak − p̄) + c·(r − r̄)/100 m)``.
``--point-targets`` measures the shift error of single point returns (Gaussian, 1–4 bins
wide, on exponential noise) against the sub-bin fraction of the true shift.

    python benchmarks/doppler_scale_bias.py --routes tunnel campus mixed wall --duration 20
    python benchmarks/doppler_scale_bias.py --routes tunnel --residuals --point-targets
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from calibration_nees import route_arguments, simulated  # noqa: E402  (benchmarks/ on sys.path)

from fusionodom.estimators.doppler import (  # noqa: E402
    DopplerConfig,
    radial_velocities,
    scan_velocity,
)
from fusionodom.radar.zigzag import denoise_profiles_tensor, row_pair_shifts  # noqa: E402


def scale_bias(items: list, cfg: DopplerConfig) -> tuple[float, float, int]:
    """``(bias %, its standard error %, scans used)``."""
    est, true = [], []
    for scan, truth in items:
        v = truth.velocity
        fit = scan_velocity(scan, cfg)
        if fit.valid and v[0] > 1.0:
            est.append(fit.v[0])
            true.append(v[0])
    return _slope(np.asarray(est), np.asarray(true)) + (len(true),)


def _slope(e: np.ndarray, t: np.ndarray) -> tuple[float, float]:
    """``(100 (k − 1), 100 se(k))`` of the least-squares ``e ≈ k t`` through the origin."""
    k = float(np.sum(e * t) / np.sum(t * t))
    r = e - k * t
    se = float(np.sqrt(np.sum(r * r) / max(len(t) - 1, 1) / np.sum(t * t)))
    return 100.0 * (k - 1.0), 100.0 * se


def residuals(items: list, cfg: DopplerConfig) -> None:
    """Print the per-measurement breakdown of the scale bias (module docstring)."""
    u, ut, peak, rng = [], [], [], []
    for scan, truth in items:
        v = truth.velocity
        if v[0] <= 1.0 or not scan.has_doppler:
            continue
        m = radial_velocities(scan, cfg.radial)
        true = v[0] * np.cos(m.azimuth) + v[1] * np.sin(m.azimuth)
        near = np.abs(m.u - true) < 1.0
        u.append(m.u[near])
        ut.append(true[near])
        peak.append(m.peak[near])
        rng.append(m.range_m[near])
    u, ut, peak, rng = (np.concatenate(x) for x in (u, ut, peak, rng))
    print(f"  {u.size} measurements within 1 m/s of the truth; slope per band (%):")
    for name, x, edges in (
        ("peak", peak, (0.3, 0.5, 0.7, 0.9, 1.01)),
        ("range m", rng, (4, 15, 30, 60, 200)),
    ):
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            m = (x >= lo) & (x < hi) & (np.abs(ut) > 1.0)
            if m.sum() > 20:
                b, se = _slope(u[m], ut[m])
                print(f"    {name} {lo:g}–{hi:g}: {b:+.3f} ± {se:.3f} ({int(m.sum())})")
    a = np.stack([ut, ut * (peak - peak.mean()), ut * (rng - rng.mean()) / 100.0], 1)
    coef, *_ = np.linalg.lstsq(a, u - ut, rcond=None)
    print(
        f"    regression: a = {100 * coef[0]:+.3f} %, b = {100 * coef[1]:+.3f} % per unit "
        f"peak, c = {100 * coef[2]:+.3f} % per 100 m (p̄ {peak.mean():.2f}, r̄ {rng.mean():.0f} m)"
    )


def point_targets(cfg: DopplerConfig, seed: int = 0, reps: int = 200) -> None:
    """Shift error (bins) of single point returns against the sub-bin fraction."""
    rng = np.random.default_rng(seed)
    r = np.arange(3000)
    fracs = np.linspace(0.0, 0.9, 10)
    print("| width (bins) | " + " | ".join(f"{f:.1f}" for f in fracs) + " | mean |")
    print("|---:|" + "---:|" * (len(fracs) + 1))
    for width in (1.0, 2.0, 4.0):
        row = []
        for f in fracs:
            errs = []
            for _ in range(reps):
                c, s = rng.uniform(500, 2500), 10.0 + f
                a = 50 * np.exp(-0.5 * ((r - c) / width) ** 2) + rng.exponential(1.0, r.size)
                b = 50 * np.exp(-0.5 * ((r - c - s) / width) ** 2) + rng.exponential(1.0, r.size)
                x = torch.tensor(np.stack([a, b]), dtype=torch.float32)
                prof = denoise_profiles_tensor(x, cfg.radial.denoise)
                sh, _, _ = row_pair_shifts(prof, [0], [1], 40)
                errs.append(sh[0] - s)
            row.append(float(np.mean(errs)))
        cells = " | ".join(f"{e:+.4f}" for e in row)
        print(f"| {width:g} | {cells} | {np.mean(row):+.4f} |")


def main() -> None:
    args = route_arguments(
        __doc__.splitlines()[0],
        extra=lambda ap: (
            ap.add_argument("--residuals", action="store_true", help="per-measurement breakdown"),
            ap.add_argument("--point-targets", action="store_true", help="sub-bin shift errors"),
            ap.add_argument(
                "--no-bearing-correction",
                action="store_true",
                help="attribute each pair to its mean azimuth (radial.beam_width_deg = 0), "
                "as before the beam-bearing correction; default: corrected",
            ),
        ),
    )
    cfg = DopplerConfig()
    if args.no_bearing_correction:
        cfg = DopplerConfig(radial=replace(cfg.radial, beam_width_deg=0.0))
    for route in args.routes:
        items = simulated(route, args.duration, args.seed, args.cache)
        b, se, n = scale_bias(items, cfg)
        print(f"{route:8s} v_x scale bias {b:+.3f} % ± {se:.3f} ({n} scans, seed {args.seed})")
        if args.residuals:
            residuals(items, cfg)
    if args.point_targets:
        point_targets(cfg)


if __name__ == "__main__":
    main()
