"""Named, seeded routes modelled on the drives of the Radar Doppler Dataset.

========  ===================================================================
``wall``    a car park: laps of a racetrack at 10 mph (4.47 m/s) towards a
            building facade, a U-turn in front of it and away again; starts
            with 2 s standing still
``tunnel``  a long straight rural lane walled by continuous hedges / trees on
            both sides (a "tunnel of trees"): foliage that decorrelates from scan
            to scan, no point features, speed varying between about 5 and 16 m/s
``campus``  a feature-rich science park: a grid of streets with 90° turns,
            buildings (some glass: multipath mirrors), lamp posts, signs, trees,
            parked cars, kerbs and fences; stops at some junctions; traffic
``mixed``   campus, then a rural link, the tunnel, another link and the car park
            with the wall (about 30 / 45 / 25 % of the time)
========  ===================================================================

Every route has a chase car following the ego vehicle at a fixed gap (so at its
speed), and — except in the car park — oncoming and overtaking traffic. The same
name, duration, seed and options always give the same scene.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from fusionodom.errors import ConfigError, SimulationError
from fusionodom.sim.scenery import (
    CAR_LENGTH_M,
    CAR_WIDTH_M,
    add_building,
    add_car,
    add_fence,
    add_hedge,
    add_pole,
    add_sign,
    add_tree,
    car_body,
)
from fusionodom.sim.trajectory import Path, SpeedProfile, Trajectory, plan_speed
from fusionodom.sim.world import Agent, ClutterZone, Scene, WorldBuilder

__all__ = [
    "RouteOptions",
    "ROUTE_DESCRIPTIONS",
    "build_route",
    "route_names",
    "check_route_name",
    "check_seed",
]


@dataclass(frozen=True, kw_only=True)
class RouteOptions:
    """Knobs shared by all routes.

    Attributes:
        chase_car: include the chase car.
        chase_gap_m: distance from the chase car's centre to the ego radar (m).
        traffic: multiplier on each section's rate of oncoming / overtaking cars.
        ghosts: add multipath mirror ghosts of strong scatterers.
    """

    chase_car: bool = True
    chase_gap_m: float = 14.0
    traffic: float = 1.0
    ghosts: bool = True

    def __post_init__(self) -> None:
        if not self.chase_gap_m > CAR_LENGTH_M:
            raise ConfigError(f"chase_gap_m must exceed a car length ({CAR_LENGTH_M} m)")
        if not self.traffic >= 0:
            raise ConfigError(f"traffic must be >= 0, got {self.traffic}")


ROUTE_DESCRIPTIONS: dict[str, str] = {
    "wall": "car park: 10 mph towards a building facade, U-turn, away again (laps)",
    "tunnel": "long straight rural lane between continuous hedges; speed varies 5-16 m/s",
    "campus": "feature-rich street grid: buildings, poles, signs, trees, parked cars, traffic",
    "mixed": "campus, rural link, tunnel of trees, link, wall car park (~30/45/25 % of time)",
}


def route_names() -> tuple[str, ...]:
    """The valid route names."""
    return tuple(ROUTE_DESCRIPTIONS)


def check_route_name(name: str) -> str:
    """Return ``name`` if it is a route, else raise :class:`ConfigError` listing them."""
    if name not in ROUTE_DESCRIPTIONS:
        raise ConfigError(
            f"unknown route {name!r}; choose one of {', '.join(route_names())} (--route)"
        )
    return name


def check_seed(seed: object, where: str = "seed") -> int:
    """Return ``seed`` if it is a non-negative integer (numpy seeds must be), else raise.

    Raises:
        SimulationError: a negative or non-integer seed (``where`` names the option).
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise SimulationError(f"{where} must be a non-negative integer, got {seed!r}")
    return int(seed)


# --------------------------------------------------------------------------- planning
_PRE_ROLL_M = 300.0
_POST_ROLL_M = 400.0
_A_LAT = 2.0  # comfortable lateral acceleration in turns (m/s²)
_RAMP_M = 4.0  # length of the curvature ramps into and out of a turn (m)

Scenery = Callable[[WorldBuilder, Path, float, float], None]


@dataclass
class _Plan:
    """A route under construction: curvature, limits and scenery along arc length."""

    knots_s: list[float] = field(default_factory=lambda: [-_PRE_ROLL_M])
    knots_k: list[float] = field(default_factory=lambda: [0.0])
    vmax: list[tuple[float, float, float]] = field(default_factory=list)
    stops: list[tuple[float, float]] = field(default_factory=list)
    sections: list[tuple[float, float, str]] = field(default_factory=list)
    clutter: list[ClutterZone] = field(default_factory=list)
    traffic: list[tuple[float, float, float, float, float, float]] = field(default_factory=list)
    scenery: list[Scenery] = field(default_factory=list)
    s: float = 0.0
    start_dwell_s: float = 0.0
    v_start: float = 0.0

    def straight(self, length: float) -> None:
        if length > 0:
            self.s += length

    def turn(self, angle: float, radius: float) -> None:
        """A turn by ``angle`` (rad, + right) of radius ``radius``, with curvature ramps."""
        k = np.sign(angle) / radius
        arc = abs(angle) * radius
        s0 = self.s
        # ∫κ = k·arc exactly: ramps of _RAMP_M up and down around a plateau of arc − ramp.
        self.knots_s += [s0, s0 + _RAMP_M, s0 + arc, s0 + arc + _RAMP_M]
        self.knots_k += [0.0, k, k, 0.0]
        self.s = s0 + arc + _RAMP_M

    def limit(self, s0: float, s1: float, v: float) -> None:
        self.vmax.append((s0, s1, v))


def _tangent_length(radius: float, angle: float) -> float:
    """Distance from a turn's start to the corner it rounds (approximately R·tan(θ/2))."""
    return radius * np.tan(abs(angle) / 2.0) + 0.5 * _RAMP_M


# ------------------------------------------------------------------ section: campus
_CAMPUS_PITCH_M = 75.0
_CAMPUS_TURN_R = 12.0


def _campus_walk(
    rng: np.random.Generator, length_m: float, box: int, *, monotone_east: bool
) -> list[int]:
    """Directions (0 E, 1 S, 2 W, 3 N in +ψ order) of a random walk on the street grid.

    Starts at node (1, box // 2) heading east (the first street is fixed) and stays
    inside ``box × box`` nodes, turning at the first junction; with ``monotone_east``
    it never heads west (so it can leave eastwards afterwards).
    """
    steps = max(2, int(round(length_m / _CAMPUS_PITCH_M)))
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


def _campus_section(
    plan: _Plan, rng: np.random.Generator, length: float, *, monotone_east: bool, seed: int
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
        cut_next = _tangent_length(_CAMPUS_TURN_R, ang) if ang else 0.0
        # The exit street is only the stretch out of the last junction: the next
        # section's road continues it.
        street = cut_prev + 15.0 if (exit_turn and i == len(dirs) - 1) else _CAMPUS_PITCH_M
        plan.straight(street - cut_prev - cut_next)
        if ang:
            # A junction: sometimes stop there before turning (or going on).
            if rng.uniform() < 0.2:
                plan.stops.append((plan.s - 3.0, float(rng.uniform(1.0, 3.0))))
            plan.turn(ang, _CAMPUS_TURN_R)
        elif rng.uniform() < 0.08:
            plan.stops.append((plan.s - 3.0, float(rng.uniform(1.0, 2.5))))
        cut_prev = cut_next
    s_end = plan.s
    plan.limit(s_begin, s_end, 8.0)
    plan.sections.append((s_begin, s_end, "campus"))
    plan.clutter.append(ClutterZone(s_start=s_begin, cnr_db_at_10m=13.0))
    plan.traffic.append((s_begin, s_end, 2.0, 0.3, 3.5, 8.0))
    grid_seed = seed
    # Where the walk leaves the grid (heading east): no blocks beyond it when the route
    # goes on to other sections, so nothing of the campus lines the next road.
    vec_x = {0: 1, 1: 0, 2: -1, 3: 0}
    exit_i = 1 + sum(vec_x[d] for d in dirs) - int(exit_turn) if monotone_east else None

    def scenery(b: WorldBuilder, path: Path, lo: float, hi: float) -> None:
        _campus_scenery(
            b, path, box, grid_seed, max(lo, s_begin - 150.0), min(hi, s_end), max_i=exit_i
        )

    plan.scenery.append(scenery)


def _campus_scenery(
    b: WorldBuilder, path: Path, box: int, seed: int, lo: float, hi: float, max_i: int | None = None
) -> None:
    """Blocks of buildings, street furniture and parked cars near the driven streets.

    The grid's node (i, j) is at the campus origin + (i − 1, j − box//2) · pitch in the
    frame of the path's pose at s = 0; each block and street draws its own random
    generator from (seed, i, j), so revisiting a street shows the same objects. With
    ``max_i``, nothing is placed east of grid column ``max_i`` (the exit).
    """
    p = _CAMPUS_PITCH_M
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
            r = np.random.default_rng([seed, 17, i + 10, j + 10])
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
                r = np.random.default_rng([seed, 23, i + 10, j + 10, int(horizontal)])
                _campus_street(b, r, a, e, world, heading, clear)


def _campus_block(
    b: WorldBuilder,
    r: np.random.Generator,
    corner: NDArray[np.float64],
    world: Callable,
    heading: Callable,
    clear: Callable,
) -> None:
    p = _CAMPUS_PITCH_M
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
                    add_building(
                        b,
                        world(rect),
                        mirror=0.2 if glass else 0.0,
                        specular=25.0 if glass else 10.0,
                    )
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
    gap = 16.0  # keep junctions clear
    for side in (-1.0, 1.0):
        k0 = a + d * gap + side * 6.5 * n
        k1 = e - d * gap + side * 6.5 * n
        # Kerb line (faint), facing the street.
        m = int((length - 2 * gap) / 0.15)
        t = (np.arange(m) + r.uniform(0, 1, m)) / max(m, 1)
        pts = k0[None, :] + t[:, None] * (k1 - k0)[None, :]
        if clear(pts[:: max(1, m // 20)], 3.0):
            h = heading(-side * n)
            b.add_points(
                world(pts),
                0.01 * 0.15 * r.exponential(1.0, m),
                normal=np.array([np.cos(h), np.sin(h)]),
                specular=0.0,
            )
        # Lamp posts.
        x = gap + r.uniform(0, 8)
        while x < length - gap:
            q = a + d * x + side * 7.5 * n
            if clear(q, 3.5):
                add_pole(b, world(q)[0], rcs_m2=float(r.uniform(3.0, 10.0)))
            x += r.uniform(22.0, 35.0)
        # Parked cars along the kerb (bays).
        if r.uniform() < 0.35:
            x = gap + 4.0
            while x < length - gap - 4.0:
                if r.uniform() < 0.6:
                    q = a + d * x + side * 9.5 * n
                    if clear(q, 4.5):
                        w0 = world(q)[0]
                        add_car(b, (w0[0], w0[1], heading(d)))
                x += CAR_LENGTH_M + 1.2
        # A fence along some block fronts.
        if r.uniform() < 0.25:
            f0 = a + d * (gap + 2) + side * 12.0 * n
            f1 = e - d * (gap + 2) + side * 12.0 * n
            if clear(np.stack([f0, f1, 0.5 * (f0 + f1)]), 6.0):
                add_fence(b, world(f0)[0], world(f1)[0])
    # A sign near the end of the street, facing oncoming drivers.
    if r.uniform() < 0.6:
        q = e - d * (gap + 2) + 8.0 * n
        if clear(q, 3.5):
            h = heading(-d)
            add_sign(b, world(q)[0], (np.cos(h), np.sin(h)))


# ------------------------------------------------------------------ section: rural link
def _link_section(plan: _Plan, rng: np.random.Generator, length: float) -> None:
    """An open rural road: verges, the odd tree, telegraph poles, a field fence."""
    s0 = plan.s
    plan.straight(length)
    s1 = plan.s
    plan.limit(s0, s1, 12.0)
    plan.sections.append((s0, s1, "link"))
    plan.clutter.append(ClutterZone(s_start=s0, cnr_db_at_10m=15.0))
    plan.traffic.append((s0, s1, 1.5, 0.3, 3.0, 12.0))
    seed = int(rng.integers(0, 2**31))

    def scenery(b: WorldBuilder, path: Path, lo: float, hi: float) -> None:
        r = np.random.default_rng(seed)
        a, e = max(s0, lo), min(s1, hi)
        if e <= a:
            return
        # Nothing within 30 m of the ends, where the neighbouring sections manoeuvre.
        s = max(a, s0 + 30.0) + r.uniform(0, 30)
        while s < min(e, s1 - 30.0):
            add_tree(
                b,
                path.offset_pose(s, float(r.choice([-1, 1]) * r.uniform(6, 14)))[:2],
                crown_radius_m=float(r.uniform(2.5, 4.5)),
            )
            s += r.uniform(25, 70)
        s = max(a, s0 + 30.0) + r.uniform(0, 40)
        while s < min(e, s1 - 30.0):
            add_pole(b, path.offset_pose(s, 9.0)[:2], rcs_m2=4.0)
            s += 50.0
        f0, f1 = path.offset_pose(a, -7.0)[:2], path.offset_pose(e, -7.0)[:2]
        add_fence(b, f0, f1)

    plan.scenery.append(scenery)


# ------------------------------------------------------------------ section: tunnel
def _tunnel_section(
    plan: _Plan,
    rng: np.random.Generator,
    duration_s: float,
    *,
    hedge_before_m: float = 0.0,
    hedge_after_m: float = 0.0,
) -> None:
    """A rural lane between hedges, long enough for about ``duration_s`` seconds.

    The speed keeps changing: targets of 5–16 m/s held for 120–250 m each, reached
    with the planner's accelerations; the section ends when the targets add up to the
    requested time. Like a real country road it is not ruler-straight: each stretch
    bends gently (2–8° over 40 % of its length, radii of hundreds of metres), so the
    heading changes while the hedges still offer nothing to match along the track.
    """
    s0 = plan.s
    s, t = s0, 0.0
    while t < duration_s - 0.5:
        ln = float(rng.uniform(120.0, 250.0))
        v = float(rng.uniform(5.0, 16.0))
        ln = min(ln, max(40.0, (duration_s - t) * v))  # the last target only as long as needed
        plan.limit(s, s + ln, v)
        angle = float(np.deg2rad(rng.uniform(2.0, 8.0)) * rng.choice([-1.0, 1.0]))
        arc = 0.4 * ln
        lead = 0.5 * (ln - arc - _RAMP_M)
        plan.straight(lead)
        plan.turn(angle, arc / abs(angle))
        plan.straight(s + ln - plan.s)
        s += ln
        t += ln / v
    s1 = plan.s
    plan.sections.append((s0, s1, "tunnel"))
    plan.clutter.append(ClutterZone(s_start=s0, cnr_db_at_10m=14.0))
    plan.traffic.append((s0, s1, 1.5, 0.25, 3.0, 11.0))
    h0, h1 = s0 - hedge_before_m, s1 + hedge_after_m

    def scenery(b: WorldBuilder, path: Path, lo: float, hi: float) -> None:
        a, e = max(h0, lo), min(h1, hi)
        if e <= a:
            return
        add_hedge(b, path, a, e, face_offset_m=-2.8, depth_m=5.0)
        add_hedge(b, path, a, e, face_offset_m=5.6, depth_m=5.0)

    plan.scenery.append(scenery)


# ------------------------------------------------------------------ section: wall car park
_WALL_SPEED = 4.4704  # 10 mph
_WALL_R = 8.0
_WALL_STRAIGHT = 55.0


def _wall_section(plan: _Plan, rng: np.random.Generator, length: float) -> None:
    """Racetrack laps (at least ``length`` metres) in a car park towards a facade and away."""
    s0 = plan.s
    lap = 2 * _WALL_STRAIGHT + 2 * (np.pi * _WALL_R + _RAMP_M)
    laps = max(1, int(np.ceil(length / lap)))
    for _ in range(laps):
        plan.straight(_WALL_STRAIGHT)
        plan.turn(np.pi, _WALL_R)
        plan.straight(_WALL_STRAIGHT)
        plan.turn(np.pi, _WALL_R)
    s1 = plan.s
    plan.limit(s0, s1, _WALL_SPEED)
    plan.sections.append((s0, s1, "wall"))
    plan.clutter.append(ClutterZone(s_start=s0, cnr_db_at_10m=12.0))
    seed = int(rng.integers(0, 2**31))

    def scenery(b: WorldBuilder, path: Path, lo: float, hi: float) -> None:
        r = np.random.default_rng(seed)
        o = path.pose(s0)
        c, s = np.cos(o[2]), np.sin(o[2])

        def w(q: NDArray[np.float64]) -> NDArray[np.float64]:
            q = np.atleast_2d(np.asarray(q, dtype=np.float64))
            return np.stack(
                [o[0] + c * q[:, 0] - s * q[:, 1], o[1] + s * q[:, 0] + c * q[:, 1]], axis=1
            )

        xw = _WALL_STRAIGHT + _WALL_R + 0.5 * _RAMP_M + 9.0
        lane2 = 2 * _WALL_R
        # The facade (a glass-and-concrete front: a multipath mirror) and its building.
        add_building(
            b,
            w(
                np.array(
                    [[xw, -16.0], [xw + 25.0, -16.0], [xw + 25.0, lane2 + 16.0], [xw, lane2 + 16.0]]
                )
            ),
            mirror=0.2,
            specular=20.0,
        )
        for x in np.arange(-5.0, xw - 5.0, 20.0):
            add_pole(b, w([x, -6.5])[0], rcs_m2=6.0)
            add_pole(b, w([x + 10.0, lane2 + 6.5])[0], rcs_m2=6.0)
        for y, heading in ((-10.5, np.pi / 2), (lane2 + 10.5, -np.pi / 2)):
            for x in np.arange(0.0, xw - 10.0, 2.9):
                if r.uniform() < 0.55:
                    q = w([x, y])[0]
                    add_car(b, (q[0], q[1], o[2] + heading))
        # Kerbs along both sides of the lot, facing the lanes.
        for y, side in ((-4.8, 1), (lane2 + 4.8, -1)):
            a, e = w([-15.0, y])[0], w([xw - 2.0, y])[0]
            b.add_surface(
                a,
                e,
                rcs_per_m=0.01,
                spacing_m=0.15,
                normal_side=side,
                specular=0.0,
                opaque=False,
                roughness_m=0.01,
            )
        add_tree(b, w([-25.0, -14.0])[0], crown_radius_m=3.5)
        add_tree(b, w([-30.0, lane2 + 14.0])[0], crown_radius_m=3.0)

    plan.scenery.append(scenery)


# ------------------------------------------------------------------ assembling
def _finish(name: str, plan: _Plan, seed: int, duration_s: float, options: RouteOptions) -> Scene:
    s_end = plan.s
    path = Path.from_curvature(
        plan.knots_s + [s_end + _POST_ROLL_M],
        plan.knots_k + [0.0],
        s0=-_PRE_ROLL_M,
        s1=s_end + _POST_ROLL_M,
        ds=0.25,
    )
    # Speed limits: per section, and from the curvature (a_lat = v² κ).
    grid = np.arange(0.0, s_end + _POST_ROLL_M, 1.0)
    vmax = np.full(grid.size, 12.0)
    for a, e, v in plan.vmax:
        vmax[(grid >= a) & (grid < e)] = v
    kappa = np.abs(path.curvature_at(grid))
    vmax = np.minimum(vmax, np.sqrt(_A_LAT / np.maximum(kappa, 1e-9)))
    stops = tuple(st for st in plan.stops if st[0] > 10.0)
    profile = plan_speed(
        grid, vmax, v_start=plan.v_start, stops=stops, t_start_dwell=plan.start_dwell_s
    )
    if profile.end_time < duration_s:
        raise SimulationError(  # the plan is sized generously; this is a bug guard
            f"route {name!r}: planned drive lasts {profile.end_time:.0f} s < {duration_s} s"
        )
    ego = Trajectory(path=path, profile=profile)
    s_reach = float(profile.s_at(duration_s)) + 250.0
    rng = np.random.default_rng([seed, 99])
    b = WorldBuilder(rng)
    for scenery in plan.scenery:
        scenery(b, path, -_PRE_ROLL_M, s_reach)
    world = b.build(ghosts=options.ghosts)
    agents = _traffic(plan, path, profile, duration_s, options, np.random.default_rng([seed, 5]))
    return Scene(
        name=name,
        world=world,
        ego=ego,
        agents=tuple(agents),
        clutter=tuple(plan.clutter) or (ClutterZone(s_start=-np.inf, cnr_db_at_10m=12.0),),
        duration_s=float(duration_s),
        sections=tuple((a, k) for a, _, k in plan.sections),
    )


_AGENT_MARGIN_M = 200.0


def _car_agent(
    name: str,
    traj: Trajectory,
    rng: np.random.Generator,
    window_t: tuple[float, float] = (-np.inf, np.inf),
) -> Agent:
    sc, seg = car_body(rng)
    radius = 0.5 * float(np.hypot(CAR_LENGTH_M, CAR_WIDTH_M))
    return Agent(
        name=name,
        trajectory=traj,
        scatterers=sc,
        segments=seg,
        radius_m=radius,
        active_from_s=float(window_t[0]),
        active_until_s=float(window_t[1]),
    )


def _traffic(
    plan: _Plan,
    path: Path,
    ego: SpeedProfile,
    duration_s: float,
    options: RouteOptions,
    rng: np.random.Generator,
) -> list[Agent]:
    agents: list[Agent] = []
    if options.chase_car:
        agents.append(
            _car_agent(
                "chase", Trajectory(path=path, profile=ego.shifted(-options.chase_gap_m)), rng
            )
        )
    t = np.arange(0.0, duration_s, 0.05)
    s_e = ego.s_at(t)
    v_e = ego.v_at(t)
    for s0, s1, on_rate, over_rate, lane, v_nom in plan.traffic:
        inside = (s_e >= s0) & (s_e < s1)
        if not np.any(inside):
            continue
        window = float(inside.sum() * 0.05)
        times = t[inside]
        for _ in range(rng.poisson(on_rate * options.traffic * window / 60.0)):
            tm = float(rng.choice(times))
            sm = float(ego.s_at(tm))
            v = max(4.0, v_nom * float(rng.uniform(0.8, 1.2)))
            s_at_0 = sm + v * tm
            prof = SpeedProfile(
                t=np.array([0.0]), s=np.array([s_at_0]), v=np.array([-v]), a=np.array([0.0])
            )
            # On the road only while within its section (not driving through the car park).
            window_t = ((s_at_0 - s1 - _AGENT_MARGIN_M) / v, (s_at_0 - s0 + _AGENT_MARGIN_M) / v)
            agents.append(
                _car_agent(
                    "oncoming",
                    Trajectory(path=path, profile=prof, offset_m=lane, backwards=True),
                    rng,
                    window_t,
                )
            )
        for _ in range(rng.poisson(over_rate * options.traffic * window / 60.0)):
            k = int(rng.choice(np.flatnonzero(inside)))
            tp, sp = float(t[k]), float(s_e[k])
            v = float(v_e[k]) + float(rng.uniform(3.0, 7.0))
            s_at_0 = sp - v * tp
            prof = SpeedProfile(
                t=np.array([0.0]), s=np.array([s_at_0]), v=np.array([v]), a=np.array([0.0])
            )
            window_t = ((s0 - _AGENT_MARGIN_M - s_at_0) / v, (s1 + _AGENT_MARGIN_M - s_at_0) / v)
            agents.append(
                _car_agent(
                    "overtaking", Trajectory(path=path, profile=prof, offset_m=lane), rng, window_t
                )
            )
    return agents


# Typical mean speeds (m/s), turns and stops included, to size sections from durations
# (the tunnel sizes itself from its own speed targets); the last section of a route
# gets a generous margin.
_MEAN_SPEED = {"campus": 6.0, "wall": _WALL_SPEED}


def _build_wall(duration_s: float, seed: int, options: RouteOptions) -> Scene:
    rng = np.random.default_rng([seed, 1])
    plan = _Plan()
    plan.start_dwell_s = 2.0
    _wall_section(plan, rng, duration_s * _WALL_SPEED * 1.2 + 100.0)
    return _finish("wall", plan, seed, duration_s, options)


def _build_tunnel(duration_s: float, seed: int, options: RouteOptions) -> Scene:
    rng = np.random.default_rng([seed, 2])
    plan = _Plan()
    plan.v_start = 8.0
    _tunnel_section(
        plan, rng, duration_s * 1.3 + 20.0, hedge_before_m=_PRE_ROLL_M, hedge_after_m=_POST_ROLL_M
    )
    return _finish("tunnel", plan, seed, duration_s, options)


def _build_campus(duration_s: float, seed: int, options: RouteOptions) -> Scene:
    rng = np.random.default_rng([seed, 3])
    plan = _Plan()
    plan.v_start = 6.0
    _campus_section(plan, rng, duration_s * 8.0 + 300.0, monotone_east=False, seed=seed)
    return _finish("campus", plan, seed, duration_s, options)


def _build_mixed(duration_s: float, seed: int, options: RouteOptions) -> Scene:
    rng = np.random.default_rng([seed, 4])
    plan = _Plan()
    plan.v_start = 6.0
    _campus_section(
        plan, rng, 0.28 * duration_s * _MEAN_SPEED["campus"], monotone_east=True, seed=seed
    )
    _link_section(plan, rng, 80.0)
    _tunnel_section(plan, rng, 0.36 * duration_s)
    _link_section(plan, rng, 50.0)
    _wall_section(plan, rng, duration_s * _WALL_SPEED + 100.0)
    return _finish("mixed", plan, seed, duration_s, options)


_BUILDERS: dict[str, Callable[[float, int, RouteOptions], Scene]] = {
    "wall": _build_wall,
    "tunnel": _build_tunnel,
    "campus": _build_campus,
    "mixed": _build_mixed,
}


def build_route(
    name: str, *, duration_s: float, seed: int = 0, options: RouteOptions | None = None
) -> Scene:
    """Generate the scene of a named route.

    Args:
        name: one of :func:`route_names`.
        duration_s: how long the drive lasts (s); the world is generated as far as the
            ego vehicle gets in that time plus the radar's reach.
        seed: random seed of the world, the drive and the traffic.
        options: shared knobs (:class:`RouteOptions`).

    Raises:
        ConfigError: unknown route name (the message lists the valid ones).
        SimulationError: non-positive duration, negative seed.
    """
    check_route_name(name)
    seed = check_seed(seed)
    if not (isinstance(duration_s, (int, float)) and np.isfinite(duration_s) and duration_s > 0):
        raise SimulationError(
            f"route {name!r}: duration must be a positive number of seconds, got {duration_s!r}"
        )
    return _BUILDERS[name](float(duration_s), int(seed), options or RouteOptions())
