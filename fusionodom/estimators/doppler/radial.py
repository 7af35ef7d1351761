"""Radial velocities from the Doppler zig-zag of one scan.

A static target at true range ``r`` appears at ``r + β·u`` on an up-chirp azimuth and
at ``r − β·u`` on a down-chirp one (``docs/conventions.md``), with ``u`` the sensor's
velocity relative to the target along the beam (positive when closing). Rows are
``Δt ≈ 625 µs`` apart and the range itself changes by ``−u·Δt`` in that time, so for an
up row at time ``t_up`` and its down neighbour at ``t_down`` the down profile is shifted
relative to the up profile by

    Δr = r_down − r_up = −u · (2β + (t_down − t_up)).

For every neighbouring up/down pair (rows ``i``, ``i + 1`` of opposite chirp, whatever
the chirp convention, including ``byte10`` and irregular patterns), ``Δr`` is measured
by normalised cross-correlation of the denoised range profiles inside a range window
(:func:`fusionodom.radar.zigzag.row_pair_shifts`), and ``u = −Δr / (2β + t_down − t_up)``.
Each measurement gets the pair's mean time and the bearing its returns come from (the
mean azimuth corrected for where the beam looks, below). Pairs with a weak peak, an
ambiguous one (a second peak almost as high), no energy, or ``|u|`` beyond the limit
are rejected.

Using every neighbouring pair (not only disjoint ones) matters: an extended surface seen
at a slant changes range from one azimuth to the next, ``g_i = r(α_{i+1}) − r(α_i)``,
which adds ``∓g/(2β)`` to the two pairs that share a row (the up row is first in one,
second in the other), so the term cancels in the fit. (Averaging the two pairs into one
measurement before the fit cancels it too, but lets a bad pair contaminate two
measurements at half strength, where the robust fit no longer rejects it; on simulated
logs it doubled the error, so it is not done.)

**Where the beam looks.** A row's returns do not all come from its nominal azimuth α:
the two-way beam ``G(δ)`` (one-way half-power width ``beam_width_deg``, smeared over the
row's dwell) weights scatterers at ``α + δ``, and their Doppler is ``v·e(α + δ)``. Where
the scene's power changes with bearing, the power-weighted bearing is not α: a hedge
along the road is nearer (``r⁻⁴``) towards the side, so the returns of a row at 30° come
from a little further out than 30°, read a smaller ``|u|`` and shrink the fitted ``v_x``
(−0.15 % on simulated hedge-lined roads); a facade ahead pulls the other way. For a
Gaussian beam of variance ``σ_b²`` the offset is exact and observable: the power at a
fixed range bin across rows is ``P(α) ∝ G(φ − α)``, so ``φ − α = σ_b² ∂ ln P / ∂α``,
measured per bin from the rows two away on either side (same chirp, so no Doppler
offset between them) on the log-power scale (``counts_per_db``), and averaged over the
bins with the pair's correlation weights ``a(r) b(r + s)``. The pair's measurement is
attributed to ``α + δ̄`` (:attr:`RadialMeasurements.bearing_offset_rad`).
``σ_b² = σ₁²/2 + Δα²/12``: two one-way Gaussian patterns of σ₁ = FWHM / 2.355 and the
row's dwell (a boxcar of one azimuth step Δα).

**Ego double bounces.** A surface square to the beam can return a second time via the
ego vehicle (target → car → target → radar): a ghost at twice the range, which moves
with twice the closing speed, so between the pair's rows it shifts by ``2Δr`` where the
static scene shifts by ``Δr``; its correlation lobe at twice the lag pulls the peak
towards ``2u`` (in the simulator: parked cars' fronts and backs in the wall route's
U-turns). With ``ghost_2r_guard_bins > 0`` the pairs whose rows hold a return strong
enough for its ghost to matter are correlated a second time with a range gate cleared
at the ghost: a row's ghost of a return at apparent range ``r`` lies at exactly ``2r``
(the chirp's offset doubles with the range), and the gate is one set of bins,
translated by the first pass's shift from one row to the other, so that it hides the
ghosts of both rows without moving the static scene's peak (clearing each row at its
own ``2r`` would translate the gates by ``2Δr`` and pull the peak as the ghost does;
:mod:`.ghost`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch
from numpy.typing import NDArray

from fusionodom.core import RadarScan
from fusionodom.errors import CheckedSettings, ConfigError, setting
from fusionodom.estimators.doppler.ghost import ghost_free_shifts
from fusionodom.radar.zigzag import DenoiseSettings, denoise_profiles_tensor, row_pair_shifts

__all__ = [
    "RadialSettings",
    "RadialMeasurements",
    "radial_velocities",
    "neighbour_pairs",
    "beam_variance",
]


@dataclass(frozen=True, kw_only=True)
class RadialSettings(CheckedSettings):
    """How radial velocities are measured.

    Attributes:
        min_range_m, max_range_m: range window of the profiles (m).
        denoise: Cen-2018 denoising of the profiles
            (:class:`~fusionodom.radar.zigzag.DenoiseSettings`: floor σ in bins,
            threshold in noise σ, soft or hard threshold).
        max_speed_m_s: largest |u| searched and kept (m/s).
        min_peak: smallest normalised correlation peak accepted.
        max_ambiguity: largest ratio second peak / peak accepted.
        beam_width_deg: the antenna's one-way half-power azimuth beam width (deg; the
            CTS350-X's 1.8°), for the bearing correction of the module docstring; 0
            turns it off.
        counts_per_db: power scale of the polar rows (counts per dB; Navtech rows are
            0.5 dB per count), for the log power of the bearing correction.
        ghost_2r_guard_bins: half-width (bins) of the range gate cleared at twice the
            apparent range of each strong return of a row before the correlation, where
            its ego double bounce lies (module docstring, "Ego double bounces"; 0: off).
        ghost_2r_level_db: level of the ego double bounce relative to its target at
            10 m (dB; it falls as ``r⁻²``; −22 dB is the simulator's model of a car).
        ghost_2r_min_snr_db: a return seeds a 2r gate where its ghost would stand at
            least this far above the row's median power (dB): only ghosts strong enough
            to move a correlation peak are gated, since each gate also hides some of
            the static scene.
    """

    min_range_m: float = 4.0
    max_range_m: float = 200.0
    denoise: DenoiseSettings = field(default_factory=DenoiseSettings)
    max_speed_m_s: float = setting(30.0, above=0)
    min_peak: float = setting(0.3, at_least=0, below=1)
    max_ambiguity: float = setting(0.9, above=0, at_most=1)
    beam_width_deg: float = setting(1.8, at_least=0, below=30, note="0: no bearing correction")
    counts_per_db: float = setting(2.0, above=0)
    ghost_2r_guard_bins: int = setting(2, at_least=0, integer=True, note="0: off")
    ghost_2r_level_db: float = -22.0
    ghost_2r_min_snr_db: float = 12.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0 <= self.min_range_m < self.max_range_m:
            raise ConfigError(
                f"need 0 <= min_range_m < max_range_m, got {self.min_range_m}, {self.max_range_m}"
            )


@dataclass(frozen=True, eq=False)
class RadialMeasurements:
    """Radial velocities of one scan, one per accepted neighbouring up/down pair.

    Attributes:
        azimuth: ``(M,)`` bearing of the pair's returns (rad, clockwise from forward):
            the pair's mean azimuth plus ``bearing_offset_rad``.
        time_us: ``(M,)`` mean timestamp of the pair (µs, float64).
        u: ``(M,)`` sensor velocity along the beam relative to the target (m/s, > 0 closing).
        peak: ``(M,)`` normalised correlation peak.
        pairs_total: number of neighbouring up/down pairs examined.
        range_m: ``(M,)`` where the pair's returns are: the energy-weighted mean range of
            its two denoised profiles (m; for residual analysis, not used by the fit).
        bearing_offset_rad: ``(M,)`` where the beam's returns are relative to the pair's
            mean azimuth (rad; module docstring), already added to ``azimuth``.
    """

    azimuth: NDArray[np.float64]
    time_us: NDArray[np.float64]
    u: NDArray[np.float64]
    peak: NDArray[np.float64]
    pairs_total: int
    range_m: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    bearing_offset_rad: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))

    @property
    def count(self) -> int:
        """Number of accepted measurements ``M``."""
        return int(self.u.size)


def neighbour_pairs(scan: RadarScan) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """``(up, down)`` row indices of every neighbouring pair of opposite modulation.

    Rows ``i`` and ``i + 1`` pair when their chirps are +1/−1 in either order and their
    azimuths are adjacent (a gap of more than 1.5 median steps, e.g. a dropped azimuth,
    breaks the pair).
    """
    c = scan.chirp.astype(np.int64)
    i = np.flatnonzero(c[:-1] * c[1:] < 0)
    if i.size == 0:
        return np.zeros(0, np.intp), np.zeros(0, np.intp)
    step = np.diff(np.unwrap(scan.azimuths))
    med = np.median(np.abs(step)) if step.size else 0.0
    i = i[np.abs(step[i]) <= 1.5 * med + 1e-12]
    up = np.where(c[i] > 0, i, i + 1)
    down = np.where(c[i] > 0, i + 1, i)
    return up.astype(np.intp), down.astype(np.intp)


def _window(scan: RadarScan, settings: RadialSettings) -> tuple[int, int]:
    lo = int(np.floor((settings.min_range_m - scan.range_offset_m) / scan.bin_size_m))
    hi = int(np.ceil((settings.max_range_m - scan.range_offset_m) / scan.bin_size_m))
    return max(0, lo), min(scan.num_bins, hi)


def beam_variance(beam_width_deg: float, azimuth_step_rad: float) -> float:
    """``σ_b²`` (rad²) of the two-way beam smeared over one row's dwell (module docstring)."""
    s1 = np.radians(beam_width_deg) / (2.0 * np.sqrt(2.0 * np.log(2.0)))
    return float(0.5 * s1 * s1 + azimuth_step_rad * azimuth_step_rad / 12.0)


def _bearing_offsets(
    scan: RadarScan,
    lo: int,
    hi: int,
    rows: NDArray[np.intp],
    prof: torch.Tensor,
    local: NDArray[np.intp],
    shift: NDArray[np.float64],
    settings: RadialSettings,
) -> NDArray[np.float64]:
    """Power-weighted bearing of each pair's returns relative to its mean azimuth (rad).

    ``rows``: the scan rows of ``prof``'s rows; pair k is ``prof`` rows ``local[k]`` and
    ``local[k] + 1`` with shift ``shift[k]`` (bins, second relative to first). Zero for
    pairs whose rows lack same-chirp rows two away on both sides at regular spacing.

    With ``a, b`` the pair's profiles, ``s`` its shift rounded to bins and ``D_j(r) =
    P_{j+2}(r) − P_{j−2}(r)`` a row's power difference (counts), the log-power gradient
    of row ``j`` is ``c_j D_j`` with one scale ``c_j`` (nepers per count per rad) for the
    whole row, so the correlation-weighted mean gradient is

        (c_a Σ w D_a(r) + c_b Σ w D_b(r + s)) / (2 Σ w),   w(r) = a(r) b(r + s),

    over the bins where ``b(r + s)`` exists. Only bins with ``w ≠ 0`` contribute, and the
    denoised profiles are mostly exact zeros (about 10 % of bins are not, on simulated
    logs and the real Boreas scan): the sums run over the nonzero bins of ``a``, with
    ``b`` and the powers gathered there, not over all (pairs × bins). The cost grows
    with that fraction: with ``denoise.z_q=0`` (most bins kept) the radial stage is
    slower than with the dense sums this replaced (37 vs 29 ms CPU per 400 × 2000 scan).
    """
    a_n = scan.num_azimuths
    az = np.unwrap(scan.azimuths.astype(np.float64))
    step = float(np.median(np.abs(np.diff(az)))) if a_n > 1 else 0.0
    jm, jp = rows - 2, rows + 2
    ok = (jm >= 0) & (jp < a_n)
    jm, jp = np.clip(jm, 0, a_n - 1), np.clip(jp, 0, a_n - 1)
    span = az[jp] - az[jm]
    ok &= (scan.chirp[jm] == scan.chirp[rows]) & (scan.chirp[jp] == scan.chirp[rows])
    ok &= np.abs(span - 4.0 * step) <= 0.5 * step
    out = np.zeros(local.size)
    pair = np.flatnonzero(ok[local] & ok[local + 1])
    if step <= 0 or pair.size == 0:
        return out
    fa = local[pair]  # prof row of each pair's a
    n = hi - lo
    p = prof.numpy()
    pf = p.reshape(-1)
    # The nonzero bins r of the a rows, as flat indices f = row · n + r into prof.
    nz = p != 0
    is_a = np.zeros(p.shape[0], bool)
    is_a[fa] = True
    nz[~is_a] = False
    f = np.flatnonzero(nz)
    j = f // n
    which = np.zeros(p.shape[0], np.int64)
    which[fa] = np.arange(fa.size)
    k = which[j]  # the pair of each
    s = np.round(shift[pair]).astype(np.int64)[k]
    r = f - j * n
    t = r + s  # b's bin
    w = np.take(pf, f) * np.take(pf, f + n + s, mode="clip")  # b(t) where 0 <= t < n
    sel = np.flatnonzero((t >= 0) & (t < n) & (w != 0))  # about a fifth of a's bins
    k, w, j, r, t = k[sel], w[sel].astype(np.float64), j[sel], r[sel], t[sel]
    # D of a at r and of b at r + s from the scan's rows two away (flat indices).
    q = np.ascontiguousarray(scan.power).reshape(-1)
    width = scan.power.shape[1]
    at_a = rows[j] * width + lo + r
    at_b = rows[j + 1] * width + lo + t
    d_a = np.subtract(q[at_a + 2 * width], q[at_a - 2 * width], dtype=np.float64)
    d_b = np.subtract(q[at_b + 2 * width], q[at_b - 2 * width], dtype=np.float64)
    m = fa.size
    to_neper = np.log(10.0) / (10.0 * settings.counts_per_db)
    # Nepers per count per rad of the pair's two rows (their spans are > 3.5 steps).
    num = (to_neper / span[fa]) * np.bincount(k, w * d_a, m) + (
        to_neper / span[fa + 1]
    ) * np.bincount(k, w * d_b, m)
    var = beam_variance(settings.beam_width_deg, step)
    out[pair] = var * num / (2.0 * np.maximum(np.bincount(k, w, m), 1e-12))
    return out


def radial_velocities(scan: RadarScan, settings: RadialSettings) -> RadialMeasurements:
    """Measure ``u`` for every neighbouring up/down pair of ``scan`` (see module docstring)."""
    up, down = neighbour_pairs(scan)
    empty = np.zeros(0)
    lo, hi = _window(scan, settings)
    beta = float(scan.doppler_beta_s)
    if up.size == 0 or hi - lo < 16 or not beta > 0:
        return RadialMeasurements(empty, empty, empty, empty, int(up.size))
    dt_s = (scan.timestamps[down] - scan.timestamps[up]).astype(np.float64) * 1e-6
    gain = 2.0 * beta + dt_s  # Δr = −u · gain
    max_lag = (
        int(np.ceil(settings.max_speed_m_s * float(np.max(np.abs(gain))) / scan.bin_size_m)) + 2
    )
    # Pairs are rows (i, i + 1): correlate row i + 1 against row i over the span of rows
    # taking part (contiguous slices, one rfft per row), then orient each shift as
    # "down relative to up", negating it where row i is the down row.
    first = np.minimum(up, down)
    r0, r1 = int(first.min()), int(first.max()) + 2
    x = torch.from_numpy(scan.power[r0:r1, lo:hi].astype(np.float32))  # one pass, writable
    prof = denoise_profiles_tensor(x, settings.denoise)
    shift, peak, second = row_pair_shifts(prof, first - r0, first - r0 + 1, max_lag)
    if settings.ghost_2r_guard_bins > 0:
        raw = scan.power[r0:r1, lo:hi]
        k, redo = ghost_free_shifts(prof, raw, scan, lo, first - r0, shift, max_lag, settings)
        shift[k], peak[k], second[k] = redo
    oriented_as_rows = shift
    shift = np.where(first == up, shift, -shift)
    u = -shift * scan.bin_size_m / gain
    keep = (
        (peak >= settings.min_peak)
        & (second < settings.max_ambiguity * peak)
        & (np.abs(u) <= settings.max_speed_m_s)
    )
    offset = np.zeros(up.size)
    if settings.beam_width_deg > 0 and np.any(keep):  # only the pairs kept
        offset[keep] = _bearing_offsets(
            scan, lo, hi, np.arange(r0, r1), prof, (first - r0)[keep], oriented_as_rows[keep],
            settings,
        )  # fmt: skip
    az_u, az_d = scan.azimuths[up], scan.azimuths[down]
    mid = np.mod(az_u + 0.5 * np.angle(np.exp(1j * (az_d - az_u))) + offset, 2 * np.pi)
    t = 0.5 * (scan.timestamps[up].astype(np.float64) + scan.timestamps[down].astype(np.float64))
    ranges = scan.range_offset_m + (lo + torch.arange(hi - lo, dtype=torch.float64) + 0.5) * (
        scan.bin_size_m
    )
    # Energy and first moment of each row once, summed per pair (not a copy of both rows
    # of every pair): the energy-weighted mean range of the pair's two profiles.
    moments = (prof.double() @ torch.stack([torch.ones_like(ranges), ranges], 1)).numpy()
    rows = first[keep] - r0
    e = moments[rows] + moments[rows + 1]
    centroid = e[:, 1] / np.maximum(e[:, 0], 1e-12)
    return RadialMeasurements(
        azimuth=mid[keep],
        time_us=t[keep],
        u=u[keep],
        peak=peak[keep],
        pairs_total=int(up.size),
        range_m=centroid,
        bearing_offset_rad=offset[keep],
    )
