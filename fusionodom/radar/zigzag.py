"""The Doppler zig-zag: range shifts between neighbouring azimuths.

With alternating modulation, a static target at range r appears at ``r + β·u`` on an
up-chirp azimuth and at ``r − β·u`` on a down-chirp one (u: the sensor's velocity
relative to the target along the beam, positive when closing). Neighbouring rows
therefore disagree by ``±2·β·u`` with a sign that alternates from row to row. This
module measures those shifts by normalised cross-correlation along range and uses
them to detect whether, and with which parity, a scan is modulated.

The shift and denoising code is written once for both array libraries: torch tensors in
(the Doppler estimator's hot path) give torch out, NumPy arrays in give NumPy out without
importing torch, so :func:`detect_chirp` (``fusionodom info``, a run's pre-flight parity
check) costs no torch import (issue 14).
"""

from __future__ import annotations

import functools
import sys
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.core import RadarScan
from fusionodom.errors import CheckedSettings, setting

if TYPE_CHECKING:
    import torch

__all__ = [
    "CHIRP_DETECTION_DENOISE",
    "DenoiseSettings",
    "denoise_profiles",
    "denoise_profiles_tensor",
    "pair_shifts",
    "row_pair_shifts",
    "neighbour_shifts",
    "ZigzagDetection",
    "detect_chirp",
]


@dataclass(frozen=True, kw_only=True)
class DenoiseSettings(CheckedSettings):
    """Cen-2018-style denoising of range profiles (:func:`denoise_profiles`).

    Attributes:
        sigma_bins: σ of the smooth floor removed from each row (bins).
        z_q: threshold in noise standard deviations above the floor.
        soft: subtract the threshold (``max(q − z_q σ, 0)``) instead of cutting at it.
            The default (soft, 1 σ) keeps more of speckled returns than Lisus et al.'s
            hard 2.5 σ: on simulated RDD-like logs and the real Boreas scan it lowered
            the Doppler velocity error (``docs/estimators.md``).
    """

    option_label: ClassVar[str] = "denoise"

    sigma_bins: float = setting(15.0, above=0)
    z_q: float = setting(1.0, at_least=0)
    soft: bool = True


#: Denoising for :func:`detect_chirp`: Lisus et al.'s hard 2.5 σ, which keeps only clear
#: reflectors, so the parity test sees few but unambiguous correlation peaks.
CHIRP_DETECTION_DENOISE = DenoiseSettings(z_q=2.5, soft=False)


def _next_fast_len(n: int) -> int:
    """The smallest 5-smooth integer ``>= n`` (``scipy.fft.next_fast_len(n, real=True)``).

    Here rather than from scipy: importing ``scipy.fft`` costs ~0.3 s of start-up.
    """
    best = 2 * max(int(n), 1)
    p5 = 1
    while p5 < 2 * n:
        p35 = p5
        while p35 < 2 * n:
            m = p35
            while m < n:
                m *= 2
            best = min(best, m)
            p35 *= 3
        p5 *= 5
    return best


def _xp(x: Any) -> Any:
    """The array library of ``x``: ``numpy`` for arrays, ``torch`` for tensors."""
    if isinstance(x, np.ndarray):
        return np
    import torch

    return torch


@functools.lru_cache(maxsize=32)
def _transfer(m: int, sig: float, kind: Any) -> Any:
    """The Gaussian's transfer function on the ``rfft`` frequencies of length ``m``.

    Cached per (length, σ, array kind): the Doppler stage asks for the same one every
    scan. ``kind`` is ``None`` for NumPy (float64), else a torch ``(dtype, device)``.
    Callers must not modify the result.
    """
    if kind is None:
        freq = np.fft.rfftfreq(m)
        return np.exp(-2.0 * (np.pi * sig) ** 2 * freq * freq)
    import torch

    freq = torch.fft.rfftfreq(m, dtype=kind[0], device=kind[1])
    return torch.exp(-2.0 * (np.pi * sig) ** 2 * freq * freq)


def _floor(x: torch.Tensor | NDArray[np.float32], sigma_bins: float) -> Any:
    """Each row of ``x`` smoothed by a Gaussian of σ = ``sigma_bins`` (see :func:`_floor_full`)."""
    full, pad = _floor_full(x, sigma_bins)
    return full[:, pad : pad + x.shape[-1]]


def _floor_full(x: torch.Tensor | NDArray[np.float32], sigma_bins: float) -> tuple[Any, int]:
    """Each row smoothed by a Gaussian of σ = ``sigma_bins``: the slowly varying floor.

    A convolution, so shift-invariant: two rows that show the same targets ``s`` bins
    apart get floors ``s`` bins apart, and their difference after floor removal is the
    same shifted profile. (The earlier block-mean floor was not: up and down rows shared
    an unshifted piecewise-linear floor whose residue added a zero-lag component to
    their correlation and shrank the measured Doppler shift, a −0.3 % scale bias in v_x.)
    The Gaussian is applied by FFT, exactly (its transfer function), on rows padded by
    4σ with their end values (zeros beyond, up to the FFT length ``m``) so the circular
    wrap-around meets no edge. Returns ``(a, m)`` rows whose ``[pad, pad + n)`` columns
    are the floor, and ``pad``.
    """
    xp = _xp(x)
    a, n = x.shape
    sig = max(float(sigma_bins), 1e-3)
    pad = max(1, int(np.ceil(4.0 * sig)))
    m = _next_fast_len(n + 2 * pad)  # the period that defines the floor
    size, over, tail = m, 0, 0
    if m % 2:
        # Odd lengths are slow real FFTs (MKL: 3645 costs ~1.6× 3840). The same floor
        # from an even length: the kept columns only see the m-periodic padded rows
        # within ``reach`` = 8σ of them (the Gaussian's weight beyond is < 2e-15), so
        # a longer buffer that holds those values at the same circular offsets, i.e.
        # the period's first ``over`` values again after it and its last ``tail``
        # values wrapped to the end, gives the same result.
        reach = 2 * pad
        over, tail = max(0, n + pad + reach - m), reach - pad
        size = 2 * _next_fast_len(-(-max(m + over + tail, n + 2 * reach) // 2))
    if xp is np:  # float64: NumPy's float32 FFT is no faster, here ~2× slower
        padded = np.zeros((a, size))
        kind = None
    else:
        padded = x.new_empty((a, size))
        kind = (x.dtype, x.device)
    # One buffer at the FFT length, filled in place (no pad copy, no padding in rfft).
    padded[:, pad : pad + n] = x
    padded[:, :pad] = x[:, :1]
    padded[:, pad + n : n + 2 * pad] = x[:, -1:]
    if xp is not np:
        padded[:, n + 2 * pad :] = 0.0
    if size != m:
        padded[:, m : m + over] = padded[:, :over]
        padded[:, size - tail :] = padded[:, m - tail : m]
    spec = xp.fft.rfft(padded, axis=-1) if xp is np else xp.fft.rfft(padded, dim=-1)
    spec *= _transfer(size, sig, kind)
    full = xp.fft.irfft(spec, size, -1)
    return full, pad


def _denoise_rows(x: Any, cfg: DenoiseSettings) -> Any:
    """Cen-2018-style denoising of ``(A, B)`` rows in ``x``'s array library.

    Tensors stay in their dtype (float32 on the hot path); NumPy rows are processed,
    and returned, as float64.
    """
    xp = _xp(x)
    n = x.shape[-1]
    full, pad = _floor_full(x, cfg.sigma_bins)
    hp = x - full[:, pad : pad + n]  # contiguous: the profiles' one copy
    # Noise σ from the values below the floor: targets only add power, so the lower half
    # is noise alone; for symmetric noise E[min(q, 0)²] = σ²/2, so σ = √(2/n)·‖min(q, 0)‖.
    below = full[:, :n]  # the floor's buffer, free now, as scratch
    xp.minimum(hp, 0.0, out=below) if xp is np else xp.clamp(hp, max=0.0, out=below)
    norm = np.linalg.norm(below, axis=-1) if xp is np else xp.linalg.vector_norm(below, dim=-1)
    sigma = (norm * np.sqrt(2.0 / n))[:, None]
    thr = cfg.z_q * sigma.clip(min=1e-6)
    if cfg.soft:
        hp -= thr
        return xp.clip(hp, 0.0, None, out=hp) if xp is np else hp.clamp_(min=0.0)
    hp[hp <= thr] = 0.0
    return hp


def denoise_profiles_tensor(
    x: torch.Tensor, settings: DenoiseSettings | None = None
) -> torch.Tensor:
    """Cen-2018-style denoising of ``(A, B)`` float rows (torch; see :func:`denoise_profiles`)."""
    return _denoise_rows(x, settings or DenoiseSettings())


def denoise_profiles(
    power: NDArray[np.floating], settings: DenoiseSettings | None = None
) -> NDArray[np.float32]:
    """Cen-2018-style denoising of polar rows (NumPy; torch is not imported).

    Removes each row's slowly varying floor (a Gaussian-smoothed copy, ``sigma_bins``),
    then keeps only what stands more than ``z_q`` noise standard deviations above it
    (σ estimated from the values below the floor), so cross-correlation sees the
    reflectors rather than the noise floor (``settings``: :class:`DenoiseSettings`,
    defaults when ``None``). With ``soft`` the threshold is subtracted
    (``max(q − z_q σ, 0)``, a soft threshold) instead of cutting at it: the profile
    stays continuous, which matters for speckled returns whose peaks straddle the
    threshold.
    """
    x = np.asarray(power, dtype=np.float64)
    squeeze = x.ndim == 1
    rows = x[None] if squeeze else x.reshape(-1, x.shape[-1])
    out = _denoise_rows(rows, settings or DenoiseSettings()).astype(np.float32)
    return out[0] if squeeze else out.reshape(x.shape)


def row_pair_shifts(
    profiles: torch.Tensor | ArrayLike,
    first: ArrayLike,
    second: ArrayLike,
    max_lag: int,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Range shift of row ``second[k]`` relative to row ``first[k]`` of ``profiles`` (bins).

    Each row is Fourier transformed once (one batched ``rfft``), however many pairs it
    belongs to, so matching every neighbouring pair of a scan costs one forward
    transform per row and one inverse per pair. A torch tensor is transformed by torch
    (on its device, in its dtype), and only the small (pairs × lags) correlation window
    is searched for its peak in NumPy, in the same dtype; anything else as a float64
    NumPy array, without importing torch. Semantics as :func:`pair_shifts`.
    """
    is_tensor = "torch" in sys.modules and isinstance(profiles, sys.modules["torch"].Tensor)
    x = profiles if is_tensor else np.asarray(profiles, dtype=np.float64)
    xp = _xp(x)
    fi = np.asarray(first, dtype=np.int64)
    se = np.asarray(second, dtype=np.int64)
    lag = int(max_lag)
    nfft = _next_fast_len(x.shape[-1] + lag + 1)
    spec = xp.fft.rfft(x, nfft, -1)
    # √energy of each row, one fused pass
    rms = np.linalg.norm(x, axis=-1) if xp is np else xp.linalg.vector_norm(x, dim=-1)
    if fi.size and np.all(se == fi + 1) and np.all(np.diff(fi) == 1):
        # Consecutive rows (the usual case): slices instead of gathers.
        s0, s1 = int(fi[0]), int(fi[-1]) + 1
        # b · conj(a), not conj(a) · b: the same products, but torch resolves a lazy
        # conjugate in the second factor faster (~0.65 vs ~1.0 ms at 399 × 1001 bins).
        prod = spec[s0 + 1 : s1 + 1] * xp.conj(spec[s0:s1])
        na, nb = rms[s0:s1], rms[s0 + 1 : s1 + 1]
    else:
        i, j = (fi, se) if xp is np else (xp.from_numpy(fi), xp.from_numpy(se))
        prod = spec[j] * xp.conj(spec[i])
        na, nb = rms[i], rms[j]
    # corr[k] = Σ_r a[r] · b[r + k]: its peak is at the shift of b relative to a.
    corr = xp.fft.irfft(prod, nfft, -1)
    window = xp.concatenate([corr[:, nfft - lag :], corr[:, : lag + 1]], 1)
    norm = na * nb
    window = window / norm.clip(min=1e-12)[:, None]
    if xp is not np:
        # The peak search on the small (pairs × lags) window in NumPy, in the window's
        # dtype: the same arithmetic, with a fraction of torch's per-operation overhead.
        window, norm = (v.detach().cpu().numpy() for v in (window, norm))
        xp = np
    lags = np.arange(-lag, lag + 1).astype(window.dtype)
    w = window.shape[-1]
    k = window.argmax(-1)
    rows = xp.arange(window.shape[0])
    peak = window[rows, k]
    ym = window[rows, (k - 1).clip(0, w - 1)]
    yp = window[rows, (k + 1).clip(0, w - 1)]
    denom = ym - 2 * peak + yp
    ok = (denom < 0) & (k > 0) & (k < w - 1)
    delta = xp.where(ok, 0.5 * (ym - yp) / xp.where(ok, denom, -1.0), 0.0).clip(-0.5, 0.5)
    shift = lags[k] + delta  # in the window's float dtype
    # Ambiguity: the best *other local maximum* more than 2 bins from the peak. The
    # shoulder of a broad main lobe (extended targets) is not a rival alignment. The
    # window's two ends are never local maxima.
    inner = window[:, 1:-1]
    far = abs(lags[None, 1:-1] - lags[k][:, None]) > 2
    is_max = (inner > window[:, :-2]) & (inner >= window[:, 2:])
    second_peak = xp.amax(xp.where(far & is_max, inner, -np.inf), -1)
    second_peak = xp.where(xp.isfinite(second_peak), second_peak, 0.0)
    dead = norm <= 1e-12
    shift = xp.where(dead, 0.0, shift)
    peak = xp.where(dead, 0.0, peak)
    return tuple(_float64(v) for v in (shift, peak, second_peak))  # type: ignore[return-value]


def _float64(v: Any) -> NDArray[np.float64]:
    """A NumPy float64 copy of an array or (CPU or device) tensor."""
    if isinstance(v, np.ndarray):
        return v.astype(np.float64)
    return v.double().cpu().numpy()


def pair_shifts(
    a: NDArray[np.floating], b: NDArray[np.floating], max_lag: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Range shift of each row of ``b`` relative to the same row of ``a`` (bins).

    ``b[i](r) ≈ a[i](r − shift[i])``: a positive shift means ``b`` sees things further.
    Uses FFT cross-correlation, normalised by the rows' energies, searched over
    ``|lag| <= max_lag`` with parabolic sub-bin refinement.

    Returns:
        ``(shift, peak, second)``: the shift (bins), the normalised correlation at the
        peak (≤ 1), and the best other local maximum of the correlation more than 2 bins
        away from the peak (0 if none; for ambiguity tests: a rival alignment, not the
        shoulder of a broad main lobe). Rows with no energy get shift 0 and peak 0.

    """
    a = np.asarray(a, dtype=np.float32)
    b = np.asarray(b, dtype=np.float32)
    n = a.shape[0]
    both = np.concatenate([a, b], axis=0)
    return row_pair_shifts(both, np.arange(n), np.arange(n, 2 * n), max_lag)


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
        _denoise_rows(scan.power_float[:, lo:hi], CHIRP_DETECTION_DENOISE)
        if hi > lo + 8
        else np.zeros((scan.num_azimuths, 8))
    )
    max_lag = max(1, int(np.ceil(max_shift_m / scan.bin_size_m)))
    rows = np.arange(prof.shape[0] - 1)
    shift, peak, _ = row_pair_shifts(prof, rows, rows + 1, max_lag)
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
