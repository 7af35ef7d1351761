"""The Doppler zig-zag: range shifts between neighbouring azimuths.

With alternating modulation, a static target at range r appears at ``r + β·u`` on an
up-chirp azimuth and at ``r − β·u`` on a down-chirp one (u: the sensor's velocity
relative to the target along the beam, positive when closing). Neighbouring rows
therefore disagree by ``±2·β·u`` with a sign that alternates from row to row. This
module measures those shifts by normalised cross-correlation along range and uses
them to detect whether, and with which parity, a scan is modulated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import gaussian_filter1d

from fusionodom.core import RadarScan

__all__ = ["denoise_profiles", "pair_shifts", "neighbour_shifts", "ZigzagDetection", "detect_chirp"]


def denoise_profiles(
    power: NDArray[np.floating], sigma_bins: float = 15.0, z_q: float = 2.5
) -> NDArray[np.float32]:
    """Cen-2018-style denoising of polar rows.

    Removes each row's slowly varying floor (a Gaussian-smoothed copy, ``sigma_bins``),
    then keeps only what stands more than ``z_q`` robust standard deviations above the
    row's noise, so cross-correlation sees the reflectors rather than the noise floor.
    """
    p = np.asarray(power, dtype=np.float32)
    hp = p - gaussian_filter1d(p, sigma_bins, axis=-1, mode="nearest")
    mad = np.median(np.abs(hp - np.median(hp, axis=-1, keepdims=True)), axis=-1, keepdims=True)
    thr = z_q * 1.4826 * np.maximum(mad, 1e-6)
    return np.where(hp > thr, hp, 0.0).astype(np.float32)


def pair_shifts(
    a: NDArray[np.floating], b: NDArray[np.floating], max_lag: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Range shift of each row of ``b`` relative to the same row of ``a`` (bins).

    ``b[i](r) ≈ a[i](r − shift[i])``: a positive shift means ``b`` sees things further.
    Uses FFT cross-correlation, normalised by the rows' energies, searched over
    ``|lag| <= max_lag`` with parabolic sub-bin refinement.

    Returns:
        ``(shift, peak, second)``: the shift (bins), the normalised correlation at the
        peak (≤ 1), and the best correlation more than 2 bins away from the peak (for
        ambiguity tests). Rows with no energy get shift 0 and peak 0.

    """
    a = np.asarray(a, dtype=np.float32)
    b = np.asarray(b, dtype=np.float32)
    n = a.shape[-1] + max_lag + 1
    nfft = 1 << int(np.ceil(np.log2(n)))
    fa = np.fft.rfft(a, nfft, axis=-1)
    fb = np.fft.rfft(b, nfft, axis=-1)
    corr = np.fft.irfft(np.conj(fa) * fb, nfft, axis=-1)
    lags = np.arange(-max_lag, max_lag + 1)
    window = corr[..., lags % nfft]
    norm = np.sqrt(np.sum(a * a, axis=-1) * np.sum(b * b, axis=-1))
    window = window / np.maximum(norm, 1e-12)[..., None]
    k = np.argmax(window, axis=-1)
    rows = np.arange(window.shape[0])
    peak = window[rows, k]
    km = np.clip(k - 1, 0, window.shape[-1] - 1)
    kp = np.clip(k + 1, 0, window.shape[-1] - 1)
    ym, yp = window[rows, km], window[rows, kp]
    denom = ym - 2 * peak + yp
    with np.errstate(divide="ignore", invalid="ignore"):
        delta = np.where(
            (denom < 0) & (k > 0) & (k < window.shape[-1] - 1), 0.5 * (ym - yp) / denom, 0.0
        )
    shift = lags[k] + np.clip(delta, -0.5, 0.5)
    far = np.abs(lags[None, :] - lags[k][:, None]) > 2
    second = np.where(far, window, -np.inf).max(axis=-1)
    dead = norm <= 1e-12
    shift = np.where(dead, 0.0, shift)
    peak = np.where(dead, 0.0, peak)
    return shift.astype(np.float64), peak.astype(np.float64), second.astype(np.float64)


def neighbour_shifts(
    scan: RadarScan,
    min_range_m: float = 4.0,
    max_range_m: float = 200.0,
    max_shift_m: float = 3.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Shift (m) of row ``i + 1`` relative to row ``i`` for every neighbouring pair.

    Returns:
        ``(shifts, peaks)``, each ``(A − 1,)``: shift in metres, peak correlation.

    """
    lo = max(0, int((min_range_m - scan.range_offset_m) / scan.bin_size_m))
    hi = min(scan.num_bins, int((max_range_m - scan.range_offset_m) / scan.bin_size_m))
    prof = (
        denoise_profiles(scan.power_float[:, lo:hi])
        if hi > lo + 8
        else np.zeros((scan.num_azimuths, 8), np.float32)
    )
    max_lag = max(1, int(np.ceil(max_shift_m / scan.bin_size_m)))
    shift, peak, _ = pair_shifts(prof[:-1], prof[1:], max_lag)
    return shift * scan.bin_size_m, peak


@dataclass(frozen=True)
class ZigzagDetection:
    """Result of :func:`detect_chirp` on one scan.

    Attributes:
        convention: ``"even_up"``, ``"odd_up"`` or ``"none"`` (no modulation seen).
        forward_speed_m_s: the forward speed implied by the zig-zag under that parity
            (≥ 0 by construction: forward driving is assumed to fix the parity).
        t_stat: significance of the alternating component.
        pairs_used: number of neighbour pairs with a clear correlation peak.

    """

    convention: str
    forward_speed_m_s: float
    t_stat: float
    pairs_used: int


def detect_chirp(
    scan: RadarScan,
    min_speed_m_s: float = 0.5,
    min_t_stat: float = 8.0,
    min_peak: float = 0.3,
) -> ZigzagDetection:
    """Detect alternating modulation, and its parity, from a scan's zig-zag.

    The alternating part of the neighbour shifts, ``g_i = s_i · (−1)^i``, equals
    ``−2·β·u(α_i)`` when even rows are up-chirps and ``+2·β·u(α_i)`` when odd rows are.
    Fitting ``g = a cos α + b sin α`` and assuming forward driving (as Lisus et al. do)
    gives the parity from the sign of ``a``. A stationary vehicle shows no zig-zag, so a
    modulated but stationary scan is reported as ``"none"``: detect on moving scans.
    """
    shifts, peaks = neighbour_shifts(scan)
    i = np.arange(shifts.size)
    g = shifts * np.where(i % 2 == 0, 1.0, -1.0)
    az = np.unwrap(scan.azimuths)
    mid = 0.5 * (az[:-1] + az[1:])
    keep = peaks >= min_peak
    if keep.sum() < 10:
        return ZigzagDetection("none", 0.0, 0.0, int(keep.sum()))
    A = np.stack([np.cos(mid[keep]), np.sin(mid[keep])], axis=1)
    y = g[keep]
    w = np.ones_like(y)
    coef = np.zeros(2)
    for _ in range(5):  # Cauchy-reweighted least squares: moving objects are outliers.
        sw = np.sqrt(w)
        coef, *_ = np.linalg.lstsq(A * sw[:, None], y * sw, rcond=None)
        r = y - A @ coef
        scale = max(1.4826 * np.median(np.abs(r)), 1e-3)
        w = 1.0 / (1.0 + (r / (2.0 * scale)) ** 2)
    r = y - A @ coef
    sigma = max(1.4826 * np.median(np.abs(r)), 1e-4)
    se = sigma / np.sqrt(max(np.sum(w * A[:, 0] ** 2), 1e-9))
    t = abs(coef[0]) / se
    beta = scan.doppler_beta_s if scan.doppler_beta_s > 0 else 0.049
    speed = abs(coef[0]) / (2.0 * beta)
    if t < min_t_stat or speed < min_speed_m_s:
        return ZigzagDetection("none", float(speed), float(t), int(keep.sum()))
    return ZigzagDetection(
        "even_up" if coef[0] < 0 else "odd_up", float(speed), float(t), int(keep.sum())
    )
