"""Assembling a world piece by piece: :class:`WorldBuilder` and multipath ghosts."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.errors import SimulationError
from fusionodom.sim.scatterers import (
    SOLID,
    FoliageEdges,
    FoliageMedium,
    Scatterers,
    Segments,
)
from fusionodom.sim.world import World

__all__ = ["Leaves", "Surface", "WorldBuilder", "mirror_ghosts"]


@dataclass(frozen=True, kw_only=True)
class Surface:
    """How an extended surface returns radar: what :meth:`WorldBuilder.add_surface` samples.

    The scenery's surfaces (building walls, signs, fences, car bodies, kerbs) are named
    instances in :mod:`fusionodom.sim.scenery`; ``dataclasses.replace`` makes a variant.

    Attributes:
        rcs_per_m: mean diffuse RCS per metre of surface at normal incidence (m²/m).
        spacing_m: distance between samples (m); well below the range resolution.
        specular: specular lobe peak relative to the diffuse return.
        roughness_m: random displacement of the samples along the normal (m).
        opaque: also an opaque segment (it hides what is behind it).
        two_sided: returns from both faces (fences, free-standing walls).
        mirror: power reflectivity for multipath ghosts (0 for none).
        ghost_2r: a metal face that also gives a double-bounce ghost at 2r.
    """

    rcs_per_m: float
    spacing_m: float = 0.06
    specular: float = 10.0
    roughness_m: float = 0.01
    opaque: bool = True
    two_sided: bool = False
    mirror: float = 0.0
    ghost_2r: bool = False


@dataclass(frozen=True, kw_only=True)
class Leaves:
    """Foliage scatterers, drawn afresh every scan: what :meth:`WorldBuilder.add_leaves` adds.

    Attributes:
        density_per_m2: mean number of scatterers per square metre.
        rcs_m2: mean RCS of one scatterer (m²).
    """

    density_per_m2: float
    rcs_m2: float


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
        # The image keeps the target's surface properties and phase, not its segment.
        parts.append(
            replace(
                sub,
                xy=img,
                rcs=(sub.rcs * rho * rho).astype(np.float32),
                normal=nrm_img.astype(np.float32),
                segment=np.full(idx.size, -1, np.int32),
                ghost_2r=np.zeros(idx.size, bool),
                mirror=np.full(idx.size, m, np.int32),
            )
        )
    return Scatterers.concat(parts)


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
        surface: Surface,
        *,
        normal_side: int = 1,
        facing: ArrayLike | None = None,
    ) -> int:
        """Sample an extended surface between ``p0`` and ``p1`` densely.

        Scatterers are ``surface.spacing_m`` apart, jittered by ``surface.roughness_m``
        along the normal and with Rayleigh-distributed amplitudes (mean RCS
        ``rcs_per_m · spacing_m``), so the surface returns a speckled,
        incidence-dependent echo.

        Args:
            p0: first end (world, m).
            p1: second end (world, m).
            surface: its radar properties.
            normal_side: +1 for the normal to the right of ``p0 → p1`` (seen from
                above, y right), −1 for the left.
            facing: a point the returning face looks towards (overrides
                ``normal_side``); e.g. the road for a building front.

        Returns:
            The opaque segment's index (``surface.opaque``), or −1.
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
        seg = self.add_segment(a, b, mirror=surface.mirror) if surface.opaque else -1
        n = max(1, int(np.ceil(length / surface.spacing_m)))
        u = (np.arange(n) + self.rng.uniform(0.0, 1.0, n)) / n
        xy = (
            a[None, :]
            + u[:, None] * d[None, :]
            + self.rng.normal(0.0, surface.roughness_m, n)[:, None] * n_hat[None, :]
        )
        # Rayleigh amplitude → exponential RCS with the requested mean.
        rcs = surface.rcs_per_m * (length / n) * self.rng.exponential(1.0, n)
        self.add_points(
            xy,
            rcs,
            normal=n_hat,
            two_sided=surface.two_sided,
            specular=surface.specular,
            segment=seg,
            ghost_2r=surface.ghost_2r,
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

    def add_leaves(self, vertices: ArrayLike, leaves: Leaves) -> None:
        """Leaf scatterers in a convex polygon, drawn afresh every scan.

        Args:
            vertices: ``(K, 2)`` corners in order (world, m).
            leaves: their density and RCS.
        """
        v = np.asarray(vertices, dtype=np.float64)
        if v.ndim != 2 or v.shape[0] < 3:
            raise SimulationError("a leaf region needs at least 3 vertices")
        k = v.shape[0] - 2
        tri = np.stack([np.repeat(v[:1], k, axis=0), v[1:-1], v[2:]], axis=1)  # a fan
        self._tri.append(tri)
        self._tri_density.append(np.full(k, float(leaves.density_per_m2)))
        self._tri_rcs.append(np.full(k, float(leaves.rcs_m2)))

    def add_polygon_foliage(self, vertices: ArrayLike, leaves: Leaves) -> None:
        """A convex foliage volume (a tree crown) that attenuates and scatters throughout."""
        self.add_foliage_volume(vertices)
        self.add_leaves(vertices, leaves)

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
        return World(
            scatterers=sc,
            segments=seg,
            foliage=self.foliage(),
            leaves=self.leaves(),
            foliage_loss_db_per_m=float(foliage_loss_db_per_m),
        )
