"""Range-shift measurement between polar rows (fusionodom.radar.zigzag), against references."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.ndimage import gaussian_filter1d

from fusionodom.radar.zigzag import (
    DenoiseSettings,
    _floor,
    denoise_profiles,
    denoise_profiles_tensor,
    pair_shifts,
    row_pair_shifts,
)


def pulses(n, centres, width=2.0, amps=None):
    r = np.arange(n)[None, :]
    c = np.asarray(centres, float)[:, None]
    a = np.ones(len(centres)) if amps is None else np.asarray(amps, float)
    return (a[:, None] * np.exp(-0.5 * ((r - c) / width) ** 2)).sum(0)


def test_floor_matches_a_gaussian_filter_in_the_interior():
    n = 3000
    smooth = 30 * np.sin(np.arange(n) / 150.0) + np.linspace(0, 20, n)
    x = np.stack([smooth, smooth[::-1]]).astype(np.float32)
    ref = gaussian_filter1d(x.astype(np.float64), 15.0, axis=1, mode="nearest")
    got = _floor(torch.from_numpy(x), 15.0).numpy()
    inner = slice(60, n - 60)
    # The quadratic B-spline of the same variance: within 1 % on a smooth floor.
    assert np.abs(got - ref)[:, inner].max() < 0.01 * np.ptp(x)
    # Under sharp targets the decimated filter is not shift invariant: it deviates from
    # the Gaussian by a fraction of the (already small) smoothed target, never by more
    # than a small fraction (< 8 %) of the target itself.
    spikes = 60 * pulses(n, [700, 1400, 1417, 2300], width=2)
    y = (smooth + spikes)[None].astype(np.float32)
    ref = gaussian_filter1d(y.astype(np.float64), 15.0, axis=1, mode="nearest")
    got = _floor(torch.from_numpy(y), 15.0).numpy()
    assert np.abs(got - ref)[:, inner].max() < 0.08 * spikes.max()


def test_floor_short_rows_use_the_exact_gaussian():
    x = np.random.default_rng(1).random((3, 50)).astype(np.float32)
    ref = gaussian_filter1d(x.astype(np.float64), 15.0, axis=1, mode="nearest", truncate=3.0)
    np.testing.assert_allclose(_floor(torch.from_numpy(x), 15.0).numpy(), ref, atol=2e-2)


def test_denoise_keeps_targets_and_drops_noise():
    rng = np.random.default_rng(2)
    n = 4000
    noise = rng.standard_normal((50, n)) * 0.05 + 0.3
    targets = pulses(n, [500, 1500, 2500, 3500], width=2.0) * 0.8
    out = denoise_profiles(noise + targets[None], DenoiseSettings(z_q=2.5, soft=False))
    assert out.shape == (50, n) and out.dtype == np.float32
    on = np.zeros(n, bool)
    for c in (500, 1500, 2500, 3500):
        on[c - 1 : c + 2] = True
    assert (out[:, on] > 0).mean() > 0.99
    # Gaussian noise above 2.5 σ: 0.6 % of the bins (the pulse shoulders add a little).
    assert (out[:, ~on] > 0).mean() < 0.015


@pytest.mark.parametrize("shift", [-7.3, -0.4, 0.0, 2.25, 11.8])
def test_pair_shifts_sign_and_sub_bin_accuracy(shift):
    n = 512
    centres = np.array([60.0, 150.0, 260.0, 400.0])
    a = pulses(n, centres, width=2.5, amps=[1, 0.6, 0.8, 0.5])
    b = pulses(n, centres + shift, width=2.5, amps=[1, 0.6, 0.8, 0.5])  # b(r) = a(r − shift)
    s, peak, second = pair_shifts(a[None], b[None], max_lag=20)
    assert s[0] == pytest.approx(shift, abs=0.05)
    assert peak[0] > 0.99
    assert second[0] < 0.5 * peak[0]


def test_row_pair_shifts_slices_equal_gathers():
    rng = np.random.default_rng(3)
    prof = np.maximum(rng.standard_normal((9, 300)) - 1.5, 0).astype(np.float32)
    i = np.arange(8)
    fast = row_pair_shifts(prof, i, i + 1, 15)
    order = np.array([3, 0, 7, 1, 2, 4, 6, 5])
    slow = row_pair_shifts(prof, order, order + 1, 15)
    for f, s in zip(fast, slow, strict=True):
        np.testing.assert_allclose(f[order], s, rtol=1e-6, atol=1e-6)


def test_second_peak_is_a_rival_alignment_not_the_main_lobe_shoulder():
    n = 400
    broad = pulses(n, [200.0], width=12.0)
    _, peak, second = pair_shifts(broad[None], broad[None], max_lag=30)
    assert peak[0] == pytest.approx(1.0, abs=1e-4) and second[0] < 0.05
    # Two identical pulses 10 bins apart: shifting by ±10 aligns one of them.
    two = pulses(n, [200.0, 210.0], width=1.5)
    one = pulses(n, [200.0], width=1.5)
    _, peak, second = pair_shifts(one[None], two[None], max_lag=30)
    assert second[0] > 0.95 * peak[0]


def test_soft_threshold_subtracts_the_threshold():
    rng = np.random.default_rng(4)
    x = (rng.standard_normal((4, 2000)) * 0.05 + 0.3 + pulses(2000, [400, 1200]) * 0.8)[:, :]
    hard = denoise_profiles(x, DenoiseSettings(z_q=1.0, soft=False))
    soft = denoise_profiles(x, DenoiseSettings(z_q=1.0, soft=True))
    on = hard > 0
    assert np.all(soft[~on] == 0) and np.all(soft[on] >= 0)
    # Where kept, the soft value is the hard value minus the row's (constant) threshold.
    thr = (hard - soft)[on]
    rows = np.nonzero(on)[0]
    for r in range(4):
        t = thr[rows == r]
        assert np.ptp(t) < 1e-5 and t[0] > 0


@pytest.mark.parametrize("soft", [True, False])
def test_numpy_and_torch_paths_agree(soft):
    # NumPy input is processed by NumPy (float64, no torch import: `fusionodom info`),
    # tensors by torch (float32, the Doppler hot path): same denoising and the same known
    # shifts, to float32 noise.
    rng = np.random.default_rng(5)
    n, shifts = 900, np.array([-6.6, -0.3, 0.0, 1.7, 9.25])
    centres = np.array([120.0, 300.0, 470.0, 700.0])
    rows = [pulses(n, centres, width=2.0)]
    for s in shifts:
        rows.append(pulses(n, centres + s, width=2.0))
    x = (np.stack(rows) * 0.8 + 0.3 + 0.02 * rng.standard_normal((len(rows), n))).astype(np.float32)
    cfg = DenoiseSettings(z_q=2.5, soft=soft)
    ref = denoise_profiles_tensor(torch.from_numpy(x), cfg)
    got = denoise_profiles(x, cfg)
    np.testing.assert_allclose(got, ref.numpy(), atol=1e-5)
    first = np.zeros(len(shifts), np.int64)
    second = np.arange(1, len(shifts) + 1)
    s_torch, peak_torch, _ = row_pair_shifts(ref, first, second, max_lag=15)
    s_np, peak_np, _ = row_pair_shifts(got, first, second, max_lag=15)
    # The hard threshold clips the pulses' flanks: coarser sub-bin accuracy, either way.
    np.testing.assert_allclose(s_np, shifts, atol=0.03 if soft else 0.1)
    np.testing.assert_allclose(s_np, s_torch, atol=1e-3)
    np.testing.assert_allclose(peak_np, peak_torch, atol=1e-5)
    assert np.all(peak_np > 0.9)


def _reference_floor(x, sigma):
    """The floor's definition, written out: rows edge-padded by ⌈4σ⌉, zero-filled up to
    the 5-smooth length m, one length-m FFT with the Gaussian's transfer function."""
    from fusionodom.radar.zigzag import _next_fast_len

    n = x.shape[-1]
    pad = int(np.ceil(4 * sigma))
    m = _next_fast_len(n + 2 * pad)
    padded = np.pad(x.astype(np.float64), ((0, 0), (pad, pad)), mode="edge")
    f = np.fft.rfftfreq(m)
    out = np.fft.irfft(np.fft.rfft(padded, m) * np.exp(-2 * (np.pi * sigma * f) ** 2), m)
    return out[:, pad : pad + n], m


@pytest.mark.parametrize("n, sigma", [(3509, 15.0), (1000, 15.0), (50, 40.0), (1909, 15.0)])
def test_floor_equals_its_definition_for_odd_and_even_fft_lengths(n, sigma):
    # 3509, 1000 and 50 bins give odd m (computed from a longer even buffer), 1909 even.
    rng = np.random.default_rng(n)
    x = (rng.random((5, n)) * 50 + np.linspace(0, 300, n)).astype(np.float32)
    x[:, 0] += 500.0  # distinct edge values: the wrap-around is visible if wrong
    x[:, -1] -= 200.0
    ref, _ = _reference_floor(x, sigma)
    scale = np.abs(ref).max()
    np.testing.assert_allclose(_floor(x, sigma), ref, rtol=0, atol=1e-12 * scale)
    got = _floor(torch.from_numpy(x), sigma).numpy()
    np.testing.assert_allclose(got, ref, rtol=0, atol=2e-6 * scale)  # float32 rounding


@pytest.mark.parametrize("soft", [True, False])
def test_denoise_equals_the_written_out_threshold(soft):
    rng = np.random.default_rng(7)
    x = (rng.standard_normal((20, 1909)) * 2 + 10 + 30 * pulses(1909, [300, 900])).astype(
        np.float32
    )
    cfg = DenoiseSettings(z_q=1.0 if soft else 2.5, soft=soft)
    floor, _ = _reference_floor(x, cfg.sigma_bins)
    hp = x - floor
    sigma = np.sqrt(2.0 * np.mean(np.minimum(hp, 0.0) ** 2, axis=-1))[:, None]
    thr = cfg.z_q * np.maximum(sigma, 1e-6)
    ref = np.maximum(hp - thr, 0.0) if soft else np.where(hp > thr, hp, 0.0)
    np.testing.assert_allclose(denoise_profiles(x, cfg), ref, rtol=0, atol=1e-5)
    got = denoise_profiles_tensor(torch.from_numpy(x), cfg).numpy()
    near = np.abs(hp - thr) < 1e-4  # float32 may cut a bin at the threshold either way
    np.testing.assert_allclose(got[~near], ref[~near], rtol=0, atol=1e-4)
