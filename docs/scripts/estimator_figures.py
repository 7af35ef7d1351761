"""Figures for docs/estimators.md: correlation volumes and a Doppler velocity fit.

A feature-rich and a tunnel-like scene for the correlative matcher, a synthetic scan
with moving distractors and the real Boreas scan for the Doppler fit.

    .venv/bin/python docs/scripts/estimator_figures.py [--out docs/figures]

Scans are rendered with the tests' synthetic renderer (tests/synthetic_radar.py) from
known sensor poses, so the true motion is drawn on each panel.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))

from synthetic_radar import Scene, render_scan, rich_scene, tunnel_scene  # noqa: E402

from fusionodom.estimators.correlative import CorrelativeEstimator, scan_image  # noqa: E402
from fusionodom.estimators.doppler import (  # noqa: E402
    DopplerConfig,
    radial_velocities,  # noqa: E402
    scan_velocity,
)
from fusionodom.io import RadarLog  # noqa: E402

T0 = 1_600_000_000_000_000


def correlative_figure(out: Path) -> Path:
    """Scan, ``C_xy`` and ``C_x`` for a feature-rich and a tunnel scene; returns the PNG path."""
    move = np.array([2.0, 0.3, np.deg2rad(1.0)])
    est = CorrelativeEstimator(cart_resolution_m=0.25)
    fig, axes = plt.subplots(2, 3, figsize=(13, 8.2))
    for row, (title, scene) in enumerate(
        (("feature-rich", rich_scene(5)), ("tunnel", tunnel_scene()))
    ):
        a = render_scan(scene, (0, 0, 0), t0=T0, seed=1)
        b = render_scan(scene, move, t0=T0 + 250_000, seed=2)
        e = est.estimate(a, b)
        img = scan_image(b, est.config)[0]
        ext = est.config.geometry.half_extent_m
        ax = axes[row, 0]
        ax.imshow(img, cmap="gray", extent=(-ext, ext, -ext, ext), vmax=np.percentile(img, 99.7))
        ax.set_title(f"{title}: current scan (forward up)")
        ax.set_xlabel("y (m, right)")
        ax.set_ylabel("x (m, forward)")
        g = e.grids["txy"]
        ax = axes[row, 1]
        im = ax.imshow(
            g.scores,
            origin="lower",
            cmap="viridis",
            extent=(g.support_y[0], g.support_y[-1], g.support_x[0], g.support_x[-1]),
            vmin=min(0.0, g.scores.min()),
            vmax=1.0,
        )
        ax.plot(move[1], move[0], "r+", ms=14, mew=2, label="truth")
        ax.plot(e.mean[1], e.mean[0], "wx", ms=10, mew=2, label="estimate")
        ax.set_title(f"C_xy, peak {e.info['peak']:.2f}")
        ax.set_xlabel("t_y (m)")
        ax.set_ylabel("t_x (m)")
        ax.legend(loc="lower left", fontsize=8)
        fig.colorbar(im, ax=ax, fraction=0.046)
        ax = axes[row, 2]
        cx = g.scores.max(axis=1)
        p = np.exp((cx - cx.max()) / est.config.matcher.temperature)
        ax.plot(g.support_x, cx, label="C_x = max over t_y of C_xy")
        ax.plot(g.support_x, p / p.max(), label="softmax(C_x / τ), scaled")
        ax.axvline(move[0], color="r", ls="--", lw=1, label="true t_x")
        ax.set_ylim(-0.1, 1.05)
        ax.set_xlabel("t_x (m)")
        ax.set_title(f"t_x = {e.mean[0]:.2f} m, σ_x = {e.std[0]:.2f} m")
        ax.legend(fontsize=8, loc="lower left")
    fig.suptitle("Fourier correlative matching: true motion (2.0 m, 0.3 m, 1.0°)")
    fig.tight_layout()
    path = out / "correlative_volumes.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def car(centre, velocity, seed, n=40):
    """A car-sized cluster of ``n`` reflectors moving with ``velocity`` (m/s, world)."""
    rng = np.random.default_rng(seed)
    pts = np.asarray(centre, float) + rng.uniform([-2.25, -0.9], [2.25, 0.9], (n, 2))
    return Scene(pts, np.full(n, 1.0), np.tile(np.asarray(velocity, float), (n, 1)))


def doppler_figure(out: Path) -> Path:
    """Radial velocities and the robust fit, synthetic and real; returns the PNG path."""
    cfg = DopplerConfig()
    v = np.array([12.0, 0.8])
    sc = (
        rich_scene(20, radius=42.0, n_points=300)
        + car((-12.0, 0.0), v, 1)
        + car((20.0, -3.5), (-12.0, 0.0), 2)
        + car((-15.0, -3.5), (-12.0, 0.0), 3)
    )
    kw = dict(bins=1000, bin_size=0.0438, distort=True)
    s = render_scan(sc, (0, 0, 0), body_velocity=v, chirp="even_up", seed=4, **kw)
    real = RadarLog(ROOT / "tests" / "data" / "boreas_log")[0]
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.6))
    for ax, scan, title, truth in (
        (axes[0], s, "synthetic: 12 m/s with a chase car and oncoming traffic", v),
        (axes[1], real, "real Boreas scan (stationary)", np.zeros(2)),
    ):
        m = radial_velocities(scan, cfg.radial)
        fit = scan_velocity(scan, cfg)
        inl = fit.weights > 0.5
        az = np.rad2deg(m.azimuth)
        ax.scatter(
            az[~inl], m.u[~inl], s=8, c="tab:red", label="down-weighted (moving / bad peaks)"
        )
        ax.scatter(az[inl], m.u[inl], s=6, c="tab:blue", label="Cauchy weight > 0.5")
        a = np.linspace(0, 2 * np.pi, 361)
        ax.plot(
            np.rad2deg(a),
            fit.v[0] * np.cos(a) + fit.v[1] * np.sin(a),
            "k",
            lw=1.5,
            label=f"fit v = ({fit.v[0]:.2f}, {fit.v[1]:.2f}) m/s",
        )
        ax.plot(
            np.rad2deg(a),
            truth[0] * np.cos(a) + truth[1] * np.sin(a),
            "g--",
            lw=1,
            label=f"truth ({truth[0]:.1f}, {truth[1]:.1f}) m/s",
        )
        sd = np.sqrt(np.diag(fit.cov))
        ax.set_title(
            f"{title}\nσ = ({sd[0]:.3f}, {sd[1]:.3f}) m/s, {fit.inliers}/{m.count} RANSAC inliers"
        )
        ax.set_xlabel("azimuth α (deg, clockwise from forward)")
        ax.set_ylabel("radial velocity u (m/s)")
        ax.set_xlim(0, 360)
        lim = max(3.0, 1.3 * np.hypot(*truth))
        ax.set_ylim(-lim, lim)
        ax.legend(fontsize=8, loc="lower left")
    fig.suptitle("Doppler: u(α) = v_x cos α + v_y sin α, RANSAC then Cauchy-weighted least squares")
    fig.tight_layout()
    path = out / "doppler_fit.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def main() -> None:
    """Write both figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "figures")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for p in (correlative_figure(args.out), doppler_figure(args.out)):
        print(p)


if __name__ == "__main__":
    main()
