"""What a simulated world is made of: point scatterers, opaque segments and foliage.

* **Scatterers** (:class:`Scatterers`) are the things that return energy: samples of
  extended surfaces (walls, fences, kerbs, car bodies) spaced a few centimetres apart,
  point-like objects (poles, signs, trunks) and foliage volume elements. Each has a
  peak radar cross-section ``σ`` (m²) and an incidence law: surface scatterers return
  ``σ · (cos^p θ + k_s · exp(−θ² / (2 θ_s²)))`` where ``θ`` is the angle between the
  line of sight and the surface normal (diffuse part plus a specular lobe); isotropic
  ones return ``σ`` from every side.
* **Opaque segments** (:class:`Segments`) shadow everything behind them (walls, car
  bodies, trunks). Those marked as mirrors also create multipath ghosts.
* **Foliage** is a random medium. Its volumes (convex polygons, stored as their edges,
  :class:`FoliageEdges`) attenuate what lies inside and behind them, and their outer
  skin (:class:`FoliageMedium`, triangles) is filled *afresh every scan* with a Poisson
  field of leaf scatterers (density ``ρ`` per m², exponential RCS, uniform phase): at
  77 GHz (λ ≈ 4 mm) any wind re-arranges the dominant leaves between scans, so foliage
  keeps its mean return but its speckle and texture decorrelate completely from scan
  to scan.

Positions are in metres in the world frame of ``docs/conventions.md`` (x, y, y to the
right of x) or, for an agent's parts, in its body frame.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

__all__ = ["FOLIAGE", "SOLID", "FoliageEdges", "FoliageMedium", "Scatterers", "Segments"]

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
        return cls(**{f: np.concatenate([getattr(p, f) for p in parts], axis=0) for f in _FIELDS})

    def take(self, idx: NDArray[np.intp]) -> Scatterers:
        """The subset ``idx``."""
        return Scatterers(**{f: getattr(self, f)[idx] for f in _FIELDS})


#: The per-scatterer arrays, in declaration order.
_FIELDS = tuple(f.name for f in fields(Scatterers))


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
