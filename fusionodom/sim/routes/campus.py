"""Route and section ``campus``: a feature-rich science park on a street grid.

The drive is a random walk on a grid of streets :data:`PITCH_M` apart, turning at
junctions with radius :data:`TURN_RADIUS_M`. Around the driven streets stand blocks
of buildings (some glass: multipath mirrors), trees and small car parks; the streets
have kerbs, lamp posts, parked cars in bays, fences and signs. Each block and each
street draws its objects from its own generator, seeded by its grid position, so a
street revisited shows the same objects.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from fusionodom.sim.builder import WorldBuilder
from fusionodom.sim.motion import RoadPath
from fusionodom.sim.routes.assemble import assemble
from fusionodom.sim.routes.options import RouteOptions
from fusionodom.sim.routes.plan import ROUTE_SALT, Plan, TrafficSpec, tangent_length
from fusionodom.sim.scenery import (
    BUILDING_WALL,
    CAR_LENGTH_M,
    GLASS_FRONT,
    add_building,
    add_car,
    add_fence,
    add_kerb,
    add_pole,
    add_sign,
    add_tree,
)
from fusionodom.sim.world import Scene

__all__ = ["PITCH_M", "TURN_RADIUS_M", "build_campus", "campus_section"]

PITCH_M = 75.0  # distance between neighbouring junctions (m)
TURN_RADIUS_M = 12.0  # radius of the turns at junctions (m)

# Generator salts of the scenery (see fusionodom.sim.routes.plan for the route's own).
_BLOCK_SALT = 17  # one generator per block: (seed, salt, i, j)
_STREET_SALT = 23  # one per street edge: (seed, salt, i, j, horizontal)
_GRID_OFFSET = 10  # grid indices start at −1; numpy seeds must be non-negative

# Lateral positions of the street furniture, from the street's centre line (m).
_KERB_OFFSET_M = 6.5
_LAMP_OFFSET_M = 7.5
_BAY_OFFSET_M = 9.5  # parked cars' centres
_FENCE_OFFSET_M = 12.0
_SIGN_OFFSET_M = 8.0  # on the right-hand side, near the street's end
_JUNCTION_CLEAR_M = 16.0  # nothing along a street this close to a junction


PITCH_M = 75.0
TURN_RADIUS_M = 12.0


def _campus_walk(
    rng: np.random.Generator, length_m: float, box: int, *, monotone_east: bool
) -> list[int]:
    """Directions (0 E, 1 S, 2 W, 3 N in +ψ order) of a random walk on the street grid.

    Starts at node (1, box // 2) heading east (the first street is fixed) and stays
    inside ``box × box`` nodes, turning at the first junction; with ``monotone_east``
    it never heads west (so it can leave eastwards afterwards).
    """
    steps = max(2, int(round(length_m / PITCH_M)))
    vec = {0: (1, 0), 1: (0, 1), 2: (-1, 0), 3: (0, -1)}
    # The first street is the one the path starts on, heading east.
    node = np.array([2, box // 2])
    d = 0
    dirs = [0]
    for _ in range(steps - 1):
        options = []
        for turn, w in ((0, 0.5), (1, 0.25), (-1, 0.25)):
            nd = (d + turn) % 4
            if monotone_east and nd == 2:
                continue
            nxt = node + np.array(vec[nd])
            if 0 <= nxt[0] <= box and 0 <= nxt[1] <= box:
                options.append((nd, w))
        if not options:
            nd = (d + 2) % 4 if not monotone_east else 0
            options = [(nd, 1.0)]
        if len(dirs) == 1:
            # Turn off the entry street at the first junction: a campus drive has turns.
            options = [(nd, w) for nd, w in options if nd != 0] or options
        p = np.array([w for _, w in options])
        nd = options[int(rng.choice(len(options), p=p / p.sum()))][0]
        dirs.append(nd)
        node = node + np.array(vec[nd])
        d = nd
    return dirs


def campus_section(
    plan: Plan, rng: np.random.Generator, length: float, *, monotone_east: bool, seed: int
) -> None:
    """Append a campus street-grid drive of about ``length`` metres."""
    s_begin = plan.s
    box = 6
    dirs = _campus_walk(rng, length, box, monotone_east=monotone_east)
    exit_turn = monotone_east and dirs[-1] != 0
    if exit_turn:
        dirs.append(0)  # leave the grid heading east: the next section runs away from it
    # Walk: node-to-node streets, rounding each corner with a turn.
    cut_prev = 0.0
    for i, nd in enumerate(dirs):
        nxt = dirs[i + 1] if i + 1 < len(dirs) else nd
        turn = (nxt - nd + 4) % 4
        ang = {0: 0.0, 1: np.pi / 2, 3: -np.pi / 2}.get(turn, 0.0)
        cut_next = tangent_length(TURN_RADIUS_M, ang) if ang else 0.0
        # The exit street is only the stretch out of the last junction: the next
        # section's road continues it.
        street = cut_prev + 15.0 if (exit_turn and i == len(dirs) - 1) else PITCH_M
        plan.straight(street - cut_prev - cut_next)
        if ang:
            # A junction: sometimes stop there before turning (or going on).
            if rng.uniform() < 0.2:
                plan.stops.append((plan.s - 3.0, float(rng.uniform(1.0, 3.0))))
            plan.turn(ang, TURN_RADIUS_M)
        elif rng.uniform() < 0.08:
            plan.stops.append((plan.s - 3.0, float(rng.uniform(1.0, 2.5))))
        cut_prev = cut_next
    s_end = plan.s
    plan.limit(s_begin, s_end, 8.0)
    plan.section("campus", s_begin, s_end, cnr_db_at_10m=13.0)
    plan.traffic.append(
        TrafficSpec(
            s_start_m=s_begin,
            s_end_m=s_end,
            oncoming_per_min=2.0,
            overtaking_per_min=0.3,
            lane_offset_m=3.5,
            oncoming_speed_mps=8.0,
        )
    )
    grid_seed = seed
    # Where the walk leaves the grid (heading east): no blocks beyond it when the route
    # goes on to other sections, so nothing of the campus lines the next road.
    vec_x = {0: 1, 1: 0, 2: -1, 3: 0}
    exit_i = 1 + sum(vec_x[d] for d in dirs) - int(exit_turn) if monotone_east else None

    def scenery(b: WorldBuilder, path: RoadPath, lo: float, hi: float) -> None:
        _campus_scenery(
            b, path, box, grid_seed, max(lo, s_begin - 150.0), min(hi, s_end), max_i=exit_i
        )

    plan.scenery.append(scenery)


def _campus_scenery(
    b: WorldBuilder,
    path: RoadPath,
    box: int,
    seed: int,
    lo: float,
    hi: float,
    max_i: int | None = None,
) -> None:
    """Blocks of buildings, street furniture and parked cars near the driven streets.

    The grid's node (i, j) is at the campus origin + (i − 1, j − box//2) · pitch in the
    frame of the path's pose at s = 0; each block and street draws its own random
    generator from (seed, i, j), so revisiting a street shows the same objects. With
    ``max_i``, nothing is placed east of grid column ``max_i`` (the exit).
    """
    p = PITCH_M
    origin = path.pose(0.0)
    c0, s0 = np.cos(origin[2]), np.sin(origin[2])

    def world(q: NDArray[np.float64]) -> NDArray[np.float64]:
        q = np.atleast_2d(q)
        return np.stack(
            [origin[0] + c0 * q[:, 0] - s0 * q[:, 1], origin[1] + s0 * q[:, 0] + c0 * q[:, 1]],
            axis=1,
        )

    def heading(v: NDArray[np.float64]) -> float:
        """World heading of a grid-frame direction."""
        return float(np.arctan2(v[1], v[0]) + origin[2])

    def node_xy(i: float, j: float) -> NDArray[np.float64]:
        return np.array([(i - 1) * p, (j - box // 2) * p])

    samples = path.pose(np.arange(lo, hi, 1.0))[:, :2]
    tree = cKDTree(samples)
    grid_to_world = np.array([[c0, -s0], [s0, c0]])
    local_samples = (samples - origin[:2]) @ grid_to_world  # world → grid frame

    def clear(q_local: NDArray[np.float64], margin: float) -> bool:
        d, _ = tree.query(world(q_local))
        return bool(np.min(d) >= margin)

    near_block = cKDTree(local_samples)
    i_end = box + 1 if max_i is None else max_i
    for i in range(-1, i_end):
        for j in range(-1, box + 1):
            centre = node_xy(i + 0.5, j + 0.5)
            if near_block.query(centre)[0] > 230.0:
                continue
            r = np.random.default_rng([seed, _BLOCK_SALT, i + _GRID_OFFSET, j + _GRID_OFFSET])
            _campus_block(b, r, node_xy(i, j), world, heading, clear)
    # Street furniture: per street edge between grid nodes (both orientations).
    for i in range(-1, box + 2 if max_i is None else max_i + 1):
        for j in range(-1, box + 2):
            for horizontal in (True, False):
                if max_i is not None and horizontal and i >= max_i:
                    continue
                a = node_xy(i, j)
                e = a + (np.array([p, 0.0]) if horizontal else np.array([0.0, p]))
                mid = 0.5 * (a + e)
                if near_block.query(mid)[0] > 220.0:
                    continue
                r = np.random.default_rng(
                    [seed, _STREET_SALT, i + _GRID_OFFSET, j + _GRID_OFFSET, int(horizontal)]
                )
                _campus_street(b, r, a, e, world, heading, clear)


def _campus_block(
    b: WorldBuilder,
    r: np.random.Generator,
    corner: NDArray[np.float64],
    world: Callable,
    heading: Callable,
    clear: Callable,
) -> None:
    p = PITCH_M
    setback = 14.0
    inner = p - 2 * setback
    half = inner / 2.0
    for ci in range(2):
        for cj in range(2):
            x0 = corner[0] + setback + ci * half
            y0 = corner[1] + setback + cj * half
            u = r.uniform()
            if u < 0.65:
                w = r.uniform(0.55, 0.92) * half
                h = r.uniform(0.55, 0.92) * half
                ox = r.uniform(0, half - w)
                oy = r.uniform(0, half - h)
                rect = np.array(
                    [
                        [x0 + ox, y0 + oy],
                        [x0 + ox + w, y0 + oy],
                        [x0 + ox + w, y0 + oy + h],
                        [x0 + ox, y0 + oy + h],
                    ]
                )
                if r.uniform() < 0.3:  # some buildings sit at an angle
                    ang = r.uniform(-0.25, 0.25)
                    c = rect.mean(axis=0)
                    rot = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
                    rect = (rect - c) @ rot.T + c
                if clear(rect, 8.0):
                    glass = r.uniform() < 0.4
                    add_building(b, world(rect), walls=GLASS_FRONT if glass else BUILDING_WALL)
            elif u < 0.85:
                for _ in range(int(r.integers(3, 8))):
                    q = np.array([x0 + r.uniform(3, half - 3), y0 + r.uniform(3, half - 3)])
                    if clear(q, 6.0):
                        add_tree(b, world(q)[0], crown_radius_m=float(r.uniform(2.0, 4.0)))
            else:
                # A small car park: a row of parked cars.
                n = int(r.integers(3, 8))
                for k in range(n):
                    if r.uniform() < 0.3:
                        continue
                    q = np.array([x0 + 4 + k * 2.8, y0 + half / 2])
                    if clear(q, 5.0):
                        pose = world(q)[0]
                        add_car(b, (pose[0], pose[1], heading(np.array([0.0, 1.0]))))


def _campus_street(
    b: WorldBuilder,
    r: np.random.Generator,
    a: NDArray[np.float64],
    e: NDArray[np.float64],
    world: Callable,
    heading: Callable,
    clear: Callable,
) -> None:
    d = (e - a) / np.hypot(*(e - a))
    n = np.array([-d[1], d[0]])
    length = float(np.hypot(*(e - a)))
    gap = _JUNCTION_CLEAR_M
    for side in (-1.0, 1.0):
        h = heading(-side * n)
        add_kerb(
            b,
            a + d * gap + side * _KERB_OFFSET_M * n,
            e - d * gap + side * _KERB_OFFSET_M * n,
            facing=(np.cos(h), np.sin(h)),
            rng=r,
            to_world=world,
            keep=lambda pts: clear(pts, 3.0),
        )
        # Lamp posts.
        x = gap + r.uniform(0, 8)
        while x < length - gap:
            q = a + d * x + side * _LAMP_OFFSET_M * n
            if clear(q, 3.5):
                add_pole(b, world(q)[0], rcs_m2=float(r.uniform(3.0, 10.0)))
            x += r.uniform(22.0, 35.0)
        # Parked cars along the kerb (bays).
        if r.uniform() < 0.35:
            x = gap + 4.0
            while x < length - gap - 4.0:
                if r.uniform() < 0.6:
                    q = a + d * x + side * _BAY_OFFSET_M * n
                    if clear(q, 4.5):
                        w0 = world(q)[0]
                        add_car(b, (w0[0], w0[1], heading(d)))
                x += CAR_LENGTH_M + 1.2
        # A fence along some block fronts.
        if r.uniform() < 0.25:
            f0 = a + d * (gap + 2) + side * _FENCE_OFFSET_M * n
            f1 = e - d * (gap + 2) + side * _FENCE_OFFSET_M * n
            if clear(np.stack([f0, f1, 0.5 * (f0 + f1)]), 6.0):
                add_fence(b, world(f0)[0], world(f1)[0])
    # A sign near the end of the street, facing oncoming drivers.
    if r.uniform() < 0.6:
        q = e - d * (gap + 2) + _SIGN_OFFSET_M * n
        if clear(q, 3.5):
            h = heading(-d)
            add_sign(b, world(q)[0], (np.cos(h), np.sin(h)))


def build_campus(duration_s: float, seed: int, options: RouteOptions) -> Scene:
    """The ``campus`` route: the street grid only, 6 m/s at the start."""
    rng = np.random.default_rng([seed, ROUTE_SALT["campus"]])
    plan = Plan()
    plan.v_start = 6.0
    campus_section(plan, rng, duration_s * 8.0 + 300.0, monotone_east=False, seed=seed)
    return assemble("campus", plan, seed, duration_s, options)
