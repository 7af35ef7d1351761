"""The simulator's scatterer range query: the World's tile index against scipy's cKDTree.

Usage::

    .venv/bin/python benchmarks/bench_world_index.py [--route campus] [--seconds 30]

Builds the route's world, then times ``World.query`` (tiles touching the disc, a
superset, in tile order) and ``cKDTree.query_ball_point`` (the exact disc, sorted)
around ego poses along the drive, with the radius a scan of the default sensor uses.
It reports medians and checks that both give the same scatterers within the radius.
The load average is printed because the machine may be shared.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from scipy.spatial import cKDTree

from fusionodom.sim import SensorConfig, build_route


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--route", default="campus", help="route name (default campus)")
    ap.add_argument("--seconds", type=float, default=30.0, help="drive length (default 30)")
    args = ap.parse_args()
    scene = build_route(args.route, duration_s=args.seconds, seed=3)
    world = scene.world
    radius = SensorConfig().max_range_m + 5.0
    centres = scene.ego.pose(np.linspace(0.0, args.seconds, 25))[:, :2]
    tree = cKDTree(world.scatterers.xy)
    t_tile, t_tree, same = [], [], True
    for c in centres:
        t0 = time.perf_counter()
        idx = world.query(c, radius)
        t1 = time.perf_counter()
        ref = np.asarray(tree.query_ball_point(c, radius, return_sorted=True), np.intp)
        t2 = time.perf_counter()
        t_tile.append(t1 - t0)
        t_tree.append(t2 - t1)
        d = np.hypot(*(world.scatterers.xy[idx] - c).T)
        same &= np.array_equal(np.sort(idx[d <= radius]), ref)
    a, b = np.median(t_tile) * 1e3, np.median(t_tree) * 1e3
    print(f"{args.route}: {len(world.scatterers)} static scatterers, radius {radius:.0f} m")
    print(f"tile index  World.query            median {a:7.2f} ms")
    print(f"cKDTree     query_ball_point       median {b:7.2f} ms   ({b / a:.1f}x the tile index)")
    print(f"same scatterers within the radius: {same}; load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
