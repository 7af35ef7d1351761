"""Occlusion and foliage attenuation for one scan, by ray casting per azimuth cell.

The revolution is split into ``C`` equal azimuth cells. Cell ``c`` (centre azimuth
``α_c``) is looked at when the spinning antenna points at ``α_c``, so its ray starts at
the sensor pose of *that* instant: the buffer is as motion-distorted as the scan.

* **Opaque surfaces.** For every opaque segment that can cross a cell's ray, the
  ray–segment intersection ``o + t e = a + u (b − a)`` (``0 ≤ u ≤ 1``, ``t > 0``) gives a
  range; the buffer keeps the nearest range ``z_c`` and which surface it belongs to.
  A scatterer at range ``r`` in cell ``c`` is visible when ``r ≤ z_c + margin`` or when it
  lies on that nearest surface itself (a surface never hides its own samples).
* **Foliage.** Each ray entering a convex foliage polygon (through an edge whose
  outward normal faces the ray) starts a stretch inside foliage and each exit ends
  one. The depth of foliage in front of range ``r`` is
  ``L(r) = Σ_events slope · max(0, r − t_event)`` (slope +1 entering, −1 leaving),
  evaluated for all queries at once with sorted event keys and prefix sums; the
  two-way power loss is ``10^(−2 · loss_dB_per_m · L / 10)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["OcclusionBuffer", "build_occlusion", "candidate_cells"]

_KEY_SCALE = 1.0e5  # metres per cell in the combined (cell, range) sort key


@dataclass(frozen=True, eq=False)
class OcclusionBuffer:
    """Nearest opaque surface and foliage events per azimuth cell of one scan.

    Attributes:
        cells: number of azimuth cells per revolution.
        z: ``(C,)`` range (m) of the first opaque surface in each cell (``inf``: none).
        zid: ``(C,)`` id of that surface (−1: none).
        margin_m: how far behind ``z`` a scatterer still counts as visible (m).
        ev_key: sorted ``cell · 1e5 + t`` keys of the foliage entry/exit events.
        ev_slope_cum: ``(E + 1,)`` prefix sums of the event slopes (±1).
        ev_moment_cum: ``(E + 1,)`` prefix sums of ``slope · t``.
        ev_cell_start: ``(C,)`` index of each cell's first event in ``ev_key``.
        ev_cell_end: ``(C,)`` one past each cell's last event.
        loss_db_per_m: one-way foliage loss (dB/m).
    """

    cells: int
    z: NDArray[np.float64]
    zid: NDArray[np.int64]
    margin_m: float
    ev_key: NDArray[np.float64]
    ev_slope_cum: NDArray[np.float64]
    ev_moment_cum: NDArray[np.float64]
    ev_cell_start: NDArray[np.intp]
    ev_cell_end: NDArray[np.intp]
    loss_db_per_m: float

    def cell_of(self, alpha: NDArray[np.floating]) -> NDArray[np.intp]:
        """Cell index of sensor-frame azimuths ``alpha`` (rad)."""
        c = np.floor(np.mod(alpha, 2.0 * np.pi) * (self.cells / (2.0 * np.pi))).astype(np.intp)
        return np.minimum(c, self.cells - 1)

    def visible(
        self, cell: NDArray[np.intp], r: NDArray[np.floating], surface: NDArray[np.integer]
    ) -> NDArray[np.bool_]:
        """Whether scatterers at range ``r`` on ``surface`` (−1: none) are unoccluded."""
        zc = self.z[cell]
        own = (surface >= 0) & (self.zid[cell] == surface)
        return (r <= zc + self.margin_m) | own

    def seen_through(
        self, cell: NDArray[np.intp], mirror: NDArray[np.integer]
    ) -> NDArray[np.bool_]:
        """Whether the first surface in each cell is the given mirror (for ghosts)."""
        return self.zid[cell] == mirror

    def foliage_depth(self, cell: NDArray[np.intp], r: NDArray[np.floating]) -> NDArray[np.float64]:
        """Metres of foliage between the sensor and range ``r`` in each cell."""
        if self.ev_key.size == 0:
            return np.zeros(np.shape(r))
        r = np.asarray(r, dtype=np.float64)
        i = np.searchsorted(self.ev_key, cell * _KEY_SCALE + r)
        b = self.ev_cell_start[cell]
        s = self.ev_slope_cum[i] - self.ev_slope_cum[b]
        m = self.ev_moment_cum[i] - self.ev_moment_cum[b]
        return np.maximum(s * r - m, 0.0)

    def foliage_loss(self, cell: NDArray[np.intp], r: NDArray[np.floating]) -> NDArray[np.float32]:
        """Two-way power transmission through foliage in front of range ``r``."""
        out = np.ones(np.shape(r), np.float32)
        if self.ev_key.size == 0 or self.loss_db_per_m <= 0:
            return out
        # Only cells whose ray meets foliage at all need the event look-up.
        has = self.ev_cell_end[cell] > self.ev_cell_start[cell]
        if np.any(has):
            d = self.foliage_depth(cell[has], np.asarray(r)[has])
            out[has] = np.exp(d * (-0.2 * np.log(10.0) * self.loss_db_per_m))
        return out


def candidate_cells(
    p0: NDArray[np.float64],
    p1: NDArray[np.float64],
    poses: NDArray[np.float64],
    cells: int,
    margin_cells: int = 2,
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Cells each segment may cross during the scan, as ``(segment, cell)`` pairs.

    The union, over a few sensor poses spread over the scan, of the azimuth arc the
    segment subtends (the short way between its end points), widened by
    ``margin_cells``.

    Args:
        p0: ``(M, 2)`` segment start points (world, m).
        p1: ``(M, 2)`` segment end points (world, m).
        poses: ``(P, 3)`` sensor poses to take the union over (e.g. start, middle, end).
        cells: cells per revolution.
        margin_cells: extra cells on each side.
    """
    m = p0.shape[0]
    if m == 0:
        return np.zeros(0, np.intp), np.zeros(0, np.intp)
    lo_all, hi_all = [], []
    for x, y, psi in poses:
        aa = np.arctan2(p0[:, 1] - y, p0[:, 0] - x) - psi
        ab = np.arctan2(p1[:, 1] - y, p1[:, 0] - x) - psi
        d = np.mod(ab - aa + np.pi, 2 * np.pi) - np.pi
        lo = np.where(d >= 0, aa, ab)
        lo_all.append(lo)
        hi_all.append(lo + np.abs(d))
    ref = lo_all[len(lo_all) // 2]
    lo = np.full(m, np.inf)
    hi = np.full(m, -np.inf)
    for a, b in zip(lo_all, hi_all, strict=True):
        shift = np.mod(a - ref + np.pi, 2 * np.pi) - np.pi - (a - ref)
        lo = np.minimum(lo, a + shift)
        hi = np.maximum(hi, b + shift)
    step = 2 * np.pi / cells
    c_lo = np.floor(lo / step).astype(np.int64) - margin_cells
    c_hi = np.floor(hi / step).astype(np.int64) + margin_cells
    count = np.minimum(c_hi - c_lo + 1, cells)
    seg = np.repeat(np.arange(m), count)
    start = np.repeat(c_lo, count)
    offs = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
    return seg.astype(np.intp), np.mod(start + offs, cells).astype(np.intp)


def _ray_hits(
    p0: NDArray[np.float64], p1: NDArray[np.float64], cell_poses: NDArray[np.float64]
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
    """Where each cell's ray (from its own sensor pose) meets the segments ``p0 → p1``.

    Returns:
        ``(seg, cell, t, e)`` for each hit: the segment, the cell, the range along the
        ray (m) and the ray's ``(H, 2)`` unit direction (world).
    """
    cells = cell_poses.shape[0]
    probe = cell_poses[[0, cells // 2, cells - 1]]
    seg, cell = candidate_cells(p0, p1, probe, cells)
    o = cell_poses[cell]
    phi = o[:, 2] + (cell + 0.5) * (2 * np.pi / cells)
    ex, ey = np.cos(phi), np.sin(phi)
    a = p0[seg]
    d = p1[seg] - a
    ax, ay = a[:, 0] - o[:, 0], a[:, 1] - o[:, 1]
    den = ex * d[:, 1] - ey * d[:, 0]
    ok = np.abs(den) > 1e-12
    den = np.where(ok, den, 1.0)
    t = (ax * d[:, 1] - ay * d[:, 0]) / den
    u = (ax * ey - ay * ex) / den
    hit = ok & (t > 0.0) & (u >= 0.0) & (u <= 1.0)
    return seg[hit], cell[hit], t[hit], np.stack([ex[hit], ey[hit]], axis=1)


def build_occlusion(
    *,
    cell_poses: NDArray[np.float64],
    seg_p0: NDArray[np.float64],
    seg_p1: NDArray[np.float64],
    seg_id: NDArray[np.int64],
    fol_p0: NDArray[np.float64],
    fol_p1: NDArray[np.float64],
    fol_out: NDArray[np.float64],
    loss_db_per_m: float,
    margin_m: float,
) -> OcclusionBuffer:
    """Ray-cast the opaque segments and foliage edges near one scan.

    Args:
        cell_poses: ``(C, 3)`` sensor pose (world) when the beam points at each of the
            ``C`` azimuth cells of a revolution (cell ``k`` centred on ``(k + ½) 2π / C``).
        seg_p0: ``(M, 2)`` opaque segments' start points (world, m).
        seg_p1: ``(M, 2)`` their end points.
        seg_id: ``(M,)`` their ids (what scatterers refer to).
        fol_p0: ``(E, 2)`` foliage polygon edges' start points (world, m).
        fol_p1: ``(E, 2)`` their end points.
        fol_out: ``(E, 2)`` their outward unit normals.
        loss_db_per_m: one-way foliage loss (dB/m).
        margin_m: visibility margin behind the first surface (m).
    """
    cells = cell_poses.shape[0]
    z = np.full(cells, np.inf)
    zid = np.full(cells, -1, np.int64)
    if seg_p0.shape[0]:
        s, c, t, _ = _ray_hits(seg_p0, seg_p1, cell_poses)
        if t.size:
            # Nearest hit per cell: sort by (cell, t) and keep each cell's first entry.
            order = np.lexsort((t, c))
            c_sorted = c[order]
            first = np.concatenate([[True], c_sorted[1:] != c_sorted[:-1]])
            sel = order[first]
            z[c[sel]] = t[sel]
            zid[c[sel]] = seg_id[s[sel]]
    key = np.zeros(0)
    slope_cum = np.zeros(1)
    moment_cum = np.zeros(1)
    if fol_p0.shape[0]:
        s, c, t, e = _ray_hits(fol_p0, fol_p1, cell_poses)
        entering = (e[:, 0] * fol_out[s, 0] + e[:, 1] * fol_out[s, 1]) < 0
        if t.size:
            k = c.astype(np.float64) * _KEY_SCALE + np.minimum(t, _KEY_SCALE - 1.0)
            order = np.argsort(k, kind="stable")
            key = k[order]
            slope = np.where(entering[order], 1.0, -1.0)
            slope_cum = np.concatenate([[0.0], np.cumsum(slope)])
            moment_cum = np.concatenate([[0.0], np.cumsum(slope * t[order])])
    return OcclusionBuffer(
        cells=cells,
        z=z,
        zid=zid,
        margin_m=float(margin_m),
        ev_key=key,
        ev_slope_cum=slope_cum,
        ev_moment_cum=moment_cum,
        ev_cell_start=np.searchsorted(key, np.arange(cells) * _KEY_SCALE),
        ev_cell_end=np.searchsorted(key, (np.arange(cells) + 1) * _KEY_SCALE),
        loss_db_per_m=float(loss_db_per_m),
    )
