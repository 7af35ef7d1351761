"""Render the simulator figures of ``docs/simulator.md`` into ``docs/img/``.

Usage::

    .venv/bin/python docs/scripts/render_routes.py [--out docs/img] [--seed 1]

Writes, at the full 400 × 3600 CTS350-X configuration:

* ``sim_<route>.png`` for wall, tunnel, campus: one Cartesian scan (forward up,
  ``fusionodom.radar.polar_to_cartesian``) beside a zoom into its polar rows where the
  Doppler zig-zag shows;
* ``sim_mixed.png``: one scan in each of the mixed route's campus, tunnel and wall
  sections;
* ``sim_tunnel_sequence.png``: the tunnel one second apart — the scene does not change
  as the car moves along it;
* ``sim_zigzag.png``: the chase car (co-moving: no zig-zag) against static foliage
  and a facade in the same scans (zig-zag of 2βu);
* ``sim_routes_map.png``: the routes from above (reflectors, ego path).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from fusionodom.radar import CartesianGeometry, polar_to_cartesian  # noqa: E402
from fusionodom.sim import SensorConfig, build_route, simulate  # noqa: E402

SENSOR = SensorConfig()
VMIN, VMAX = 15, 140  # uint8 counts shown from black to white


def scan_at(scene, t_s: float, seed: int):
    """The simulated scan that starts at ``t_s`` seconds into the route."""
    k = int(t_s * SENSOR.rotation_hz)
    return next(iter(simulate(scene, sensor=SENSOR, seed=seed, first_scan=k)))


def section_start(scene, kind: str) -> float:
    """Time (s) at which the ego vehicle enters the first section of ``kind``."""
    s0 = dict((k, a) for a, k in scene.sections)[kind]
    t = np.arange(0.0, scene.duration_s, 0.05)
    return float(t[np.argmax(scene.ego.profile.s_at(t) >= s0)])


def cartesian(ax, item, half_m: float = 80.0, title: str = "") -> None:
    """Draw a scan in Cartesian form, forward up, ``half_m`` metres either side."""
    scan = item.scan
    g = CartesianGeometry.fit_range(900, half_m)
    img = polar_to_cartesian(scan.power.astype(np.float32), scan, g)
    ax.imshow(img, cmap="gray", vmin=VMIN, vmax=VMAX, extent=(-half_m, half_m, -half_m, half_m))
    ax.set_xlabel("y (m, right)")
    ax.set_ylabel("x (m, forward)")
    v = item.truth.velocity[0]
    ax.set_title(
        f"{title}  t = {(scan.timestamp - 1_700_000_000_000_000) / 1e6:.2f} s, v = {v:.1f} m/s",
        fontsize=9,
    )


def polar_zoom(ax, item, az_deg: tuple[float, float], r_m: tuple[float, float], title: str) -> None:
    """Draw the polar rows of an azimuth interval (deg) and range interval (m)."""
    scan = item.scan
    az = np.degrees(np.angle(np.exp(1j * scan.azimuths)))
    rows = np.flatnonzero((az >= az_deg[0]) & (az <= az_deg[1]))
    rows = rows[np.argsort(az[rows])]
    lo, hi = (int(r / scan.bin_size_m) for r in r_m)
    ax.imshow(
        scan.power[rows, lo:hi],
        cmap="gray",
        vmin=VMIN,
        vmax=VMAX,
        aspect="auto",
        interpolation="nearest",
        extent=(r_m[0], r_m[1], az[rows[-1]], az[rows[0]]),
    )
    ax.set_xlabel("range (m)")
    ax.set_ylabel("azimuth (deg); rows alternate up / down chirp")
    ax.set_title(title, fontsize=9)


def route_figure(
    route: str, t_s: float, zoom, seed: int, out: Path, duration: float = 60.0
) -> None:
    """``sim_<route>.png``: a Cartesian scan and a polar zoom."""
    scene = build_route(route, duration_s=duration, seed=seed)
    item = scan_at(scene, t_s, seed)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.6), gridspec_kw={"width_ratios": [1.15, 1]})
    cartesian(axes[0], item, title=f"route {route}")
    polar_zoom(axes[1], item, *zoom)
    fig.tight_layout()
    fig.savefig(out / f"sim_{route}.png", dpi=90)
    plt.close(fig)


def mixed_figure(seed: int, out: Path) -> None:
    """``sim_mixed.png``: one scan in each section of the mixed route."""
    scene = build_route("mixed", duration_s=90.0, seed=seed)
    fig, axes = plt.subplots(1, 3, figsize=(16, 5.6))
    for ax, kind, dt in zip(axes, ("campus", "tunnel", "wall"), (10.0, 12.0, 6.0), strict=True):
        t = (section_start(scene, kind) if kind != "campus" else 0.0) + dt
        cartesian(ax, scan_at(scene, t, seed), title=f"mixed / {kind}")
    fig.tight_layout()
    fig.savefig(out / "sim_mixed.png", dpi=80)
    plt.close(fig)


def tunnel_sequence(seed: int, out: Path) -> None:
    """``sim_tunnel_sequence.png``: the tunnel one second apart."""
    scene = build_route("tunnel", duration_s=40.0, seed=seed)
    fig, axes = plt.subplots(1, 4, figsize=(16, 5.4))
    for ax, t in zip(axes, (20.0, 21.0, 22.0, 23.0), strict=True):
        item = scan_at(scene, t, seed)
        cartesian(ax, item, half_m=40.0, title="tunnel")
        x = float(item.truth.pose[0])
        ax.text(-38, -38, f"ego at x = {x:.1f} m", color="yellow", fontsize=9)
    fig.suptitle(
        "The tunnel one second apart (10–15 m driven between panels): "
        "nothing along the track to match",
        fontsize=11,
    )
    fig.tight_layout()
    fig.savefig(out / "sim_tunnel_sequence.png", dpi=80)
    plt.close(fig)


def zigzag_figure(seed: int, out: Path) -> None:
    """``sim_zigzag.png``: chase car (no zig-zag) against static foliage and a facade."""
    tunnel = build_route("tunnel", duration_s=40.0, seed=seed)
    wall = build_route("wall", duration_s=30.0, seed=seed)
    it_t = scan_at(tunnel, 20.0, seed)
    it_w = scan_at(wall, 13.0, seed)
    fig, axes = plt.subplots(1, 3, figsize=(16, 5.2))
    polar_zoom(
        axes[0],
        it_t,
        (172.0, 180.0),
        (8.0, 16.0),
        "tunnel: chase car behind (same speed: no zig-zag)",
    )
    polar_zoom(
        axes[1],
        it_t,
        (128.0, 136.0),
        (5.0, 13.0),
        f"tunnel: hedge behind-right (static: ±βu, v = {it_t.truth.velocity[0]:.1f} m/s)",
    )
    polar_zoom(
        axes[2],
        it_w,
        (-8.0, 8.0),
        (15.0, 40.0),
        "wall route: facade ahead at 10 mph (2βu ≈ 0.44 m ≈ 10 bins)",
    )
    fig.tight_layout()
    fig.savefig(out / "sim_zigzag.png", dpi=85)
    plt.close(fig)


def routes_map(seed: int, out: Path) -> None:
    """``sim_routes_map.png``: every route from above."""
    fig, axes = plt.subplots(1, 4, figsize=(18, 5.0))
    for ax, route, dur in zip(
        axes, ("wall", "tunnel", "campus", "mixed"), (60.0, 60.0, 60.0, 90.0), strict=True
    ):
        scene = build_route(route, duration_s=dur, seed=seed)
        sc = scene.world.scatterers
        step = max(1, len(sc) // 60000)
        ax.scatter(sc.xy[::step, 1], sc.xy[::step, 0], s=0.2, c="0.4", rasterized=True)
        lv = scene.world.leaves
        if lv is not None and len(lv):
            mid = lv.triangles.mean(axis=1)
            ax.scatter(mid[:, 1], mid[:, 0], s=1.0, c="tab:green", rasterized=True)
        t = np.arange(0.0, dur, 0.25)
        p = scene.ego.pose(t)
        ax.plot(p[:, 1], p[:, 0], c="tab:red", lw=1.2)
        ax.set_aspect("equal")
        dist = np.sum(np.hypot(*np.diff(p[:, :2], axis=0).T))
        ax.set_title(f"{route} ({dur:.0f} s, {dist:.0f} m)", fontsize=10)
        ax.set_xlabel("world y (m)")
        ax.set_ylabel("world x (m)")
    fig.tight_layout()
    fig.savefig(out / "sim_routes_map.png", dpi=80)
    plt.close(fig)


def main() -> None:
    """Write every figure."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "img"))
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    route_figure(
        "wall",
        13.0,
        ((-10.0, 10.0), (15.0, 40.0), "facade ahead: up/down rows at r ± βu"),
        args.seed,
        out,
    )
    route_figure(
        "tunnel",
        20.0,
        ((120.0, 150.0), (4.0, 14.0), "hedge behind-right: zig-zag in foliage"),
        args.seed,
        out,
    )
    route_figure(
        "campus",
        14.0,
        ((-20.0, 20.0), (10.0, 60.0), "ahead: walls, poles, cars zig-zag"),
        args.seed,
        out,
    )
    mixed_figure(args.seed, out)
    tunnel_sequence(args.seed, out)
    zigzag_figure(args.seed, out)
    routes_map(args.seed, out)
    print(f"wrote figures to {out}")


if __name__ == "__main__":
    main()
