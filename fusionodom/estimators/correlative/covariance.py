"""The translation covariance of a correlation volume, for a sub-pixel peak.

The estimate is the sub-pixel location of the highest peak of ``C_xy``. Its error has
two parts, and the covariance adds them:

* **where within the peak** (precision). About its maximum the correlation is
  ``C(t) ≈ C* − ½ δᵀ H δ`` with ``H = −∇²C`` (m⁻², central differences on the 3 × 3
  neighbourhood). For a correlation of two noisy images the error of the peak location
  scales as the correlation's noise over its curvature; the noise of a normalised
  correlation grows with ``1 − C*`` (what the two images do not share), so

      Σ_peak = τ_p (1 − C*) H⁻¹,

  with ``τ_p`` a calibrated constant (the estimator's ``covariance_temperature``).
  Unlike the grid's second moments plus a pixel's quantisation ``Δ²/12`` (the covariance
  before: σ ≥ 0.14 m at 0.5 m pixels, five times the sub-pixel peak's real error on
  feature-rich scenes), this does not depend on the pixel size. Where ``H`` is not
  positive definite (a ridge, a saddle, a peak on the border) ``Σ_peak = Δ²/12 · I``.
* **which peak** (ambiguity). A tunnel's ridge along the track has many local maxima of
  nearly the same height; the highest may be the wrong one. Each local maximum ``i``
  (3 × 3) of height ``C_i`` at ``t_i`` is the true one with probability
  ``softmax(C_i / τ)`` (τ: the matcher's own temperature), and the estimate ``t*`` is
  then off by ``t* − t_i``:

      Σ_modes = Σ_i p_i (t_i − t*)(t_i − t*)ᵀ.

  A single clear peak gives ``Σ_modes ≈ 0``.

Both need a peak the grid resolves only as one pixel: the peak's own spread at the
matcher's temperature, ``τ H⁻¹``, below a pixel (``Δ²``). A broader surface — a smooth
ridge or a hill several pixels wide, such as the correlation of a scene invariant along
the track, whose single maximum sits wherever the images' overlap puts it — is
described by the grid itself: the second moments of ``softmax(C_xy / τ)`` plus the
pixel's ``Δ²/12`` (the covariance before the sub-pixel model).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import maximum_filter

from fusionodom.core.grids import softmax
from fusionodom.errors import check_positive

__all__ = ["peak_hessian", "translation_covariance"]


def _grid_covariance(v: NDArray[np.float64], s: NDArray[np.float64], tau: float) -> NDArray:
    """Second moments of ``softmax(v / τ)`` over the grid ``s × s`` about its mean."""
    p = softmax(v.reshape(-1), tau).reshape(v.shape)
    px, py = p.sum(1), p.sum(0)
    dx, dy = s - px @ s, s - py @ s
    cxy = float(dx @ p @ dy)
    return np.array([[float(px @ dx**2), cxy], [cxy, float(py @ dy**2)]])


def peak_hessian(volume: ArrayLike, resolution: float) -> NDArray[np.float64] | None:
    """``H = −∇²C`` at the integer arg-max of ``volume`` (axes t_x, t_y; m⁻²).

    ``None`` where the arg-max is on the border or ``H`` is not positive definite
    (a ridge or a saddle: no peak to approximate).
    """
    v = np.asarray(volume, dtype=np.float64)
    r, c = np.unravel_index(int(np.argmax(v)), v.shape)
    if not (0 < r < v.shape[0] - 1 and 0 < c < v.shape[1] - 1):
        return None
    y0 = v[r, c]
    hrr = v[r + 1, c] - 2.0 * y0 + v[r - 1, c]
    hcc = v[r, c + 1] - 2.0 * y0 + v[r, c - 1]
    hrc = 0.25 * (v[r + 1, c + 1] - v[r + 1, c - 1] - v[r - 1, c + 1] + v[r - 1, c - 1])
    h = -np.array([[hrr, hrc], [hrc, hcc]]) / resolution**2
    if not (h[0, 0] > 0 and np.linalg.det(h) > 0):
        return None
    return h


def translation_covariance(
    volume: ArrayLike, support: ArrayLike, temperature: float, peak_temperature: float
) -> NDArray[np.float64]:
    """``Σ_peak + Σ_modes`` (m²) of the highest peak of a volume on ``support`` (m).

    Args:
        volume: ``(n, n)`` normalised correlation volume (≤ 1), rows t_x, columns t_y
            (both ``support``).
        support: ``(n,)`` ascending, evenly spaced shift values (m).
        temperature: τ of the peaks' probabilities (correlation units).
        peak_temperature: calibrated ``τ_p`` of the peak's precision.

    Returns:
        ``(2, 2)`` covariance; see the module docstring.
    """
    check_positive("covariance temperature", temperature)
    check_positive("covariance peak temperature", peak_temperature)
    v = np.asarray(volume, dtype=np.float64)
    s = np.asarray(support, dtype=np.float64)
    res = float(s[1] - s[0])
    h = peak_hessian(v, res)
    if h is None or np.linalg.eigvalsh(temperature * np.linalg.inv(h)).max() > res * res:
        return _grid_covariance(v, s, temperature) + res * res / 12.0 * np.eye(2)
    # A perfect match (C* = 1) keeps a tiny positive variance: fusers invert Σ.
    peak = peak_temperature * max(1.0 - float(v.max()), 1e-6) * np.linalg.inv(h)
    r, c = np.nonzero(v == maximum_filter(v, size=3, mode="nearest"))
    p = softmax(v[r, c], temperature)
    r0, c0 = np.unravel_index(int(np.argmax(v)), v.shape)
    d = np.stack([s[r] - s[r0], s[c] - s[c0]], axis=1)
    return peak + (d * p[:, None]).T @ d
