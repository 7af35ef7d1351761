"""The radial stage's 2r ghost gate, sparse (:mod:`.radial`, "Ego double bounces").

Each pair whose rows hold a return strong enough for its ego double bounce to matter is
correlated a second time with a range gate cleared at the ghost. Seeds and gates are
built as lists of bins and of bin intervals, not as (rows × bins) masks: a scan has a
few thousand seeds in runs (an extended return seeds every other bin at 2r) and its
gates cover a few per cent of the gated pairs' bins, so clearing them by index costs a
fraction of building, and applying, dense masks.

Pairs whose gates cover only exact zeros of both rows (about one gated pair in ten on
simulated logs) are correlated again all the same, in the one batch of every seeded
pair: their correlation would be the first pass's in exact arithmetic, but not to the
bit. Torch's complex product rounds the last elements of a batch (its vector loop's
tail) differently from the rest, so a pair's correlation can depend, in its last bit,
on which batch it is in and where; dropping pairs from the batch changed a peak in the
eighth digit in a test on random rows (1 of 22 pairs). It saves nothing either: finding
those pairs cost what their correlation does (the gate 6.2 ms with it, 5.9 without, CPU
per 400 × 2000 scan).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import torch
from numpy.typing import NDArray

from fusionodom.core import RadarScan
from fusionodom.radar.zigzag import row_pair_shifts

if TYPE_CHECKING:
    from fusionodom.estimators.doppler.radial import RadialSettings

__all__ = ["row_medians", "ghost_seeds", "ghost_free_shifts"]


def row_medians(raw: NDArray) -> NDArray[np.float32]:
    """``np.median(raw.astype(np.float32), axis=1)``, from ``raw`` sorted as it is.

    A scan's powers are uint8, which NumPy's stable sort orders by radix sort, in linear
    time: the two middle values of each sorted row at a third of the cost of
    partitioning the rows for them.
    """
    n = raw.shape[1]
    if n == 0:
        return np.median(raw.astype(np.float32), axis=1)
    srt = np.sort(raw, axis=1, kind="stable")
    return (srt[:, (n - 1) // 2].astype(np.float32) + srt[:, n // 2]) / np.float32(2)


def ghost_seeds(
    prof: NDArray, raw: NDArray, scan: RadarScan, lo: int, settings: RadialSettings
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """``(row, bin)``: window bins at twice the apparent range of a row's strong returns.

    Sorted by row, then bin, without repeats. A return of apparent range ``r`` has its
    ego double bounce at ``2r`` in the same row (the chirp's range offset doubles with
    the range), ``ghost_2r_level_db − 20 log₁₀(r / 10 m)`` relative to it. A denoised
    return seeds a gate where that level, added to its raw power, is
    ``ghost_2r_min_snr_db`` above the row's median (mostly noise: the level the ghost
    lies on; the denoised value itself is measured against a floor the return lifts,
    and under-reads it). The power test runs on the nonzero denoised bins only (about a
    tenth of them).
    """
    n = prof.shape[1]
    bs, off = float(scan.bin_size_m), float(scan.range_offset_m)
    r = off + (lo + np.arange(n) + 0.5) * bs  # apparent range of each window bin (m)
    drop = settings.counts_per_db * (
        settings.ghost_2r_level_db
        - settings.ghost_2r_min_snr_db
        - 20.0 * np.log10(np.maximum(r, 1e-3) / 10.0)
    )
    g = np.rint((2.0 * r - off) / bs - 0.5).astype(np.int64) - lo  # window bin of 2r
    # Only returns whose 2r lies in the window can seed (g grows with the bin: a span).
    src = np.flatnonzero((g >= 0) & (g < n))
    if src.size == 0:
        return np.zeros(0, np.intp), np.zeros(0, np.intp)
    j0, j1 = int(src[0]), int(src[-1]) + 1
    # Flat indices split by hand: a 2-D np.nonzero costs 4× as much here.
    row, j = np.divmod(np.flatnonzero(prof[:, j0:j1] > 0), j1 - j0)
    j += j0
    floor = row_medians(raw)
    # uint8 + float64 against float32, elementwise as on the whole rows.
    hit = raw[row, j] + drop[j] > floor[row]
    row, c = row[hit], g[j[hit]]
    # Row-major order and g non-decreasing: repeats are neighbours.
    new = np.ones(row.size, bool)
    new[1:] = (row[1:] != row[:-1]) | (c[1:] != c[:-1])
    return row[new].astype(np.intp), c[new].astype(np.intp)


def _ranges(
    start: NDArray[np.intp], length: NDArray[np.intp]
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """``(i, start[i] + t)`` for ``t`` in ``0 … length[i] − 1``, for every ``i`` in order.

    Lengths below one give nothing.
    """
    length = np.maximum(length, 0)
    which = np.repeat(np.arange(start.size), length)
    at = np.arange(which.size) - np.repeat(np.cumsum(length) - length, length)
    return which, start[which] + at


def _runs(
    q: NDArray[np.intp],
    c: NDArray[np.intp],
    left: NDArray[np.intp],
    right: NDArray[np.intp],
    n: int,
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
    """The union of bins ``[c − left[q], c + right[q]] ∩ [0, n)`` per ``q``, as intervals.

    ``(q, c)`` sorted by ``q``, then ``c``. Returns ``(q, first, last)`` of the merged
    intervals: seeds of one ``q`` whose intervals overlap or touch are one run.
    """
    if q.size == 0:
        return q, c, c
    width = left[q] + right[q] + 1  # the intervals of seeds this far apart touch
    brk = np.ones(q.size, bool)
    brk[1:] = (q[1:] != q[:-1]) | (c[1:] - c[:-1] > width[1:])
    head = np.flatnonzero(brk)
    tail = np.append(head[1:], q.size) - 1
    rq = q[head]
    return rq, np.maximum(c[head] - left[rq], 0), np.minimum(c[tail] + right[rq], n - 1)


def ghost_free_shifts(
    prof: torch.Tensor,
    raw: NDArray[np.uint8],
    scan: RadarScan,
    lo: int,
    first: NDArray[np.intp],
    shift: NDArray[np.float64],
    max_lag: int,
    settings: RadialSettings,
) -> tuple[NDArray[np.intp], tuple[NDArray, NDArray, NDArray]]:
    """Re-measure the pairs whose rows have 2r ghost seeds with the ghosts gated out.

    Pair k is ``prof`` rows ``first[k]`` (a) and ``first[k] + 1`` (b), ``shift[k]`` the
    first pass's shift of b relative to a (bins). Static returns move by ``s`` from a to
    b, a static target's ghost by ``2s``. The gate is one set of bins, translated by
    ``s`` from a to b, so that at lags near ``s`` the static scene's correlation stays
    symmetric (clearing each row at its own ``2r`` would translate the gates by ``2s``,
    the ghost's lag, and pull the peak that way as the ghost did): in a's coordinates it
    covers, around each seed ``c`` (a's seeds, and b's moved back by ``s``), the bins
    from ``c + min(0, s) − m`` to ``c + max(0, s) + m``, ``m = ghost_2r_guard_bins``,
    so it holds a's ghost at ``c`` and, translated, b's at ``c + 2s``.

    Returns the indices of the re-measured pairs and their ``(shift, peak, second)``.
    """
    none = np.zeros(0, np.intp), (np.zeros(0), np.zeros(0), np.zeros(0))
    p = prof.numpy()
    rows, n = p.shape
    srow, sbin = ghost_seeds(p, raw, scan, lo, settings)
    ptr = np.searchsorted(srow, np.arange(rows + 1))
    has = ptr[1:] > ptr[:-1]
    k = np.flatnonzero(has[first] | has[first + 1])
    if k.size == 0:
        return none
    fa = first[k]
    s = np.rint(shift[k]).astype(np.intp)
    m = settings.ghost_2r_guard_bins
    # A seed at c gates a's bins [c − left, c + right], left = m − min(s, 0) and
    # right = m + max(s, 0); b's gate is a's, translated by s (both within the row).
    left, right = m - np.minimum(s, 0), m + np.maximum(s, 0)
    # Seeds in a's coordinates: a's own, and b's moved back by s (b's bin j is a's j − s).
    # Each list is sorted by pair, then bin; their runs overlap, which clearing allows.
    qa, ia = _ranges(ptr[fa], ptr[fa + 1] - ptr[fa])
    qb, ib = _ranges(ptr[fa + 1], ptr[fa + 2] - ptr[fa + 1])
    cb = sbin[ib] - s[qb]
    inside = (cb >= 0) & (cb < n)
    runs = [_runs(qa, sbin[ia], left, right, n), _runs(qb[inside], cb[inside], left, right, n)]
    rq = np.concatenate([r[0] for r in runs])
    a_lo = np.concatenate([r[1] for r in runs])
    a_hi = np.concatenate([r[2] for r in runs])
    # The pairs' rows, interleaved (a, b, a, b, …), then cleared: a's intervals in row
    # 2q, b's (a's moved by s) in row 2q + 1, as flat indices.
    pair = p[np.stack([fa, fa + 1], 1).reshape(-1)]
    b_lo, b_hi = np.maximum(a_lo + s[rq], 0), np.minimum(a_hi + s[rq], n - 1)
    for start, length in (
        (2 * rq * n + a_lo, a_hi - a_lo + 1),
        ((2 * rq + 1) * n + b_lo, b_hi - b_lo + 1),
    ):
        pair.reshape(-1)[_ranges(start, length)[1]] = 0.0
    i = np.arange(k.size) * 2
    return k, row_pair_shifts(torch.from_numpy(pair), i, i + 1, max_lag)
