"""The correlative translation covariance against closed forms on synthetic volumes."""

import numpy as np
import pytest

from fusionodom.errors import ConfigError
from fusionodom.estimators.correlative.covariance import peak_hessian, translation_covariance

RES = 0.5
SUPPORT = (np.arange(33) - 16) * RES  # ±8 m at 0.5 m, as the default search window
H = np.array([[40.0, 6.0], [6.0, 25.0]])


def quadratic(h=H, centre=(0.1, -0.05), c0=0.8):
    """C(t) = c0 − ½ (t − c)ᵀ H (t − c) on the grid (rows t_x, columns t_y)."""
    tx, ty = np.meshgrid(SUPPORT - centre[0], SUPPORT - centre[1], indexing="ij")
    d = np.stack([tx, ty], -1)
    return c0 - 0.5 * np.einsum("...i,ij,...j->...", d, np.asarray(h), d)


def test_hessian_of_a_quadratic_is_exact():
    np.testing.assert_allclose(peak_hessian(quadratic(), RES), H, rtol=1e-10)


def test_single_peak_gives_the_precision_term_not_a_pixel():
    # One local maximum: no ambiguity, Σ = τ_p (1 − C*) H⁻¹ exactly (the finite
    # differences of a quadratic are exact), far below the pixel's Δ²/12.
    vol = quadratic(c0=0.8)
    c_star = vol.max()
    cov = translation_covariance(vol, SUPPORT, 0.02, 0.003)
    np.testing.assert_allclose(cov, 0.003 * (1 - c_star) * np.linalg.inv(H), rtol=1e-9)
    assert cov[0, 0] < RES**2 / 12 / 10


def test_two_equal_peaks_add_half_their_separation_squared():
    # Two equal, separate peaks 3 m apart along t_x: each is the true one with p = ½,
    # so the ambiguity term is ½ · 3² on t_x; t_y keeps only the precision term.
    vol = np.maximum(quadratic(centre=(-1.5, 0.0)), quadratic(centre=(1.5, 0.0)))
    cov = translation_covariance(vol, SUPPORT, 0.02, 0.003)
    precision = 0.003 * (1 - vol.max()) * np.linalg.inv(H)
    assert cov[0, 0] == pytest.approx(0.5 * 3.0**2 + precision[0, 0], rel=1e-6)
    assert cov[1, 1] == pytest.approx(precision[1, 1], rel=1e-6)


def test_ridge_along_track_spreads_over_the_window():
    # A tunnel: C constant along t_x, peaked across: no positive-definite H, so the grid
    # describes it: uniform over the 33 values along t_x, plus a pixel's Δ²/12.
    vol = np.tile(np.exp(-0.5 * (SUPPORT / 0.3) ** 2), (SUPPORT.size, 1))
    assert peak_hessian(vol, RES) is None
    cov = translation_covariance(vol, SUPPORT, 0.02, 0.003)
    uniform = (SUPPORT.size**2 - 1) * RES**2 / 12
    assert cov[0, 0] == pytest.approx(uniform + RES**2 / 12, rel=1e-9)
    assert cov[1, 1] < RES**2 / 6


def test_bad_temperature():
    with pytest.raises(ConfigError, match="temperature"):
        translation_covariance(np.zeros((3, 3)), SUPPORT[:3], 0.02, 0.0)


def test_broad_hill_is_read_from_the_grid():
    # τ H⁻¹ = (1.5 m)² and (1 m)², wider than a pixel: the grid's moments (a sampled
    # Gaussian of σ ≥ 2 px has the continuous variance) plus the pixel's Δ²/12.
    h = np.diag([0.02 / 1.5**2, 0.02 / 1.0**2])
    cov = translation_covariance(quadratic(h), SUPPORT, 0.02, 0.003)
    np.testing.assert_allclose(np.diag(cov), [1.5**2 + RES**2 / 12, 1.0 + RES**2 / 12], rtol=1e-3)
