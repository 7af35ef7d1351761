"""Doppler v_x scale bias per simulated route: slope of fitted v_x against the true v_x.

The scale bias is ``Σ v̂ v / Σ v² − 1`` over the scans with a valid fit (forward speed
above 1 m/s), in per cent, with its standard error.

``--residuals`` also breaks the bias down per radial measurement (every accepted
up/down pair, within 1 m/s of the truth ``u = v_x cos α + v_y sin α``): the same slope
per correlation-peak band and per range band (energy-weighted range of the pair), and
the least-squares regression ``u − u_true = u_true · (a + b·(peak − p̄) + c·(r − r̄)/100 m)``.
``--residuals`` then splits each scan's v_x error exactly into the contributions of its
measurements: with the fit's final weights W and design A (rows ``(cos α, sin α)``),
``v̂ − v̄ = (AᵀWA)⁻¹AᵀW (u − ū)``, ``ū`` the true radial velocity at each measurement's
own time and bearing (the body velocity of its rows, from the row poses) and ``v̄`` the
same fit of ``ū`` (what a perfect measurement set would give: the truth at the fit's
effective time). It prints the reference term ``v̄ − v_true`` (the truth is taken at
mid-sweep, the fit's v_x at its own effective time) and the sum of the contributions,
in % of v_x averaged over scans, per motion phase (steady straight, turning, speed
changing), bearing sector, correlation-peak band and "2r ghost lag" (whether the pair's
correlation has a local maximum near twice its shift, a double bounce's signature).

``--seeds`` pools several seeds: one line per seed, then the pooled slope over all their
scans and the χ² of the per-seed biases about their weighted mean (is the scatter
between seeds what the standard errors promise?). ``--no-ghost-2r`` simulates without
the ego double-bounce ghosts (``SensorConfig(ghost_2r_max_range_m=0.01)``), for the
comparison in ``docs/estimators.md``.
``--synthetic-turn`` measures steady turns on synthetic scenes (no simulator: known
points and segments), against the same scenes driven straight.
``--turn-poses`` (wall only) separates the U-turns' rotation from their viewpoint: each
U-turn scan (|yaw rate| > 0.45 rad/s) is rendered as driven and again with the ego
driving *straight* through the same mid-sweep pose at the same speed (same scene, same
noise seed; no 2r ghosts with ``--no-ghost-2r``), and the same for every fourth steady
straight scan with the ego put on an 8 m arc (the U-turns' curvature); it prints the
mean v_x errors and their paired difference (what the rotation alone does), and the
v_x error's share and the mean ``u − u_true`` of the accepted pairs per 15° azimuth bin.
``--point-targets`` measures the shift error of single point returns (Gaussian, 1–4 bins
wide, on exponential noise) against the sub-bin fraction of the true shift.

    python benchmarks/doppler_scale_bias.py --routes tunnel campus mixed wall --duration 20
    python benchmarks/doppler_scale_bias.py --routes tunnel --residuals --point-targets
    python benchmarks/doppler_scale_bias.py --routes wall --duration 60 --seeds 21 22 23 24
    python benchmarks/doppler_scale_bias.py --routes wall --seed 21 --synthetic-turn
    python benchmarks/doppler_scale_bias.py --routes wall --duration 60 --seeds 21 22 23 \
        --no-ghost-2r --turn-poses
"""

from __future__ import annotations

import pickle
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
from fusionodom.estimators.doppler.fit import fit_body_velocity  # noqa: E402
from fusionodom.radar.zigzag import denoise_profiles_tensor, row_pair_shifts  # noqa: E402
from fusionodom.sim import build_route, simulate, simulate_route  # noqa: E402
from fusionodom.sim.motion import RoadPath, SpeedProfile, VehicleMotion  # noqa: E402
from fusionodom.sim.sensor import SensorConfig  # noqa: E402


def simulated_variant(route: str, duration: float, seed: int, cache: Path | None, ghost_2r: bool):
    """The route's ``(scan, truth)`` items, without the 2r ghosts when ``ghost_2r`` is off."""
    if ghost_2r:
        return simulated(route, duration, seed, cache)
    f = None if cache is None else cache / f"sim_{route}_{duration:g}_{seed}_noghost2r.pkl"
    if f is not None and f.exists():
        return pickle.loads(f.read_bytes())
    sensor = SensorConfig(ghost_2r_max_range_m=0.01)
    items = [
        (it.scan, it.truth)
        for it in simulate_route(route, duration_s=duration, seed=seed, sensor=sensor)
    ]
    if f is not None:
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_bytes(pickle.dumps(items))
    return items


def scale_bias(items: list, cfg: DopplerConfig) -> tuple[float, float, int]:
    """``(bias %, its standard error %, scans used)``."""
    est, true = scan_pairs(items, cfg)
    return _slope(est, true) + (len(true),)


def scan_pairs(items: list, cfg: DopplerConfig) -> tuple[np.ndarray, np.ndarray]:
    """``(fitted v_x, true v_x)`` of the scans with a valid fit and v_x > 1 m/s."""
    est, true = [], []
    for scan, truth in items:
        v = truth.velocity
        fit = scan_velocity(scan, cfg)
        if fit.valid and v[0] > 1.0:
            est.append(fit.v[0])
            true.append(v[0])
    return np.asarray(est), np.asarray(true)


def _slope(e: np.ndarray, t: np.ndarray) -> tuple[float, float]:
    """``(100 (k − 1), 100 se(k))`` of the least-squares ``e ≈ k t`` through the origin."""
    k = float(np.sum(e * t) / np.sum(t * t))
    r = e - k * t
    se = float(np.sqrt(np.sum(r * r) / max(len(t) - 1, 1) / np.sum(t * t)))
    return 100.0 * (k - 1.0), 100.0 * se


def _block_se(e: np.ndarray, t: np.ndarray, block: int = 10) -> float:
    """Standard error (%) of the slope from a jackknife over blocks of consecutive scans.

    Neighbouring scans see the same scatterers (their errors are correlated, lag-1
    autocorrelation ≈ 0.2 on the wall), which the scan-by-scan standard error ignores.
    """
    n = t.size // block
    if n < 3:
        return float("nan")
    et = np.add.reduceat((e * t)[: n * block], np.arange(0, n * block, block))
    tt = np.add.reduceat((t * t)[: n * block], np.arange(0, n * block, block))
    k = (et.sum() - et) / (tt.sum() - tt)  # slope with block i left out
    return float(100.0 * np.sqrt((n - 1) / n * np.sum((k - k.mean()) ** 2)))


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


def row_body_velocity(scan, truth) -> np.ndarray:
    """``(A, 2)`` true body-frame ``(v_x, v_y)`` at each row's time, from the row poses."""
    p = truth.row_poses
    t = scan.timestamps.astype(np.float64) * 1e-6
    dp = np.gradient(p[:, :2], t, axis=0)
    c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
    return np.stack([c * dp[:, 0] + s * dp[:, 1], -s * dp[:, 0] + c * dp[:, 1]], axis=1)


def _phase(truth, prev, nxt, heading0: float) -> str:
    """Turning (|yaw rate| > 0.05 rad/s), speed changing (> 0.1 m/s²) or steady straight.

    Steady straights are "outbound" within 90° of the log's first heading, else "return"
    (on the wall: towards the facade and away from it).
    """
    if abs(truth.velocity[2]) > 0.05:
        return "turning"
    ends = [x for x in (prev, nxt) if x is not None]
    dt = (ends[-1].velocity_time_us - ends[0].velocity_time_us) * 1e-6 if len(ends) == 2 else 0
    if dt > 0 and abs(ends[-1].velocity[0] - ends[0].velocity[0]) / dt > 0.1:
        return "speed changing"
    back = abs(np.angle(np.exp(1j * (truth.pose[2] - heading0)))) > 0.5 * np.pi
    return "steady straight, " + ("return" if back else "outbound")


def _ghost_lag(scan, cfg: DopplerConfig, m) -> np.ndarray:
    """Whether each measurement's pair correlates at twice its shift (a 2r ghost's lobe).

    The pair's profiles are correlated at the lags ``2s − 2 … 2s + 2`` (bins); a local
    maximum there above 0.3 of the pair's peak counts as a ghost lobe.
    """
    # The pairs of m are found again from their times (each pair's mean row time).
    from fusionodom.estimators.doppler.radial import _window, neighbour_pairs

    up, down = neighbour_pairs(scan)
    t = 0.5 * (scan.timestamps[up].astype(np.float64) + scan.timestamps[down])
    idx = np.searchsorted(t, m.time_us)
    idx = np.clip(idx, 0, t.size - 1)
    lo, hi = _window(scan, cfg.radial)
    prof = (
        denoise_profiles_tensor(
            torch.from_numpy(np.ascontiguousarray(scan.power[:, lo:hi])).float(), cfg.radial.denoise
        )
        .double()
        .numpy()
    )
    gain = 2.0 * scan.doppler_beta_s + (scan.timestamps[down] - scan.timestamps[up]) * 1e-6
    out = np.zeros(m.count, bool)
    for q, i in enumerate(idx):
        a, b = prof[up[i]], prof[down[i]]
        s0 = -m.u[q] * gain[i] / scan.bin_size_m  # down relative to up (bins)
        norm = np.sqrt(np.sum(a * a) * np.sum(b * b)) + 1e-12
        lags = np.arange(int(np.round(2 * s0)) - 3, int(np.round(2 * s0)) + 4)
        # Σ_r a(r) b(r + k): b is the down row, k its lag behind the up row.
        c = np.array(
            [
                np.dot(a[max(0, -k) : a.size - max(0, k)], b[max(0, k) : b.size - max(0, -k)])
                for k in lags
            ]
        )
        c /= norm
        mid = c[1:-1]
        locmax = (mid >= c[:-2]) & (mid >= c[2:]) & (np.abs(lags[1:-1] - s0) > 2)
        out[q] = bool(np.any(locmax & (mid > 0.3 * m.peak[q])))
    return out


def contributions(items: list, cfg: DopplerConfig, ghost_lags: bool = False) -> list[dict]:
    """Per scan: its v_x error split into measurement groups (module docstring), % of v_x.

    One dict per scan with ``"reference"``, ``"total"`` and ``(grouping, group)`` keys.
    """
    out = []
    for k, (scan, truth) in enumerate(items):
        v = truth.velocity
        if v[0] <= 1.0 or not scan.has_doppler:
            continue
        m = radial_velocities(scan, cfg.radial)
        fit = fit_body_velocity(m.azimuth, m.u, m.time_us, cfg.fit)
        if not fit.valid:
            continue
        vb = row_body_velocity(scan, truth)
        ts = scan.timestamps.astype(np.float64)
        vx = np.interp(m.time_us, ts, vb[:, 0])
        vy = np.interp(m.time_us, ts, vb[:, 1])
        a = np.stack([np.cos(m.azimuth), np.sin(m.azimuth)], axis=1)
        aw = a * fit.weights[:, None]
        h = np.linalg.solve(aw.T @ a, aw.T)[0]  # d v̂_x / d u_i
        ut = vx * a[:, 0] + vy * a[:, 1]
        c = 100.0 * h * (m.u - ut) / v[0]
        row = {
            "deg": np.degrees(np.mod(m.azimuth, 2 * np.pi)),
            "h_du": h * (m.u - ut),  # each measurement's share of v̂_x − v̄_x (m/s)
            "du": m.u - ut,
            "w": fit.weights,
            "peak_m": m.peak,
            "range_m": m.range_m,
            "yaw_rate": float(v[2]),
            "reference": 100.0 * (float(h @ ut) - v[0]) / v[0],
            "total": float(c.sum()),
            "fit": float(fit.v[0]),
            "true": float(v[0]),
        }
        prev = items[k - 1][1] if k > 0 else None
        nxt = items[k + 1][1] if k + 1 < len(items) else None
        deg = row["deg"]
        groups = {
            "phase": np.full(m.count, _phase(truth, prev, nxt, items[0][1].pose[2])),
            "sector": np.select(
                [(deg < 30) | (deg >= 330), (deg >= 150) & (deg < 210), deg < 180],
                ["forward ±30°", "backward ±30°", "right 30–150°"],
                "left 210–330°",
            ),
            "peak": np.array(["< 0.5", "0.5–0.7", "0.7–0.9", "≥ 0.9"])[
                np.digitize(m.peak, [0.5, 0.7, 0.9])
            ],
        }
        if ghost_lags:
            groups["lobe at 2s"] = np.where(_ghost_lag(scan, cfg, m), "yes", "no")
        for name, lab in groups.items():
            for g in np.unique(lab):
                row[(name, str(g))] = float(c[lab == g].sum())
        out.append(row)
    return out


def print_contributions(rows: list[dict]) -> None:
    """Print :func:`contributions` (means over scans, % of v_x, ± standard errors)."""

    # Weighted by v_x², as the slope is: Σ v² (v̂/v − 1) / Σ v² is the scale bias.
    w = np.array([r["true"] ** 2 for r in rows])
    w /= w.sum()

    def ms(key) -> str:
        x = np.array([r.get(key, 0.0) for r in rows])  # 0: the scan had no such measurement
        mean = float(w @ x)
        se = np.sqrt(np.sum(w * w * (x - mean) ** 2) * x.size / max(x.size - 1, 1))
        return f"{mean:+.3f} ± {se:.3f}"

    print(f"  v_x error split over {len(rows)} scans (% of v_x, v_x²-weighted mean ± s.e.):")
    print(
        "    reference (fit of the true u at each pair's time − truth at mid-sweep): "
        + ms("reference")
    )
    print(f"    measurements (fit − fit of the true u): {ms('total')}")
    keys = sorted({k for r in rows for k in r if isinstance(k, tuple)})
    for name in dict.fromkeys(k[0] for k in keys):
        cells = "; ".join(f"{g} {ms((n, g))}" for n, g in keys if n == name)
        print(f"    by {name}: {cells}")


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


def synthetic_turn(cfg: DopplerConfig, scenes: int = 30, speed: float = 4.0) -> None:
    """v_x error of steady turns on synthetic scenes, paired with the same scenes straight.

    ``tests/synthetic_radar.py``'s rich scenes (points and segments, log-power rows,
    motion-distorted sweeps), ``speed`` m/s, yaw rates 0 and ±0.5 rad/s (the wall's
    U-turns: +0.5, clockwise).
    """
    sys.path.insert(0, str(ROOT / "tests"))
    from synthetic_radar import render_scan, rich_scene

    base = None
    for w in (0.0, 0.5, -0.5):
        err = []
        for seed in range(scenes):
            scan = render_scan(
                rich_scene(seed=seed), (0, 0, 0), body_velocity=(speed, 0.0), yaw_rate=w,
                chirp="even_up", distort=True, seed=seed, counts_per_db=2.0,
                sigma_az_deg=0.77, bins=350, bin_size=0.1,
            )  # fmt: skip
            err.append(scan_velocity(scan, cfg).v[0] - speed)
        err = 1e3 * np.asarray(err)
        base = err if base is None else base
        d = err - base
        print(
            f"  synthetic turn, yaw rate {w:+.1f} rad/s: v_x error {err.mean():+.2f} ± "
            f"{err.std(ddof=1) / np.sqrt(scenes):.2f} mm/s; minus the same scenes at yaw 0: "
            f"{d.mean():+.2f} ± {d.std(ddof=1) / np.sqrt(scenes):.2f} mm/s ({scenes} scenes)"
        )


def _scan_at(scene, sensor: SensorConfig, seed: int, k: int):
    """Scan ``k`` of ``scene`` and its truth, rendered alone (``simulate``'s ``first_scan``)."""
    item = next(simulate(scene, sensor=sensor, seed=seed, first_scan=k))
    return item.scan, item.truth


def _through_pose(scene, t: float, speed: float, curvature: float):
    """``scene`` with the ego on a constant-curvature path through its pose at ``t``."""
    path = RoadPath.from_curvature(
        [0.0], [curvature], s0=-80.0, s1=80.0, start_pose=scene.ego.pose(t)
    )
    profile = SpeedProfile.constant(speed, s_at_zero=-speed * t)  # s = 0 at time t
    return replace(scene, ego=VehicleMotion(path=path, profile=profile))


def turn_poses(seeds: list[int], duration: float, ghost_2r: bool, cfg: DopplerConfig) -> None:
    """Rotation against viewpoint in the wall's U-turns (module docstring)."""
    sensor = SensorConfig() if ghost_2r else SensorConfig(ghost_2r_max_range_m=0.01)
    hz = sensor.rotation_hz
    for label, pick, curvature, stride in (
        ("U-turn scans; altered: driven straight", lambda w: np.abs(w) > 0.45, 0.0, 1),
        ("straight scans; altered: on an 8 m arc", lambda w: np.abs(w) < 1e-6, 0.125, 4),
    ):
        asis, alt = [], []
        for seed in seeds:
            scene = build_route("wall", duration_s=duration, seed=seed)
            n = int(round(duration * hz))
            t_mid = (np.arange(n) + 0.5) / hz
            bv = scene.ego.body_velocity(t_mid)
            ks = np.flatnonzero(pick(bv[:, 2]) & (bv[:, 0] > 1.0))[::stride]
            for k in ks:
                other = _through_pose(scene, float(t_mid[k]), float(bv[k, 0]), curvature)
                asis.append(_scan_at(scene, sensor, seed, int(k)))
                alt.append(_scan_at(other, sensor, seed, int(k)))

        def errors(items):
            out = []
            for scan, truth in items:
                fit = scan_velocity(scan, cfg)
                out.append(1e3 * (fit.v[0] - truth.velocity[0]) if fit.valid else np.nan)
            return np.array(out)

        a, b = errors(asis), errors(alt)
        d = a - b

        def ms(x):
            x = x[np.isfinite(x)]
            return f"{x.mean():+.2f} ± {x.std(ddof=1) / np.sqrt(x.size):.2f}"

        print(
            f"wall {label} (seeds {' '.join(map(str, seeds))}, {a.size} scans): v_x error as "
            f"driven {ms(a)} mm/s, altered {ms(b)}, as driven − altered {ms(d)}"
        )
        for name, items in (("as driven", asis), ("altered", alt)):
            rows = contributions(items, cfg)
            print(
                f"  {name}: per 15° azimuth bin, share of the v_x error (mm/s) | mean "
                "u − u_true of the pairs with Cauchy weight > 0.5 (mm/s) | accepted pairs/scan"
            )
            for lo in range(0, 360, 15):
                sh, du, cnt = [], [], []
                for r in rows:
                    m = (r["deg"] >= lo) & (r["deg"] < lo + 15)
                    sh.append(1e3 * float(np.sum(r["h_du"][m])))
                    du.append(r["du"][m & (r["w"] > 0.5)])
                    cnt.append(int(np.sum(m & (r["w"] > 0))))
                sh, du = np.array(sh), 1e3 * np.concatenate(du)
                print(
                    f"    {lo:3d}–{lo + 15:3d}°: {sh.mean():+6.2f} ± "
                    f"{sh.std(ddof=1) / np.sqrt(sh.size):.2f} | {du.mean():+7.1f} ± "
                    f"{du.std(ddof=1) / np.sqrt(max(du.size, 2)):.1f} | {np.mean(cnt):5.1f}"
                )


def main() -> None:
    args = route_arguments(
        __doc__.splitlines()[0],
        extra=lambda ap: (
            ap.add_argument("--residuals", action="store_true", help="per-measurement breakdown"),
            ap.add_argument(
                "--ghost-lags",
                action="store_true",
                help="with --residuals: also group by a correlation lobe at twice the shift "
                "(slow: one Python loop per measurement)",
            ),
            ap.add_argument("--point-targets", action="store_true", help="sub-bin shift errors"),
            ap.add_argument(
                "--synthetic-turn", action="store_true", help="steady turns on synthetic scenes"
            ),
            ap.add_argument(
                "--no-bearing-correction",
                action="store_true",
                help="attribute each pair to its mean azimuth (radial.beam_width_deg = 0), "
                "as before the beam-bearing correction; default: corrected",
            ),
            ap.add_argument(
                "--seeds",
                type=int,
                nargs="+",
                default=None,
                help="several seeds, pooled (overrides --seed)",
            ),  # fmt: skip
            ap.add_argument(
                "--turn-poses",
                action="store_true",
                help="wall: U-turn scans driven straight and straight scans put on an arc, "
                "paired with the scans as driven (uses --seeds/--seed, --duration)",
            ),
            ap.add_argument(
                "--no-ghost-2r",
                action="store_true",
                help="simulate without the ego double-bounce ghosts (ghost_2r_max_range_m=0.01)",
            ),
            ap.add_argument(
                "--moving-guard",
                type=float,
                default=None,
                metavar="DEG",
                help="fit.moving_guard_deg: set aside the pairs within DEG of a moving "
                "object's run of outliers (default: the estimator's, FitSettings.moving_guard_deg)",
            ),
            ap.add_argument(
                "--ghost-guard",
                type=int,
                default=None,
                metavar="BINS",
                help="radial.ghost_2r_guard_bins: clear BINS either side of twice the range "
                "of each strong return before the correlation (default: the estimator's; 0 off)",
            ),
        ),
    )
    cfg = DopplerConfig()
    if args.no_bearing_correction:
        cfg = replace(cfg, radial=replace(cfg.radial, beam_width_deg=0.0))
    if args.ghost_guard is not None:
        cfg = replace(cfg, radial=replace(cfg.radial, ghost_2r_guard_bins=args.ghost_guard))
    if args.moving_guard is not None:
        cfg = replace(cfg, fit=replace(cfg.fit, moving_guard_deg=args.moving_guard))
    seeds = args.seeds if args.seeds else [args.seed]
    tag = " (no 2r ghosts)" if args.no_ghost_2r else ""
    if args.turn_poses:
        turn_poses(seeds, args.duration, not args.no_ghost_2r, cfg)
        return
    for route in args.routes:
        per_seed, est, true, con = [], [], [], []
        for seed in seeds:
            items = simulated_variant(route, args.duration, seed, args.cache, not args.no_ghost_2r)
            if args.residuals:  # one pass: the split's rows carry the fit and the truth
                rows = contributions(items, cfg, args.ghost_lags)
                con += rows
                e = np.array([r["fit"] for r in rows])
                t = np.array([r["true"] for r in rows])
            else:
                e, t = scan_pairs(items, cfg)
            b, se = _slope(e, t)
            per_seed.append((b, _block_se(e, t)))
            est.append(e)
            true.append(t)
            n = t.size
            print(
                f"{route:8s} v_x scale bias {b:+.3f} % ± {se:.3f} ({n} scans, seed {seed}; "
                f"± {per_seed[-1][1]:.3f} from 10-scan blocks){tag}"
            )
            if args.residuals:
                if len(seeds) == 1:
                    residuals(items, cfg)
                else:
                    print_contributions(rows)
        if len(seeds) > 1:
            b, se = _slope(np.concatenate(est), np.concatenate(true))
            bse = float(
                np.sqrt(
                    np.sum(
                        [
                            _block_se(e, t) ** 2 * np.sum(t * t) ** 2
                            for e, t in zip(est, true, strict=True)
                        ]
                    )
                )
                / np.sum([np.sum(t * t) for t in true])
            )
            bs, ses = np.array(per_seed).T
            w = 1.0 / ses**2
            mean = float(np.sum(w * bs) / np.sum(w))
            chi2 = float(np.sum(w * (bs - mean) ** 2))
            print(
                f"{route:8s} pooled over seeds {' '.join(map(str, seeds))}: {b:+.3f} % ± {se:.3f} "
                f"(± {bse:.3f} from blocks; {sum(t.size for t in true)} scans); per-seed "
                f"spread: χ² {chi2:.1f} on {len(seeds) - 1} degrees of freedom (block s.e.), "
                f"seed biases s.d. {bs.std(ddof=1):.3f} against a median block s.e. "
                f"{np.median(ses):.3f}{tag}"
            )
        if con:
            if len(seeds) > 1:
                print(f"{route:8s} seeds {' '.join(map(str, seeds))} together:")
            print_contributions(con)
    if args.point_targets:
        point_targets(cfg)
    if args.synthetic_turn:
        synthetic_turn(cfg)


if __name__ == "__main__":
    main()
