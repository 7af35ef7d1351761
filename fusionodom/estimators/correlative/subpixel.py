"""Unbiased sub-pixel peaks by matrix-multiply DFT upsampling of the cross-power spectrum.

After Guizar-Sicairos, Thurman and Fienup, "Efficient subpixel image registration
algorithms", Opt. Lett. 33(2), 2008. The circular cross-correlation of two ``N × N``
images is the inverse DFT of their cross-power spectrum ``X = F_a · conj(F_b)``; being a
trigonometric polynomial it can be evaluated at *any* shift, not just at integers:

    c(ρ, κ) = (1/N²) Σ_u Σ_v X(u, v) e^{2πi (u ρ + v κ) / N},

with signed frequencies ``u, v ∈ [−N/2, N/2)`` (the band-limited interpolant). On a
``P × P`` grid of step ``1/U`` around the integer peak this is two small matrix
products, ``E_r · X · E_c``, costing ``O(P N²)`` instead of the ``O(U² N² log N)`` of an
upsampled FFT. The peak of the upsampled surface is then refined by a parabola over its
``1/U`` neighbours, whose residual bias is ``U`` times smaller than the 0.05–0.1 px
pixel-locking of a parabola or quadratic fitted to integer samples (the correlation
peak of a radar scan is neither parabolic nor symmetric).

For ``rfft`` half spectra (real images) the sum over the missing half plane is the
complex conjugate of the stored one, so ``c = Re Σ_{v ≥ 0} w_v X(u, v) e^{…}`` with
``w_0 = w_{N/2} = 1`` and ``w_v = 2`` otherwise.

Everything is a torch operation: the refined location is differentiable in the spectra
(and so in the images and a mask), apart from the piecewise-constant arg-max choices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import torch
from torch import Tensor

from fusionodom.errors import CheckedSettings, setting
from fusionodom.estimators.correlative.peaks import parabolic_offset, refine_peak_2d

__all__ = [
    "SubpixelSettings",
    "half_spectrum_weights",
    "upsampled_correlation_2d",
    "upsampled_correlation_1d",
    "refine_translation_peak",
    "refine_rotation_peak",
]


@dataclass(frozen=True, kw_only=True)
class SubpixelSettings(CheckedSettings):
    """How translation and rotation peaks are located below one grid step.

    Attributes:
        upsample: upsampling factor ``U`` of the local DFT (grid step ``1/U`` px or bin);
            1 keeps the quadratic fit on the integer grid (the old behaviour).
        radius: half-width of the upsampled neighbourhood (grid steps of the coarse
            grid) around the integer peak; 1.5 contains the true peak with margin.
    """

    option_label: ClassVar[str] = "subpixel"

    upsample: int = setting(16, at_least=1, integer=True)
    radius: float = setting(1.5, above=0.5, at_most=8, note="grid steps")

    @property
    def enabled(self) -> bool:
        """Whether DFT upsampling is used."""
        return self.upsample > 1

    def offsets(self, device: torch.device, dtype: torch.dtype) -> Tensor:
        """``(P,)`` offsets (coarse steps) of the fine grid, ``j / U`` for ``|j| ≤ radius·U``."""
        m = int(math.floor(self.radius * self.upsample))
        return torch.arange(-m, m + 1, device=device, dtype=dtype) / self.upsample


def half_spectrum_weights(n: int, device: torch.device, dtype: torch.dtype) -> Tensor:
    """``(n//2 + 1,)`` multiplicities of the ``rfft`` columns in the full spectrum."""
    w = torch.full((n // 2 + 1,), 2.0, device=device, dtype=dtype)
    w[0] = 1.0
    if n % 2 == 0:
        w[-1] = 1.0
    return w


def _signed_freqs(n: int, device: torch.device, dtype: torch.dtype) -> Tensor:
    return torch.fft.fftfreq(n, d=1.0 / n, device=device).to(dtype)


def upsampled_correlation_2d(cross: Tensor, size: int, rows: Tensor, cols: Tensor) -> Tensor:
    """Circular cross-correlation at fractional positions, from its half spectrum.

    Args:
        cross: ``(B, N, N/2 + 1)`` complex cross-power spectrum (``rfft2`` layout).
        size: ``N``.
        rows: ``(B, P)`` row coordinates (pixels, any real value; periodic in ``N``).
        cols: ``(B, Q)`` column coordinates.

    Returns:
        ``(B, P, Q)`` real ``irfft2(cross)`` evaluated at ``(rows[p], cols[q])``.
    """
    real = rows.dtype
    u = _signed_freqs(size, cross.device, real)
    v = torch.arange(size // 2 + 1, device=cross.device, dtype=real)
    w = half_spectrum_weights(size, cross.device, real)
    er = torch.exp(
        torch.complex(torch.zeros((), dtype=real), 2 * math.pi / size * rows[..., None] * u)
    )
    ec = (
        torch.exp(
            torch.complex(
                torch.zeros((), dtype=real), 2 * math.pi / size * v[:, None] * cols[:, None, :]
            )
        )
        * w[:, None]
    )
    return (er @ cross @ ec).real / float(size * size)


def upsampled_correlation_1d(cross: Tensor, n: int, positions: Tensor) -> Tensor:
    """``irfft(cross, n)`` evaluated at fractional ``positions`` ``(B, P)`` → ``(B, P)``."""
    real = positions.dtype
    k = torch.arange(n // 2 + 1, device=cross.device, dtype=real)
    w = half_spectrum_weights(n, cross.device, real)
    e = torch.exp(
        torch.complex(torch.zeros((), dtype=real), 2 * math.pi / n * positions[..., None] * k)
    )
    return ((e * (cross * w)[:, None, :]).real.sum(-1)) / float(n)


def _fine_peak_1d(values: Tensor, offsets: Tensor) -> Tensor:
    """Arg-max of ``(B, P)`` samples at ``offsets`` with a parabola through its neighbours."""
    p = values.shape[-1]
    k = values.argmax(-1)
    km, kp = (k - 1).clamp(0, p - 1), (k + 1).clamp(0, p - 1)
    g = lambda i: values.gather(-1, i[:, None])[:, 0]  # noqa: E731
    off = parabolic_offset(g(km), g(k), g(kp))
    inside = (k > 0) & (k < p - 1)
    off = torch.where(inside, off, torch.zeros_like(off))
    step = offsets[1] - offsets[0]
    return offsets[k] + off * step


def refine_translation_peak(
    cross: Tensor, size: int, centre_rc: Tensor, settings: SubpixelSettings
) -> Tensor:
    """Sub-pixel location of a correlation peak near integer ``centre_rc``.

    The ``P × P`` neighbourhood (``P = 2·⌊radius·U⌋ + 1``) is evaluated in full by two
    matrix products and its maximum refined by the quadratic through its 3 × 3 fine
    neighbours (:func:`~.peaks.refine_peak_2d`), so peaks elongated along a diagonal are
    located as well as round ones.

    Args:
        cross: ``(B, N, N/2 + 1)`` cross-power spectrum, correlation ``c = irfft2(cross)``.
        size: ``N``.
        centre_rc: ``(B, 2)`` integer (row, col) of the arg-max in ``c``'s index space
            (signed or modulo ``N``).
        settings: the upsampling.

    Returns:
        ``(B, 2)`` refined ``(row, col)`` (differentiable in ``cross``).
    """
    # Double precision: the sums run over N² terms (float32 rounding would be ~1e-5 px).
    out_dtype, dtype = cross.real.dtype, torch.float64
    cross = cross.to(torch.complex128)
    offs = settings.offsets(cross.device, dtype)
    r0 = centre_rc[:, 0].to(dtype)
    c0 = centre_rc[:, 1].to(dtype)
    fine = upsampled_correlation_2d(cross, size, r0[:, None] + offs, c0[:, None] + offs)
    m = (offs.numel() - 1) // 2
    idx, off, _ = refine_peak_2d(fine)
    step = 1.0 / settings.upsample
    d = (idx.to(dtype) + off - m) * step
    return torch.stack([r0 + d[:, 0], c0 + d[:, 1]], -1).to(out_dtype)


def refine_rotation_peak(
    cross: Tensor, n: int, centre: Tensor, settings: SubpixelSettings
) -> Tensor:
    """Sub-bin location of a circular 1-D correlation peak near integer ``centre``.

    Args:
        cross: ``(B, n/2 + 1)`` half spectrum of the scores, ``scores = irfft(cross, n)``.
        n: number of bins.
        centre: ``(B,)`` integer arg-max.
        settings: the upsampling.

    Returns:
        ``(B,)`` refined position (bins, differentiable in ``cross``).
    """
    out_dtype, dtype = cross.real.dtype, torch.float64
    cross = cross.to(torch.complex128)
    offs = settings.offsets(cross.device, dtype)
    c0 = centre.to(dtype)
    vals = upsampled_correlation_1d(cross, n, c0[:, None] + offs)
    return (c0 + _fine_peak_1d(vals, offs)).to(out_dtype)
