"""The simulated world: its static part, the moving agents and the scene they make.

Everything is 2-D (the radar scans a horizontal fan) in the world frame of
``docs/conventions.md`` (x, y in metres, y to the right of x, angles clockwise). What
the world is made of — scatterers, opaque segments, foliage — is in
:mod:`fusionodom.sim.scatterers`; :class:`~fusionodom.sim.builder.WorldBuilder`
assembles a :class:`World` piece by piece.

* :class:`World` holds the static scatterers, segments and foliage, indexed so each
  scan looks only at what is within range.
* **Agents** (:class:`Agent`) carry their own scatterers and segments in their body
  frame and move along a :class:`~fusionodom.sim.motion.VehicleMotion`.
* A :class:`Scene` is a world, the ego trajectory, the agents and the ground clutter.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.errors import SimulationError
from fusionodom.sim.motion import VehicleMotion
from fusionodom.sim.scatterers import FoliageEdges, FoliageMedium, Scatterers, Segments

__all__ = ["Agent", "ClutterZone", "Scene", "World"]


@dataclass(frozen=True, eq=False)
class Agent:
    """A moving object (a car) with its own trajectory.

    Attributes:
        name: what it is, for messages and plots (``"chase"``, ``"oncoming"``, …).
        trajectory: how its body frame moves.
        scatterers: its scatterers in its body frame (x forward, y right).
        segments: its opaque outline in its body frame.
        radius_m: distance from its origin to its farthest point (for culling).
        active_from_s: it is on the road from this time (s since the route start) …
        active_until_s: … until this time; outside the window it does not exist.
    """

    name: str
    trajectory: VehicleMotion
    scatterers: Scatterers
    segments: Segments
    radius_m: float
    active_from_s: float = -np.inf
    active_until_s: float = np.inf

    def active(self, t_s: float) -> bool:
        """Whether the agent exists at time ``t_s``."""
        return self.active_from_s <= t_s <= self.active_until_s


@dataclass(frozen=True, eq=False)
class ClutterZone:
    """Ground-clutter level over a stretch of the ego path.

    Attributes:
        s_start: arc length where the zone starts (m); it lasts until the next zone.
        cnr_db_at_10m: mean clutter-to-noise ratio of one range bin at 10 m (dB);
            the clutter power falls as ``r⁻²`` (grazing angle and spreading, after the
            receiver's range compensation).
    """

    s_start: float
    cnr_db_at_10m: float


@dataclass(frozen=True, eq=False)
class _Discs:
    """Bounding discs of a set of items (segments, foliage edges or leaf triangles).

    Attributes:
        centre: ``(M, 2)`` disc centres (m).
        half: ``(M,)`` disc radii (m): how far the item reaches from its centre.
    """

    centre: NDArray[np.float64]
    half: NDArray[np.float64]

    @classmethod
    def of_segments(cls, p0: NDArray[np.float64], p1: NDArray[np.float64]) -> _Discs:
        """Mid-points and half lengths of segments ``p0 → p1``."""
        half = 0.5 * np.hypot(*(p1 - p0).T) if p0.shape[0] else np.zeros(0)
        return cls(centre=0.5 * (p0 + p1), half=half)

    @classmethod
    def of_triangles(cls, tri: NDArray[np.float64]) -> _Discs:
        """Centroids of ``(T, 3, 2)`` triangles and the distance to their farthest corner."""
        mid = tri.mean(axis=1)
        half = np.max(
            np.hypot(tri[:, :, 0] - mid[:, None, 0], tri[:, :, 1] - mid[:, None, 1]),
            axis=1,
            initial=0.0,
        )
        return cls(centre=mid, half=half)

    def near(self, c: ArrayLike, radius: float) -> NDArray[np.intp]:
        """Indices of the items that may reach the disc of ``radius`` about ``c``."""
        if self.half.size == 0:
            return np.zeros(0, np.intp)
        q = np.asarray(c, dtype=np.float64)[:2]
        d = np.hypot(self.centre[:, 0] - q[0], self.centre[:, 1] - q[1])
        return np.flatnonzero(d <= radius + self.half)


@dataclass(frozen=True, eq=False)
class _RangeIndex:
    """What :class:`World` precomputes for its range queries.

    Attributes:
        tile_keys: sorted keys of the tiles that hold scatterers.
        tile_start: ``(K + 1,)`` first scatterer of each tile (and the total count).
        segments: bounding discs of the opaque segments.
        foliage: bounding discs of the foliage edges.
        leaves: bounding discs of the leaf triangles.
    """

    tile_keys: NDArray[np.int64]
    tile_start: NDArray[np.int64]
    segments: _Discs
    foliage: _Discs
    leaves: _Discs


def _tile_key(ix: NDArray[np.int64], iy: NDArray[np.int64]) -> NDArray[np.int64]:
    """One int64 per tile (x and y tile indices within ±2²⁰ tiles)."""
    return (ix + (1 << 20)) * (1 << 21) + (iy + (1 << 20))


@dataclass(frozen=True, eq=False)
class World:
    """The static part of a scene, indexed for range queries.

    Constructing one sorts ``scatterers`` by tile (``self.scatterers`` holds them in
    that order) and precomputes the bounding discs of segments, foliage edges and leaf
    triangles, so each scan looks only at what is within range. Scatterers are found
    by a tile index rather than a k-d tree: a range query returns whole tiles in tile
    order, a fixed order that every simulated log's floating-point sums depend on.

    Attributes:
        scatterers: every static scatterer (sorted by tile after construction).
        segments: opaque segments (static).
        foliage: foliage polygon edges (attenuation).
        leaves: where foliage scatters (sampled afresh every scan).
        foliage_loss_db_per_m: one-way attenuation inside foliage (dB/m).
        tile_m: tile size of the index (m).

    Raises:
        SimulationError: a non-positive ``tile_m``.
    """

    scatterers: Scatterers
    segments: Segments
    foliage: FoliageEdges
    leaves: FoliageMedium | None = None
    foliage_loss_db_per_m: float = 3.0
    tile_m: float = 32.0
    _index: _RangeIndex = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not self.tile_m > 0:
            raise SimulationError(f"World: tile_m must be positive, got {self.tile_m}")
        xy = self.scatterers.xy
        tid = _tile_key(
            np.floor(xy[:, 0] / self.tile_m).astype(np.int64),
            np.floor(xy[:, 1] / self.tile_m).astype(np.int64),
        )
        order = np.argsort(tid, kind="stable")
        tid = tid[order]
        keys, start = np.unique(tid, return_index=True)
        tri = self.leaves.triangles if self.leaves is not None else np.zeros((0, 3, 2))
        object.__setattr__(self, "scatterers", self.scatterers.take(order))
        object.__setattr__(
            self,
            "_index",
            _RangeIndex(
                tile_keys=keys.astype(np.int64),
                tile_start=np.concatenate([start, [tid.size]]).astype(np.int64),
                segments=_Discs.of_segments(self.segments.p0, self.segments.p1),
                foliage=_Discs.of_segments(self.foliage.p0, self.foliage.p1),
                leaves=_Discs.of_triangles(tri),
            ),
        )

    def query(self, centre: ArrayLike, radius: float) -> NDArray[np.intp]:
        """Indices of static scatterers in the tiles touching a disc (a superset)."""
        cx, cy = (float(v) for v in np.asarray(centre, dtype=np.float64)[:2])
        t = self.tile_m
        index = self._index
        ix = np.arange(int(np.floor((cx - radius) / t)), int(np.floor((cx + radius) / t)) + 1)
        iy = np.arange(int(np.floor((cy - radius) / t)), int(np.floor((cy + radius) / t)) + 1)
        if index.tile_keys.size == 0:
            return np.zeros(0, np.intp)
        # Only tiles whose square comes within the radius of the centre.
        gx = np.clip(cx, ix * t, (ix + 1) * t) - cx
        gy = np.clip(cy, iy * t, (iy + 1) * t) - cy
        near = gx[:, None] ** 2 + gy[None, :] ** 2 <= radius * radius
        keys = _tile_key(np.repeat(ix, iy.size), np.tile(iy, ix.size))[near.ravel()]
        pos = np.minimum(np.searchsorted(index.tile_keys, keys), index.tile_keys.size - 1)
        hit = index.tile_keys[pos] == keys
        if not np.any(hit):
            return np.zeros(0, np.intp)
        starts = index.tile_start[pos[hit]]
        ends = index.tile_start[pos[hit] + 1]
        lengths = ends - starts
        # Concatenated aranges [start, end) without a Python loop.
        offs = np.repeat(starts - np.concatenate([[0], np.cumsum(lengths)[:-1]]), lengths)
        return (np.arange(int(lengths.sum())) + offs).astype(np.intp)

    def segments_near(self, centre: ArrayLike, radius: float) -> NDArray[np.intp]:
        """Indices of opaque segments that may come within ``radius`` of ``centre``."""
        return self._index.segments.near(centre, radius)

    def leaves_near(self, centre: ArrayLike, radius: float) -> NDArray[np.intp]:
        """Indices of leaf triangles that may come within ``radius`` of ``centre``."""
        return self._index.leaves.near(centre, radius)

    def foliage_near(self, centre: ArrayLike, radius: float) -> NDArray[np.intp]:
        """Indices of foliage edges that may come within ``radius`` of ``centre``."""
        return self._index.foliage.near(centre, radius)


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything a simulation needs: the world, the ego motion and the agents.

    Attributes:
        name: route name (or a test's label).
        world: the static world.
        ego: the sensor's trajectory (the radar sits at the body origin).
        agents: moving objects.
        clutter: ground-clutter zones along the ego path, ordered by ``s_start``.
        duration_s: how long the drive lasts (s); scans end at or before it.
        sections: ``(s_start, kind)`` pairs describing the route (for documentation).
    """

    name: str
    world: World
    ego: VehicleMotion
    agents: tuple[Agent, ...] = ()
    clutter: tuple[ClutterZone, ...] = (ClutterZone(s_start=-np.inf, cnr_db_at_10m=10.0),)
    duration_s: float = 10.0
    sections: tuple[tuple[float, str], ...] = ()

    def clutter_at(self, s: float) -> float:
        """Clutter-to-noise ratio at 10 m (dB) in force at ego arc length ``s``."""
        level = self.clutter[0].cnr_db_at_10m
        for z in self.clutter:
            if s >= z.s_start:
                level = z.cnr_db_at_10m
        return level
