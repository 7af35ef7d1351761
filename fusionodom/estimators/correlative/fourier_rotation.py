"""Rotation from the translation-invariant magnitude of the 2-D Fourier transform.

After Weston et al., "Fast-MbyM" (2022), as used in Section IV-A of the paper. With
the relative pose ``(t, θ)`` of the current scan in the previous scan's frame, a static
scene obeys ``Z_t(p) = Z_{t−1}(R p + t)``. Substituting ``q = R p + t`` in the Fourier
integral gives ``F_t(k) = e^{i(Rk)·t} F_{t−1}(R k)``, so the magnitudes satisfy

    |F_t|(k) = |F_{t−1}|(R k):

the translation disappears and the rotation survives. In polar frequency coordinates
``k = ρ (cos φ, sin φ)`` this is a circular shift, ``M_t(ρ, φ) = M_{t−1}(ρ, φ + θ)``,
found as the peak of the circular cross-correlation over angle

    c(s) = Σ_ρ Σ_φ M̃_t(ρ, φ) · M̃_{t−1}(ρ, φ + s),

with ``M̃`` the log-magnitude normalised per radius (zero mean, unit variance over φ,
so every frequency band counts equally). The magnitude of a real image's spectrum is
point-symmetric, ``|F|(−k) = |F|(k)``, so ``c`` has period π: the peak fixes θ only up
to 180°, which the matcher resolves by trying the translation correlation for both.

The spectrum of a scene of many reflectors is a speckle pattern whose grains are about
one frequency pixel wide (the inverse of the image extent). Sampled bilinearly on the
polar grid, such an under-resolved pattern correlates best where the two scans' sample
points coincide on the Cartesian frequency grid, i.e. at s = 0, which pulls small
rotations towards zero (about half of a 0.3° rotation at 256 px). Smoothing the power
spectrum with a small Gaussian (``blur_px``, equivalently a Gaussian envelope on the
autocorrelation) and optionally zero-padding the transform (finer frequency sampling)
makes the polar resampling accurate and removes that bias.

The half plane ``k_y ≥ 0`` (``φ ∈ [0, π)``) is exactly what ``rfft2`` returns, so one
``rfft2`` per scan serves both the rotation and (cached) the translation search.
Spectrum pixel ``(u, v)`` of an ``N × N`` image (``u`` rows, fft-shifted) is the
frequency ``(k_x, k_y) ∝ (N/2 − u, v)``: the same orientation as the image itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import torch
import torch.nn.functional as nnf
from torch import Tensor

from fusionodom.estimators.correlative.peaks import refine_peak_1d

__all__ = [
    "PolarSpectrumSpec",
    "smooth_half_power",
    "polar_log_spectrum",
    "rotation_scores",
    "RotationResult",
    "estimate_rotation",
]


@dataclass(frozen=True)
class PolarSpectrumSpec:
    """How the magnitude spectrum is resampled to polar coordinates.

    Attributes:
        size: transform size (pixels): the image size ``N`` times the zero-padding factor.
        n_angles: angular samples over ``[0, π)``; the rotation grid step is ``π / n_angles``.
        min_radius_frac: lowest frequency used, as a fraction of Nyquist (skips the DC
            region, which holds the scene's overall shape and the taper).
        max_radius_frac: highest frequency used, as a fraction of Nyquist (the highest
            bands hold pixel-grid aliasing that does not rotate with the scene).
        blur_px: σ (frequency pixels) of the Gaussian smoothing of the power spectrum;
            0 disables it.
    """

    size: int
    n_angles: int
    min_radius_frac: float
    max_radius_frac: float
    blur_px: float = 1.0

    @property
    def radii(self) -> Tensor:
        """``(n_r,)`` sampled radii in frequency pixels, one pixel apart."""
        half = self.size / 2.0
        lo = max(1.0, self.min_radius_frac * half)
        hi = min(half - 1.0, self.max_radius_frac * half)
        n = max(2, int(round(hi - lo)) + 1)
        return torch.linspace(lo, hi, n, dtype=torch.float64)

    @property
    def angle_step(self) -> float:
        """Angular step of the rotation grid (rad)."""
        return torch.pi / self.n_angles


@lru_cache(maxsize=16)
def _polar_grid_cpu(spec: PolarSpectrumSpec) -> Tensor:
    """``(1, n_r, n_angles, 2)`` ``grid_sample`` coordinates into the shifted half spectrum."""
    n = spec.size
    rho = spec.radii
    phi = torch.arange(spec.n_angles, dtype=torch.float64) * spec.angle_step
    kx = rho[:, None] * torch.cos(phi)[None, :]
    ky = rho[:, None] * torch.sin(phi)[None, :]
    row = n / 2.0 - kx  # fft-shifted rows: u = N/2 is the zero frequency
    col = ky  # rfft2 columns: v = 0 … N/2
    width = n // 2 + 1
    gx = (2.0 * col + 1.0) / width - 1.0
    gy = (2.0 * row + 1.0) / n - 1.0
    return torch.stack([gx, gy], -1)[None]


@lru_cache(maxsize=16)
def _gauss_taps_cpu(sigma: float) -> Tensor:
    r = max(1, int(math.ceil(3.0 * sigma)))
    x = torch.arange(-r, r + 1, dtype=torch.float64)
    k = torch.exp(-0.5 * (x / sigma) ** 2)
    return k / k.sum()


def smooth_half_power(power: Tensor, sigma: float) -> Tensor:
    """Gaussian smoothing of a row-shifted half power spectrum ``(B, N, N/2 + 1)``.

    The missing half plane is the point reflection of the stored one, ``P(−k) = P(k)``:
    the columns left of ``k_y = 0`` are stored columns ``1 … r`` mirrored in ``k_y``
    with rows ``i → (N − i) mod N``, and likewise the columns beyond ``k_y = N/2``
    (which alias to ``k_y − N``). Rows wrap around (the spectrum is periodic). The
    result equals smoothing the full plane, restricted to the stored half.
    """
    taps = _gauss_taps_cpu(float(sigma)).to(device=power.device, dtype=power.dtype)
    r = (taps.numel() - 1) // 2
    b, n, w = power.shape
    flipped = power[:, (n - torch.arange(n, device=power.device)) % n]
    left = flipped[:, :, 1 : r + 1].flip(-1)
    right = flipped[:, :, w - 1 - r : w - 1].flip(-1)
    x = torch.cat([left, power, right], dim=-1)  # (B, N, w + 2r)
    x = nnf.pad(x[:, None], (0, 0, r, r), mode="circular")[:, 0]  # (B, N + 2r, w + 2r)
    x = nnf.conv1d(x.transpose(1, 2).reshape(-1, 1, n + 2 * r), taps[None, None])
    x = x.reshape(b, w + 2 * r, n).transpose(1, 2)  # rows smoothed: (B, N, w + 2r)
    x = nnf.conv1d(x.reshape(-1, 1, w + 2 * r), taps[None, None]).reshape(b, n, w)
    return x


def polar_log_spectrum(spectrum: Tensor, spec: PolarSpectrumSpec) -> Tensor:
    """Polar, per-radius normalised log-magnitude of half spectra.

    Args:
        spectrum: ``(B, S, S/2 + 1)`` complex ``rfft2`` of prepared images
            (``S = spec.size``).
        spec: the polar sampling.

    Returns:
        ``(B, n_r, n_angles)`` real features ``M̃(ρ, φ)``, zero mean and unit variance
        along φ for each ρ.
    """
    power = torch.fft.fftshift(spectrum.real.square() + spectrum.imag.square(), dim=-2)
    if spec.blur_px > 0:
        power = smooth_half_power(power, spec.blur_px)
    mag = torch.log1p(power.clamp_min(0).sqrt())
    grid = _polar_grid_cpu(spec).to(device=mag.device, dtype=mag.dtype)
    grid = grid.expand(mag.shape[0], -1, -1, -1)
    polar = nnf.grid_sample(
        mag[:, None], grid, mode="bilinear", padding_mode="border", align_corners=False
    )[:, 0]
    polar = polar - polar.mean(-1, keepdim=True)
    return polar / polar.pow(2).mean(-1, keepdim=True).add(1e-12).sqrt()


def rotation_scores(features_prev: Tensor, features_cur: Tensor) -> Tensor:
    """Normalised circular cross-correlation over angle, ``c(s_j)``, ``s_j = j π / n``.

    ``c(s) = (1 / (n_r n_φ)) Σ_ρ Σ_φ M̃_cur(ρ, φ) M̃_prev(ρ, φ + s)`` in ``[−1, 1]``, computed
    with FFTs along φ. Its peak is the rotation θ of the current scan relative to the
    previous one (modulo π).

    Args:
        features_prev: ``(B, n_r, n_angles)`` from :func:`polar_log_spectrum`.
        features_cur: the same for the current scans.

    Returns:
        ``(B, n_angles)`` scores.
    """
    n = features_prev.shape[-1]
    fp = torch.fft.rfft(features_prev, dim=-1)
    fc = torch.fft.rfft(features_cur, dim=-1)
    corr = torch.fft.irfft(torch.conj(fc) * fp, n=n, dim=-1)
    return corr.mean(-2) / n


@dataclass(frozen=True, eq=False)
class RotationResult:
    """The rotation search of a batch.

    Attributes:
        theta: ``(B,)`` rotation (rad) in ``[−π/2, π/2)``, clockwise seen from above,
            of the current scan relative to the previous one; modulo π.
        scores: ``(B, n_angles)`` correlation ``c(s)`` for ``s = j·step``, ``j = 0…n−1``.
        step: grid step (rad).
        peak: ``(B,)`` the maximum of ``scores``.
    """

    theta: Tensor
    scores: Tensor
    step: float
    peak: Tensor


def estimate_rotation(features_prev: Tensor, features_cur: Tensor, step: float) -> RotationResult:
    """Rotation (mod π) from polar spectra, with parabolic sub-bin refinement."""
    scores = rotation_scores(features_prev, features_cur)
    k, off, peak = refine_peak_1d(scores, circular=True)
    theta = (k.to(scores.dtype) + off) * step
    half = torch.pi / 2.0
    theta = torch.remainder(theta + half, torch.pi) - half
    return RotationResult(theta=theta, scores=scores, step=step, peak=peak)
