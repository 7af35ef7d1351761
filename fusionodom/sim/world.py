"""The simulated world: reflectors, opaque surfaces, foliage volumes and moving agents.

Everything is 2-D (the radar scans a horizontal fan) in the world frame of
``docs/conventions.md`` (x, y in metres, y to the right of x, angles clockwise).

* **Scatterers** (:class:`Scatterers`) are the things that return energy: samples of
  extended surfaces (walls, fences, kerbs, car bodies) spaced a few centimetres apart,
  point-like objects (poles, signs, trunks) and foliage volume elements. Each has a
  peak radar cross-section ``σ`` (m²) and an incidence law: surface scatterers return
  ``σ · (cos^p θ + k_s · exp(−θ² / (2 θ_s²)))`` where ``θ`` is the angle between the
  line of sight and the surface normal (diffuse part plus a specular lobe); isotropic
  ones return ``σ`` from every side.
* **Opaque segments** (``Segments``) shadow everything behind them (walls, car bodies,
  trunks). Those marked as mirrors also create multipath ghosts.
* **Foliage** is a random medium. Its volumes (convex polygons, stored as their
  edges) attenuate what lies inside and behind them by ``foliage_loss_db_per_m`` one
  way, and their outer skin (:class:`FoliageMedium`, triangles) is filled *afresh every
  scan* with a Poisson field of leaf scatterers (density ``ρ`` per m², exponential
  RCS, uniform phase): at 77 GHz (λ ≈ 4 mm) any wind re-arranges the dominant leaves
  between scans, so foliage keeps its mean return but its speckle and texture
  decorrelate completely from scan to scan. Trunks and branches are ordinary, fixed
  scatterers.
* **Agents** (:class:`Agent`) carry their own scatterers and segments in their body
  frame and move along a :class:`~fusionodom.sim.trajectory.Trajectory`.

:class:`WorldBuilder` assembles a world piece by piece; :func:`build_world` freezes it
with a tile index so each scan looks only at what is within range.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.errors import SimulationError
from fusionodom.sim.trajectory import Trajectory

__all__ = [
    "Scatterers",
    "Segments",
    "FoliageEdges",
    "FoliageMedium",
    "Agent",
    "World",
    "WorldBuilder",
    "Scene",
    "ClutterZone",
    "mirror_ghosts",
]

#: Material classes (for the per-scan behaviour of a scatterer).
SOLID = 0  # static in time
FOLIAGE = 1  # leaves: drawn afresh every scan from a FoliageMedium


@dataclass(frozen=True, eq=False)
class Scatterers:
    """A set of point scatterers.

    Attributes:
        xy: ``(N, 2)`` positions (m), in the world or an agent's body frame.
        rcs: ``(N,)`` peak radar cross-section (m²).
        normal: ``(N, 2)`` unit surface normal; ``(0, 0)`` for isotropic scatterers.
        two_sided: ``(N,)`` whether the surface returns from both sides (fences,
            free-standing walls) or only from the normal's side (building faces).
        specular: ``(N,)`` specular lobe peak relative to the diffuse part (``k_s``).
        phase: ``(N,)`` fixed phase offset (rad) of each scatterer's reflection.
        material: ``(N,)`` :data:`SOLID` or :data:`FOLIAGE`.
        segment: ``(N,)`` index of the opaque segment the scatterer lies on, or −1;
            a surface never hides its own scatterers.
        ghost_2r: ``(N,)`` flat metal faces that also return a double-bounce ghost via
            the ego vehicle at twice the range.
        mirror: ``(N,)`` for mirror ghosts, the index of the mirror segment the ghost
            is seen through (−1 for real scatterers).
    """

    xy: NDArray[np.float64]
    rcs: NDArray[np.float32]
    normal: NDArray[np.float32]
    two_sided: NDArray[np.bool_]
    specular: NDArray[np.float32]
    phase: NDArray[np.float32]
    material: NDArray[np.int8]
    segment: NDArray[np.int32]
    ghost_2r: NDArray[np.bool_]
    mirror: NDArray[np.int32]

    def __len__(self) -> int:
        return int(self.rcs.size)

    @classmethod
    def empty(cls) -> Scatterers:
        """No scatterers."""
        return cls.concat([])

    @classmethod
    def concat(cls, parts: list[Scatterers]) -> Scatterers:
        """Concatenate sets (segment/mirror indices must already be global)."""
        if not parts:
            return cls(
                xy=np.zeros((0, 2)),
                rcs=np.zeros(0, np.float32),
                normal=np.zeros((0, 2), np.float32),
                two_sided=np.zeros(0, bool),
                specular=np.zeros(0, np.float32),
                phase=np.zeros(0, np.float32),
                material=np.zeros(0, np.int8),
                segment=np.zeros(0, np.int32),
                ghost_2r=np.zeros(0, bool),
                mirror=np.zeros(0, np.int32),
            )
        return cls(
            **{
                f: np.concatenate([getattr(p, f) for p in parts], axis=0)
                for f in (
                    "xy",
                    "rcs",
                    "normal",
                    "two_sided",
                    "specular",
                    "phase",
                    "material",
                    "segment",
                    "ghost_2r",
                    "mirror",
                )
            }
        )

    def take(self, idx: NDArray[np.intp]) -> Scatterers:
        """The subset ``idx``."""
        return Scatterers(
            **{
                f: getattr(self, f)[idx]
                for f in (
                    "xy",
                    "rcs",
                    "normal",
                    "two_sided",
                    "specular",
                    "phase",
                    "material",
                    "segment",
                    "ghost_2r",
                    "mirror",
                )
            }
        )


@dataclass(frozen=True, eq=False)
class Segments:
    """Opaque line segments.

    Attributes:
        p0: ``(M, 2)`` first end points (m).
        p1: ``(M, 2)`` second end points (m).
        mirror: ``(M,)`` power reflectivity for multipath (0 = not a mirror).
    """

    p0: NDArray[np.float64]
    p1: NDArray[np.float64]
    mirror: NDArray[np.float32]

    def __len__(self) -> int:
        return int(self.mirror.size)


@dataclass(frozen=True, eq=False)
class FoliageEdges:
    """Edges of convex foliage polygons.

    Attributes:
        p0: ``(E, 2)`` edge start points (m).
        p1: ``(E, 2)`` edge end points (m).
        outward: ``(E, 2)`` unit outward normals: a ray whose direction has a negative
            dot product with it enters the polygon through that edge.
    """

    p0: NDArray[np.float64]
    p1: NDArray[np.float64]
    outward: NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.p0.shape[0])


@dataclass(frozen=True, eq=False)
class FoliageMedium:
    """Where leaves scatter: triangles filled with a fresh Poisson field every scan.

    Attributes:
        triangles: ``(T, 3, 2)`` corners (world, m).
        density: ``(T,)`` scatterers per square metre.
        rcs: ``(T,)`` mean RCS of one scatterer (m²); each draw is exponential.
    """

    triangles: NDArray[np.float64]
    density: NDArray[np.float64]
    rcs: NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.density.size)

    @cached_property
    def _edges(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        t = self.triangles
        return t[:, 0], t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]

    @cached_property
    def areas(self) -> NDArray[np.float64]:
        """``(T,)`` triangle areas (m²)."""
        a, b, c = self.triangles[:, 0], self.triangles[:, 1], self.triangles[:, 2]
        return 0.5 * np.abs(
            (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
        )

    def sample(self, idx: NDArray[np.intp], rng: np.random.Generator) -> Scatterers:
        """One realisation of the leaves in triangles ``idx``.

        Counts are Poisson with mean ``ρ · area``; points are uniform in each triangle
        (``a + (b − a)·u + (c − a)·v``, folding ``u + v > 1`` back inside).
        """
        if idx.size == 0:
            return Scatterers.empty()
        counts = rng.poisson(self.density[idx] * self.areas[idx])
        tri = np.repeat(idx, counts)
        n = tri.size
        if n == 0:
            return Scatterers.empty()
        uv = rng.random((2, n), dtype=np.float32)
        flip = uv.sum(axis=0) > 1.0
        uv[:, flip] = 1.0 - uv[:, flip]
        a, e1, e2 = self._edges
        xy = a[tri] + e1[tri] * uv[0][:, None] + e2[tri] * uv[1][:, None]
        return Scatterers(
            xy=xy,
            rcs=self.rcs[tri].astype(np.float32) * rng.standard_exponential(n, dtype=np.float32),
            normal=np.zeros((n, 2), np.float32),
            two_sided=np.zeros(n, bool),
            specular=np.zeros(n, np.float32),
            phase=rng.random(n, dtype=np.float32) * np.float32(2 * np.pi),
            material=np.full(n, FOLIAGE, np.int8),
            segment=np.full(n, -1, np.int32),
            ghost_2r=np.zeros(n, bool),
            mirror=np.full(n, -1, np.int32),
        )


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
    trajectory: Trajectory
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
class World:
    """The static part of a scene, with a tile index for range queries.

    Attributes:
        scatterers: every static scatterer, sorted by tile.
        segments: opaque segments (static).
        foliage: foliage polygon edges (attenuation).
        leaves: where foliage scatters (sampled afresh every scan).
        foliage_loss_db_per_m: one-way attenuation inside foliage (dB/m).
        tile_m: tile size of the index (m).
    """

    scatterers: Scatterers
    segments: Segments
    foliage: FoliageEdges
    leaves: FoliageMedium | None = None
    foliage_loss_db_per_m: float = 3.0
    tile_m: float = 32.0
    _tile_keys: NDArray[np.int64] = field(default=None, repr=False)  # type: ignore[assignment]
    _tile_start: NDArray[np.int64] = field(default=None, repr=False)  # type: ignore[assignment]
    _tile_id: NDArray[np.int64] = field(default=None, repr=False)  # type: ignore[assignment]
    _seg_centre: NDArray[np.float64] = field(default=None, repr=False)  # type: ignore[assignment]
    _seg_half: NDArray[np.float64] = field(default=None, repr=False)  # type: ignore[assignment]
    _fol_centre: NDArray[np.float64] = field(default=None, repr=False)  # type: ignore[assignment]
    _fol_half: NDArray[np.float64] = field(default=None, repr=False)  # type: ignore[assignment]

    @staticmethod
    def _key(ix: NDArray[np.int64], iy: NDArray[np.int64]) -> NDArray[np.int64]:
        return (ix + (1 << 20)) * (1 << 21) + (iy + (1 << 20))

    def query(self, centre: ArrayLike, radius: float) -> NDArray[np.intp]:
        """Indices of static scatterers in the tiles touching a disc (a superset)."""
        cx, cy = (float(v) for v in np.asarray(centre, dtype=np.float64)[:2])
        t = self.tile_m
        ix = np.arange(int(np.floor((cx - radius) / t)), int(np.floor((cx + radius) / t)) + 1)
        iy = np.arange(int(np.floor((cy - radius) / t)), int(np.floor((cy + radius) / t)) + 1)
        if self._tile_keys.size == 0:
            return np.zeros(0, np.intp)
        # Only tiles whose square comes within the radius of the centre.
        gx = np.clip(cx, ix * t, (ix + 1) * t) - cx
        gy = np.clip(cy, iy * t, (iy + 1) * t) - cy
        near = gx[:, None] ** 2 + gy[None, :] ** 2 <= radius * radius
        keys = self._key(np.repeat(ix, iy.size), np.tile(iy, ix.size))[near.ravel()]
        pos = np.minimum(np.searchsorted(self._tile_keys, keys), self._tile_keys.size - 1)
        hit = self._tile_keys[pos] == keys
        if not np.any(hit):
            return np.zeros(0, np.intp)
        starts = self._tile_start[pos[hit]]
        ends = self._tile_start[pos[hit] + 1]
        lengths = ends - starts
        # Concatenated aranges [start, end) without a Python loop.
        offs = np.repeat(starts - np.concatenate([[0], np.cumsum(lengths)[:-1]]), lengths)
        return (np.arange(int(lengths.sum())) + offs).astype(np.intp)

    def segments_near(self, centre: ArrayLike, radius: float) -> NDArray[np.intp]:
        """Indices of opaque segments that may come within ``radius`` of ``centre``."""
        c = np.asarray(centre, dtype=np.float64)[:2]
        if len(self.segments) == 0:
            return np.zeros(0, np.intp)
        d = np.hypot(self._seg_centre[:, 0] - c[0], self._seg_centre[:, 1] - c[1])
        return np.flatnonzero(d <= radius + self._seg_half)

    def leaves_near(self, centre: ArrayLike, radius: float) -> NDArray[np.intp]:
        """Indices of leaf triangles that may come within ``radius`` of ``centre``."""
        if self.leaves is None or len(self.leaves) == 0:
            return np.zeros(0, np.intp)
        c = np.asarray(centre, dtype=np.float64)[:2]
        t = self.leaves.triangles
        mid = t.mean(axis=1)
        half = np.max(np.hypot(t[:, :, 0] - mid[:, None, 0], t[:, :, 1] - mid[:, None, 1]), axis=1)
        return np.flatnonzero(np.hypot(mid[:, 0] - c[0], mid[:, 1] - c[1]) <= radius + half)

    def foliage_near(self, centre: ArrayLike, radius: float) -> NDArray[np.intp]:
        """Indices of foliage edges that may come within ``radius`` of ``centre``."""
        c = np.asarray(centre, dtype=np.float64)[:2]
        if len(self.foliage) == 0:
            return np.zeros(0, np.intp)
        d = np.hypot(self._fol_centre[:, 0] - c[0], self._fol_centre[:, 1] - c[1])
        return np.flatnonzero(d <= radius + self._fol_half)


def build_world(
    scatterers: Scatterers,
    segments: Segments,
    foliage: FoliageEdges,
    *,
    leaves: FoliageMedium | None = None,
    foliage_loss_db_per_m: float = 3.0,
    tile_m: float = 32.0,
) -> World:
    """Freeze a world: sort scatterers by tile and index segments for range queries."""
    if not tile_m > 0:
        raise SimulationError(f"tile_m must be positive, got {tile_m}")
    ix = np.floor(scatterers.xy[:, 0] / tile_m).astype(np.int64)
    iy = np.floor(scatterers.xy[:, 1] / tile_m).astype(np.int64)
    tid = World._key(ix, iy)
    order = np.argsort(tid, kind="stable")
    sc = scatterers.take(order)
    tid = tid[order]
    keys, start = np.unique(tid, return_index=True)
    start = np.concatenate([start, [tid.size]]).astype(np.int64)
    seg_c = 0.5 * (segments.p0 + segments.p1)
    seg_h = 0.5 * np.hypot(*(segments.p1 - segments.p0).T) if len(segments) else np.zeros(0)
    fol_c = 0.5 * (foliage.p0 + foliage.p1)
    fol_h = 0.5 * np.hypot(*(foliage.p1 - foliage.p0).T) if len(foliage) else np.zeros(0)
    return World(
        scatterers=sc,
        segments=segments,
        foliage=foliage,
        leaves=leaves,
        foliage_loss_db_per_m=float(foliage_loss_db_per_m),
        tile_m=float(tile_m),
        _tile_keys=keys.astype(np.int64),
        _tile_start=start,
        _tile_id=tid,
        _seg_centre=seg_c,
        _seg_half=seg_h,
        _fol_centre=fol_c,
        _fol_half=fol_h,
    )


def mirror_ghosts(
    scatterers: Scatterers,
    segments: Segments,
    *,
    max_distance_m: float = 25.0,
    min_rcs_m2: float = 1.0,
) -> Scatterers:
    """Double-bounce multipath ghosts of strong scatterers in mirror segments.

    The path sensor → wall → target → wall → sensor has the length of the straight
    path to the target's mirror image across the wall's line, and arrives from the
    image's direction, so the ghost is a virtual scatterer at the image with
    ``σ_ghost = ρ² σ`` (``ρ``: the wall's power reflectivity). It is only seen through
    its wall: the renderer shows it where the first surface along the line of sight
    is that mirror segment (which also requires the specular point to lie on it).

    Args:
        scatterers: candidate targets (only those with ``rcs ≥ min_rcs_m2`` are used).
        segments: the opaque segments; those with ``mirror > 0`` reflect.
        max_distance_m: targets farther than this from a wall's line are ignored
            (their ghosts are weak and rarely seen through the wall).
        min_rcs_m2: smallest target RCS worth a ghost.
    """
    mirrors = np.flatnonzero(segments.mirror > 0)
    strong = np.flatnonzero(scatterers.rcs >= min_rcs_m2)
    if mirrors.size == 0 or strong.size == 0:
        return Scatterers.empty()
    parts: list[Scatterers] = []
    for m in mirrors:  # few mirror walls; each is vectorised over targets
        a, b = segments.p0[m], segments.p1[m]
        d = b - a
        length = float(np.hypot(*d))
        if length <= 0:
            continue
        t_hat = d / length
        n_hat = np.array([-t_hat[1], t_hat[0]])
        rel = scatterers.xy[strong] - a
        dist = rel @ n_hat
        along = rel @ t_hat
        keep = (
            (np.abs(dist) > 0.3)
            & (np.abs(dist) <= max_distance_m)
            & (along > -max_distance_m)
            & (along < length + max_distance_m)
        )
        # A target on the wall itself (its own samples) has no separate ghost.
        keep &= scatterers.segment[strong] != m
        if not np.any(keep):
            continue
        idx = strong[keep]
        img = scatterers.xy[idx] - 2.0 * dist[keep][:, None] * n_hat[None, :]
        nrm = scatterers.normal[idx].astype(np.float64)
        nrm_img = nrm - 2.0 * (nrm @ n_hat)[:, None] * n_hat[None, :]
        rho = float(segments.mirror[m])
        sub = scatterers.take(idx)
        parts.append(
            Scatterers(
                xy=img,
                rcs=(sub.rcs * rho * rho).astype(np.float32),
                normal=nrm_img.astype(np.float32),
                two_sided=sub.two_sided,
                specular=sub.specular,
                phase=sub.phase,
                material=sub.material,
                segment=np.full(idx.size, -1, np.int32),
                ghost_2r=np.zeros(idx.size, bool),
                mirror=np.full(idx.size, m, np.int32),
            )
        )
    return Scatterers.concat(parts)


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
    ego: Trajectory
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


class WorldBuilder:
    """Accumulates scatterers, segments and foliage polygons, then builds a :class:`World`.

    Every ``add_*`` method draws its randomness from the builder's generator, so the
    same seed and the same sequence of calls give the same world.

    Args:
        rng: the random generator of this world.
    """

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self._sc: list[Scatterers] = []
        self._p0: list[NDArray[np.float64]] = []
        self._p1: list[NDArray[np.float64]] = []
        self._mirror: list[float] = []
        self._fe: list[tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]] = []
        self._tri: list[NDArray[np.float64]] = []
        self._tri_density: list[NDArray[np.float64]] = []
        self._tri_rcs: list[NDArray[np.float64]] = []

    # ------------------------------------------------------------------ primitives
    def add_points(
        self,
        xy: ArrayLike,
        rcs: ArrayLike,
        *,
        normal: ArrayLike | None = None,
        two_sided: bool = False,
        specular: float = 0.0,
        material: int = SOLID,
        segment: int | NDArray[np.int32] = -1,
        ghost_2r: bool = False,
    ) -> None:
        """Add scatterers; ``normal=None`` makes them isotropic."""
        xy = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        n = xy.shape[0]
        if n == 0:
            return
        rcs = np.broadcast_to(np.asarray(rcs, dtype=np.float32), (n,)).copy()
        nrm = (
            np.zeros((n, 2), np.float32)
            if normal is None
            else np.broadcast_to(np.asarray(normal, dtype=np.float32), (n, 2)).copy()
        )
        self._sc.append(
            Scatterers(
                xy=xy,
                rcs=rcs,
                normal=nrm,
                two_sided=np.full(n, two_sided),
                specular=np.full(n, specular, np.float32),
                phase=self.rng.uniform(0, 2 * np.pi, n).astype(np.float32),
                material=np.full(n, material, np.int8),
                segment=np.broadcast_to(np.asarray(segment, dtype=np.int32), (n,)).copy(),
                ghost_2r=np.full(n, ghost_2r),
                mirror=np.full(n, -1, np.int32),
            )
        )

    def add_segment(self, p0: ArrayLike, p1: ArrayLike, *, mirror: float = 0.0) -> int:
        """Add one opaque segment; returns its index."""
        self._p0.append(np.asarray(p0, dtype=np.float64))
        self._p1.append(np.asarray(p1, dtype=np.float64))
        self._mirror.append(float(mirror))
        return len(self._mirror) - 1

    def add_surface(
        self,
        p0: ArrayLike,
        p1: ArrayLike,
        *,
        rcs_per_m: float,
        spacing_m: float = 0.06,
        normal_side: int = 1,
        facing: ArrayLike | None = None,
        two_sided: bool = False,
        specular: float = 10.0,
        opaque: bool = True,
        mirror: float = 0.0,
        roughness_m: float = 0.01,
        ghost_2r: bool = False,
    ) -> int:
        """Sample an extended surface between ``p0`` and ``p1`` densely.

        Scatterers are ``spacing_m`` apart, jittered by ``roughness_m`` along the normal
        and with Rayleigh-distributed amplitudes (mean RCS ``rcs_per_m · spacing_m``), so
        the surface returns a speckled, incidence-dependent echo.

        Args:
            p0: first end (world, m).
            p1: second end (world, m).
            rcs_per_m: mean diffuse RCS per metre of surface at normal incidence (m²/m).
            spacing_m: distance between samples (m); well below the range resolution.
            normal_side: +1 for the normal to the right of ``p0 → p1`` (seen from
                above, y right), −1 for the left.
            facing: a point the returning face looks towards (overrides
                ``normal_side``); e.g. the road for a building front.
            two_sided: return from both faces (fences, free-standing walls).
            specular: specular lobe peak relative to the diffuse return.
            opaque: also add an opaque segment (returned index, else −1).
            mirror: power reflectivity for multipath ghosts (0 for none).
            roughness_m: random displacement of the samples along the normal (m).
            ghost_2r: metal faces that also give a double-bounce ghost at 2r.

        Returns:
            The opaque segment's index, or −1.
        """
        a = np.asarray(p0, dtype=np.float64)
        b = np.asarray(p1, dtype=np.float64)
        d = b - a
        length = float(np.hypot(*d))
        if length <= 1e-9:
            return -1
        t_hat = d / length
        n_hat = np.array([-t_hat[1], t_hat[0]])
        if facing is not None:
            toward = np.asarray(facing, dtype=np.float64) - 0.5 * (a + b)
            n_hat = n_hat if float(n_hat @ toward) >= 0 else -n_hat
        else:
            n_hat = n_hat * normal_side
        seg = self.add_segment(a, b, mirror=mirror) if opaque else -1
        n = max(1, int(np.ceil(length / spacing_m)))
        u = (np.arange(n) + self.rng.uniform(0.0, 1.0, n)) / n
        xy = (
            a[None, :]
            + u[:, None] * d[None, :]
            + self.rng.normal(0.0, roughness_m, n)[:, None] * n_hat[None, :]
        )
        # Rayleigh amplitude → exponential RCS with the requested mean.
        rcs = rcs_per_m * (length / n) * self.rng.exponential(1.0, n)
        self.add_points(
            xy,
            rcs,
            normal=n_hat,
            two_sided=two_sided,
            specular=specular,
            segment=seg,
            ghost_2r=ghost_2r,
        )
        return seg

    def add_foliage_volume(self, vertices: ArrayLike) -> None:
        """A convex foliage polygon that attenuates what is inside and behind it."""
        v = np.asarray(vertices, dtype=np.float64)
        if v.ndim != 2 or v.shape[0] < 3:
            raise SimulationError("a foliage polygon needs at least 3 vertices")
        c = v.mean(axis=0)
        p0, p1 = v, np.roll(v, -1, axis=0)
        e = p1 - p0
        nrm = np.stack([-e[:, 1], e[:, 0]], axis=1)
        nrm /= np.maximum(np.hypot(nrm[:, 0], nrm[:, 1]), 1e-12)[:, None]
        flip = np.einsum("ij,ij->i", nrm, 0.5 * (p0 + p1) - c) < 0
        nrm[flip] *= -1
        self._fe.append((p0, p1, nrm))

    def add_leaves(self, vertices: ArrayLike, *, density_per_m2: float, rcs_m2: float) -> None:
        """Leaf scatterers in a convex polygon, drawn afresh every scan.

        Args:
            vertices: ``(K, 2)`` corners in order (world, m).
            density_per_m2: mean number of scatterers per square metre.
            rcs_m2: mean RCS of one scatterer (m²).
        """
        v = np.asarray(vertices, dtype=np.float64)
        if v.ndim != 2 or v.shape[0] < 3:
            raise SimulationError("a leaf region needs at least 3 vertices")
        k = v.shape[0] - 2
        tri = np.stack([np.repeat(v[:1], k, axis=0), v[1:-1], v[2:]], axis=1)  # a fan
        self._tri.append(tri)
        self._tri_density.append(np.full(k, float(density_per_m2)))
        self._tri_rcs.append(np.full(k, float(rcs_m2)))

    def add_polygon_foliage(
        self, vertices: ArrayLike, *, density_per_m2: float, rcs_m2: float
    ) -> None:
        """A convex foliage volume (a tree crown) that attenuates and scatters throughout."""
        self.add_foliage_volume(vertices)
        self.add_leaves(vertices, density_per_m2=density_per_m2, rcs_m2=rcs_m2)

    # ------------------------------------------------------------------ freezing
    def scatterers(self) -> Scatterers:
        """All scatterers added so far."""
        return Scatterers.concat(self._sc)

    def segments(self) -> Segments:
        """All opaque segments added so far."""
        if not self._mirror:
            return Segments(
                p0=np.zeros((0, 2)), p1=np.zeros((0, 2)), mirror=np.zeros(0, np.float32)
            )
        return Segments(
            p0=np.stack(self._p0),
            p1=np.stack(self._p1),
            mirror=np.asarray(self._mirror, np.float32),
        )

    def foliage(self) -> FoliageEdges:
        """All foliage polygon edges added so far."""
        if not self._fe:
            return FoliageEdges(p0=np.zeros((0, 2)), p1=np.zeros((0, 2)), outward=np.zeros((0, 2)))
        return FoliageEdges(
            p0=np.concatenate([f[0] for f in self._fe]),
            p1=np.concatenate([f[1] for f in self._fe]),
            outward=np.concatenate([f[2] for f in self._fe]),
        )

    def leaves(self) -> FoliageMedium:
        """All leaf regions added so far."""
        if not self._tri:
            return FoliageMedium(
                triangles=np.zeros((0, 3, 2)), density=np.zeros(0), rcs=np.zeros(0)
            )
        return FoliageMedium(
            triangles=np.concatenate(self._tri),
            density=np.concatenate(self._tri_density),
            rcs=np.concatenate(self._tri_rcs),
        )

    def build(self, *, foliage_loss_db_per_m: float = 3.0, ghosts: bool = True) -> World:
        """Freeze into a :class:`World`, adding static mirror ghosts when ``ghosts``."""
        sc = self.scatterers()
        seg = self.segments()
        if ghosts:
            sc = Scatterers.concat([sc, mirror_ghosts(sc, seg)])
        return build_world(
            sc,
            seg,
            self.foliage(),
            leaves=self.leaves(),
            foliage_loss_db_per_m=foliage_loss_db_per_m,
        )
