"""Scenery building blocks: what a road is lined with, as radar reflectors.

Each function adds one kind of object to a :class:`~fusionodom.sim.world.WorldBuilder`
with radar properties typical at 77 GHz (RCS values are peak values in m²):

==================  ===============================================================
building face       dense diffuse samples (0.3 m² per metre of wall), specular lobe
                    ×10 at normal incidence, opaque, optionally a multipath mirror
hedge / tree crown  random foliage scatterers (0.01 m² each, ~25 per m² in the outer
                    2.5 m), drawn afresh every scan, attenuating 3 dB/m one way
trunk               isotropic 3 m², opaque 0.4 m square
lamp post / pole    isotropic 3–10 m²
sign                flat plate: 1 m² diffuse, specular ×30 facing the road
kerb                faint diffuse line (0.01 m² per metre) facing the road
fence               two-sided mesh (0.05 m² per metre) with 1 m² posts every 2.5 m
car                 metal box 4.6 × 1.85 m (1 m² per metre, specular ×20, opaque,
                    front/back faces give 2r ghosts) plus corner and wheel scatterers
==================  ===============================================================
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.sim.builder import Leaves, Surface, WorldBuilder
from fusionodom.sim.motion import RoadPath
from fusionodom.sim.scatterers import Scatterers, Segments

__all__ = [
    "BUILDING_WALL",
    "CAR_BODY",
    "CROWN_LEAVES",
    "FENCE_MESH",
    "GLASS_FRONT",
    "HEDGE_LEAVES",
    "add_building",
    "add_car",
    "add_fence",
    "add_hedge",
    "add_kerb",
    "add_pole",
    "add_sign",
    "add_tree",
    "car_body",
    "CAR_LENGTH_M",
    "CAR_WIDTH_M",
]

CAR_LENGTH_M = 4.6
CAR_WIDTH_M = 1.85

#: A building's walls: dense diffuse samples, a specular lobe, opaque.
BUILDING_WALL = Surface(rcs_per_m=0.3, spacing_m=0.1, specular=10.0, roughness_m=0.02)
#: A glass front: a brighter specular lobe and a multipath mirror.
GLASS_FRONT = replace(BUILDING_WALL, specular=25.0, mirror=0.2)
#: A mesh fence: faint, two-sided, see-through.
FENCE_MESH = Surface(
    rcs_per_m=0.05, spacing_m=0.1, specular=3.0, roughness_m=0.02, opaque=False, two_sided=True
)
#: A car's metal sides (the front and back also give 2r ghosts: see :func:`car_body`).
CAR_BODY = Surface(rcs_per_m=1.0, spacing_m=0.08, specular=20.0, roughness_m=0.01)
#: A free-standing tree's crown.
CROWN_LEAVES = Leaves(density_per_m2=20.0, rcs_m2=0.01)
#: A hedge's outer skin (or a wall of trees).
HEDGE_LEAVES = Leaves(density_per_m2=25.0, rcs_m2=0.01)


def _polygon_sides(
    vertices: NDArray[np.float64],
) -> list[tuple[NDArray[np.float64], NDArray[np.float64], int]]:
    """Edges ``(p0, p1, normal_side)`` with the normal pointing out of the polygon."""
    c = vertices.mean(axis=0)
    out = []
    for i in range(vertices.shape[0]):
        a, b = vertices[i], vertices[(i + 1) % vertices.shape[0]]
        d = b - a
        right = np.array([-d[1], d[0]])  # +1 side of WorldBuilder.add_surface
        side = 1 if float(right @ (0.5 * (a + b) - c)) > 0 else -1
        out.append((a, b, side))
    return out


def add_building(b: WorldBuilder, vertices: ArrayLike, *, walls: Surface = BUILDING_WALL) -> None:
    """A building: one-sided walls along a convex or rectangular outline."""
    v = np.asarray(vertices, dtype=np.float64)
    for a, c, side in _polygon_sides(v):
        b.add_surface(a, c, walls, normal_side=side)


def add_pole(b: WorldBuilder, xy: ArrayLike, *, rcs_m2: float = 5.0) -> None:
    """A lamp post, telegraph pole or bollard: one isotropic scatterer."""
    b.add_points(np.asarray(xy, dtype=np.float64)[None, :], rcs_m2)


def add_sign(b: WorldBuilder, xy: ArrayLike, facing: ArrayLike, *, width_m: float = 0.8) -> None:
    """A road sign: a flat plate facing direction ``facing`` (unit vector)."""
    f = np.asarray(facing, dtype=np.float64)
    f = f / np.hypot(*f)
    t = np.array([-f[1], f[0]])
    c = np.asarray(xy, dtype=np.float64)
    # 1 m² of diffuse return whatever the width, a strong specular lobe, see-through.
    plate = Surface(
        rcs_per_m=1.0 / width_m, spacing_m=0.1, specular=30.0, roughness_m=0.0, opaque=False
    )
    b.add_surface(
        c - 0.5 * width_m * t,
        c + 0.5 * width_m * t,
        plate,
        normal_side=1 if float(np.array([-t[1], t[0]]) @ f) > 0 else -1,
    )


def add_tree(
    b: WorldBuilder,
    xy: ArrayLike,
    *,
    crown_radius_m: float = 3.0,
    trunk_rcs_m2: float = 3.0,
    leaves: Leaves = CROWN_LEAVES,
) -> None:
    """A free-standing tree: an opaque trunk and a foliage crown around it."""
    c = np.asarray(xy, dtype=np.float64)
    b.add_points(c[None, :], trunk_rcs_m2)
    h = 0.2
    sq = c + np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
    for i in range(4):
        b.add_segment(sq[i], sq[(i + 1) % 4])
    ang = np.linspace(0.0, 2 * np.pi, 12, endpoint=False) + b.rng.uniform(0, 2 * np.pi)
    rad = crown_radius_m * b.rng.uniform(0.85, 1.0, ang.size)
    poly = c + np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1)
    b.add_polygon_foliage(poly, leaves)


def add_hedge(
    b: WorldBuilder,
    path: RoadPath,
    s_start: float,
    s_end: float,
    *,
    face_offset_m: float,
    depth_m: float,
    leaves: Leaves = HEDGE_LEAVES,
    skin_m: float = 2.5,
    piece_m: float = 10.0,
) -> None:
    """A continuous hedge (or wall of trees) alongside ``path``.

    The hedge's inner face runs at lateral offset ``face_offset_m`` (negative: left)
    and it extends ``depth_m`` further away from the road. Its foliage volume is a chain
    of convex quads of ``piece_m`` metres (shared edges cancel in the attenuation);
    leaves are drawn afresh every scan in the outer ``skin_m`` (deeper ones are never
    seen). There is nothing along it that repeats or stands out: a straight hedge
    looks the same wherever the car is.
    """
    side = 1.0 if face_offset_m >= 0 else -1.0
    d_in = face_offset_m
    d_out = face_offset_m + side * depth_m
    d_skin = face_offset_m + side * min(skin_m, depth_m)
    edges = np.arange(s_start, s_end + 1e-9, piece_m)
    if edges[-1] < s_end:
        edges = np.append(edges, s_end)
    for s0, s1 in zip(edges[:-1], edges[1:], strict=True):

        def quad(d_a: float, d_b: float, s0: float = s0, s1: float = s1) -> NDArray[np.float64]:
            return np.array(
                [
                    path.offset_pose(s0, d_a)[:2],
                    path.offset_pose(s1, d_a)[:2],
                    path.offset_pose(s1, d_b)[:2],
                    path.offset_pose(s0, d_b)[:2],
                ]
            )

        b.add_foliage_volume(quad(d_in, d_out))
        b.add_leaves(quad(d_in, d_skin), leaves)


def add_kerb(
    b: WorldBuilder,
    p0: ArrayLike,
    p1: ArrayLike,
    *,
    facing: ArrayLike,
    rng: np.random.Generator,
    rcs_per_m: float = 0.01,
    spacing_m: float = 0.15,
    to_world: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
    keep: Callable[[NDArray[np.float64]], bool] | None = None,
) -> bool:
    """A straight kerb from ``p0`` to ``p1``: a faint line of diffuse samples facing the road.

    One sample per ``spacing_m`` (jittered uniformly within its slot) with exponential
    RCS of mean ``rcs_per_m · spacing_m``, no specular lobe, not opaque.

    Args:
        b: the builder (it draws the samples' phases).
        p0: start of the kerb line (m, in the frame of ``to_world``).
        p1: its end.
        facing: unit normal (world frame) pointing from the kerb towards the road.
        rng: the generator of the sample positions and RCS — a street's own, so a
            street looks the same however much else is generated around it.
        rcs_per_m: mean RCS per metre of kerb (m²/m).
        spacing_m: distance between samples (m).
        to_world: maps ``(N, 2)`` points of the frame of ``p0``/``p1`` to the world
            (identity when ``None``).
        keep: called with every ~20th sample point (frame of ``p0``); when it returns
            False the kerb is left out (and no RCS is drawn).

    Returns:
        Whether the kerb was added.
    """
    a = np.asarray(p0, dtype=np.float64)
    e = np.asarray(p1, dtype=np.float64)
    m = int(float(np.hypot(*(e - a))) / spacing_m)
    t = (np.arange(m) + rng.uniform(0, 1, m)) / max(m, 1)
    pts = a[None, :] + t[:, None] * (e - a)[None, :]
    if keep is not None and not keep(pts[:: max(1, m // 20)]):
        return False
    b.add_points(
        pts if to_world is None else to_world(pts),
        rcs_per_m * spacing_m * rng.exponential(1.0, m),
        normal=np.asarray(facing, dtype=np.float64),
        specular=0.0,
    )
    return True


def add_fence(
    b: WorldBuilder,
    p0: ArrayLike,
    p1: ArrayLike,
    *,
    post_spacing_m: float = 2.5,
    post_rcs_m2: float = 1.0,
) -> None:
    """A mesh fence: a faint two-sided surface with regularly spaced posts."""
    a = np.asarray(p0, dtype=np.float64)
    c = np.asarray(p1, dtype=np.float64)
    b.add_surface(a, c, FENCE_MESH)
    length = float(np.hypot(*(c - a)))
    k = max(1, int(length / post_spacing_m))
    u = np.linspace(0.0, 1.0, k + 1)
    b.add_points(a[None, :] + u[:, None] * (c - a)[None, :], post_rcs_m2)


def _car_parts(b: WorldBuilder, pose: ArrayLike) -> None:
    x, y, psi = (float(v) for v in np.asarray(pose, dtype=np.float64))
    c, s = np.cos(psi), np.sin(psi)
    hl, hw = 0.5 * CAR_LENGTH_M, 0.5 * CAR_WIDTH_M
    local = np.array([[hl, -hw], [hl, hw], [-hl, hw], [-hl, -hw]])
    corners = np.stack(
        [x + c * local[:, 0] - s * local[:, 1], y + s * local[:, 0] + c * local[:, 1]], axis=1
    )
    for i, (a, e, side) in enumerate(_polygon_sides(corners)):
        front_or_back = i in (0, 2)  # edges 0 (front) and 2 (back) are across the car
        b.add_surface(a, e, replace(CAR_BODY, ghost_2r=front_or_back), normal_side=side)
    # Corners (dihedrals, lamps) and wheel arches are the brightest points of a car.
    b.add_points(corners * 0.97 + 0.03 * np.array([x, y]), 5.0, ghost_2r=False)
    wl = np.array([[1.4, -0.92], [1.4, 0.92], [-1.4, 0.92], [-1.4, -0.92]])
    wheels = np.stack([x + c * wl[:, 0] - s * wl[:, 1], y + s * wl[:, 0] + c * wl[:, 1]], axis=1)
    b.add_points(wheels, 1.0)


def add_car(b: WorldBuilder, pose: ArrayLike) -> None:
    """A parked car at world pose ``(x, y, ψ)`` (its centre, heading along its length)."""
    _car_parts(b, pose)


def car_body(rng: np.random.Generator) -> tuple[Scatterers, Segments]:
    """A car's scatterers and outline in its own body frame (x forward, y right)."""
    bb = WorldBuilder(rng)
    _car_parts(bb, (0.0, 0.0, 0.0))
    return bb.scatterers(), bb.segments()
