"""The pure-torch Fourier matcher (fusionodom.estimators.correlative) against references."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.ndimage import gaussian_filter

from fusionodom.estimators.correlative import (
    MatcherSettings,
    match_images,
    rotate_images,
)
from fusionodom.estimators.correlative.fourier_rotation import smooth_half_power
from fusionodom.estimators.correlative.peaks import parabolic_offset, refine_peak_2d
from fusionodom.geometry import inverse, transform_points
from fusionodom.radar import CartesianGeometry

N, RES = 128, 0.25
GEO = CartesianGeometry(N, RES)


def blob_image(points, pose=(0.0, 0.0, 0.0), sigma_px=1.0, amps=None):
    """Render world points as Gaussian blobs in the Cartesian image of a sensor at ``pose``."""
    q = transform_points(inverse(np.asarray(pose, float)), np.asarray(points, float))
    rows, cols = np.mgrid[0:N, 0:N]
    img = np.zeros((N, N))
    a = np.ones(len(q)) if amps is None else amps
    for (x, y), w in zip(q, a, strict=True):
        r, c = GEO.pixel_of(x, y)
        img += w * np.exp(-0.5 * ((rows - r) ** 2 + (cols - c) ** 2) / sigma_px**2)
    return torch.tensor(img, dtype=torch.float32)


def scene(seed=0, n=80):
    rng = np.random.default_rng(seed)
    r = 12.0 * np.sqrt(rng.uniform(0.05, 1, n))
    a = rng.uniform(0, 2 * np.pi, n)
    return np.stack([r * np.cos(a), r * np.sin(a)], 1), rng.uniform(0.4, 1.0, n)


def test_rotate_images_follows_the_frame_convention():
    """out(q) = img(Rᵀq): a point at p in the image appears at R p in the output."""
    p = np.array([[6.0, 2.0]])
    img = blob_image(p)
    theta = np.deg2rad(30.0)
    out = rotate_images(img[None].double(), torch.tensor([theta], dtype=torch.float64))[0]
    expect = transform_points(np.array([0.0, 0.0, theta]), p)  # R p
    r, c = np.unravel_index(int(out.argmax()), out.shape)
    x, y = (GEO.centre - r) * RES, (c - GEO.centre) * RES
    assert np.hypot(x - expect[0, 0], y - expect[0, 1]) < 0.2


def test_parabolic_offset_is_exact_for_a_parabola():
    for x0 in (-0.4, 0.0, 0.3):
        y = lambda x, x0=x0: -((x - x0) ** 2) + 3.0  # noqa: E731
        d = parabolic_offset(torch.tensor(y(-1.0)), torch.tensor(y(0.0)), torch.tensor(y(1.0)))
        assert float(d) == pytest.approx(x0, abs=1e-6)


def test_refine_peak_2d_locates_a_gaussian_peak():
    rr, cc = torch.meshgrid(torch.arange(21.0), torch.arange(21.0), indexing="ij")
    v = torch.exp(-0.5 * ((rr - 9.3) ** 2 + (cc - 12.6) ** 2) / 2.0**2)[None]
    idx, off, peak = refine_peak_2d(v)
    got = (idx.double() + off.double())[0].numpy()
    np.testing.assert_allclose(got, [9.3, 12.6], atol=0.06)


def test_half_spectrum_smoothing_equals_full_plane_smoothing():
    """Reference: Gaussian filter of the full, fft-shifted power spectrum (periodic)."""
    img = torch.rand(1, 32, 32, dtype=torch.float64)
    half = torch.fft.rfft2(img)
    power_half = torch.fft.fftshift(half.abs() ** 2, dim=-2)
    got = smooth_half_power(power_half, 1.0)[0].numpy()
    full = torch.fft.fftshift(torch.fft.fft2(img).abs() ** 2, dim=(-2, -1))[0].numpy()
    ref = gaussian_filter(full, 1.0, mode="wrap", truncate=3.0)
    # Shifted full columns 16..31 are k_y = 0..15; column 0 is k_y = −16 ≡ 16 (Nyquist).
    np.testing.assert_allclose(got[:, :16], ref[:, 16:], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(got[:, 16], ref[:, 0], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("pose", [(1.5, -2.0, np.deg2rad(3.0)), (-2.7, 0.6, np.deg2rad(-4.5))])
def test_match_images_recovers_known_motion(pose):
    pts, amps = scene(1)
    a = blob_image(pts, amps=amps)
    b = blob_image(pts, pose, amps=amps)
    r = match_images(a, b, MatcherSettings(resolution_m=RES, max_translation_m=4.0))
    got = r.pose[0].double().numpy()
    np.testing.assert_allclose(got[:2], pose[:2], atol=0.05)
    assert abs(np.rad2deg(got[2] - pose[2])) < 0.1
    assert not bool(r.flipped[0])


def test_180_degree_ambiguity_is_resolved_by_the_translation_peak():
    pts, amps = scene(2)
    pose = (1.0, 0.5, np.pi - np.deg2rad(2.0))
    a = blob_image(pts, amps=amps)
    b = blob_image(pts, pose, amps=amps)
    settings = MatcherSettings(resolution_m=RES, max_translation_m=4.0)
    r = match_images(a, b, settings)
    got = r.pose[0].double().numpy()
    assert bool(r.flipped[0])
    assert abs(np.rad2deg(np.angle(np.exp(1j * (got[2] - pose[2]))))) < 0.1
    np.testing.assert_allclose(got[:2], pose[:2], atol=0.05)
    # Without the test, θ stays in [−90°, 90°): off by 180°.
    r0 = match_images(
        a, b, MatcherSettings(resolution_m=RES, max_translation_m=4.0, resolve_180=False)
    )
    assert abs(float(r0.pose[0, 2])) < np.pi / 2


def test_volume_support_orientation():
    """C_xy[i, j] is (t_x, t_y) = (support[i], support[j]); its peak is at the motion."""
    pts, amps = scene(3)
    pose = (2.0, -1.0, 0.0)
    r = match_images(
        blob_image(pts, amps=amps),
        blob_image(pts, pose, amps=amps),
        MatcherSettings(resolution_m=RES, max_translation_m=3.0),
    )
    v = r.volume[0].numpy()
    i, j = np.unravel_index(v.argmax(), v.shape)
    s = r.translation.support.numpy()
    assert (s[i], s[j]) == pytest.approx((2.0, -1.0), abs=RES / 2)
    assert v.max() <= 1.0 + 1e-6


def test_batched_equals_unbatched():
    pts, amps = scene(4)
    poses = [(1.0, 0.0, 0.02), (-0.5, 1.5, -0.05), (0.2, -2.0, 0.07)]
    a = torch.stack([blob_image(pts, amps=amps)] * 3)
    b = torch.stack([blob_image(pts, p, amps=amps) for p in poses])
    s = MatcherSettings(resolution_m=RES, max_translation_m=4.0)
    batched = match_images(a, b, s)
    for k in range(3):
        single = match_images(a[k], b[k], s)
        torch.testing.assert_close(batched.pose[k], single.pose[0], rtol=1e-5, atol=1e-5)
        torch.testing.assert_close(batched.volume[k], single.volume[0], rtol=1e-5, atol=1e-5)
        torch.testing.assert_close(batched.translation.cov[k], single.translation.cov[0])


def test_gradcheck_wrt_both_images():
    torch.manual_seed(0)
    s = MatcherSettings(resolution_m=1.0, max_translation_m=3.0, n_angles=24)
    a = torch.rand(1, 16, 16, dtype=torch.float64, requires_grad=True)
    b = torch.roll(a.detach(), (1, 2), (-2, -1)) + 0.1 * torch.rand(1, 16, 16, dtype=torch.float64)
    b.requires_grad_(True)

    def f(x, y):
        r = match_images(x, y, s)
        return r.pose, r.translation.soft_t, r.volume, r.rotation.scores

    # fast_mode checks random projections of the Jacobian (cheap, still a full test of
    # the analytic gradient against finite differences).
    assert torch.autograd.gradcheck(f, (a, b), eps=1e-6, atol=1e-5, fast_mode=True)


def test_pose_gradient_moves_towards_the_truth():
    """Gradient steps on a mask through the matcher reduce the forward-motion error.

    Bright sensor-fixed artefacts (the same blobs in both scans, like transmitter
    leakage) pull t_x from the true 1.3 m to about 0; following d(error)/d(mask) must
    lower the error at every step and dim the artefacts more than the scene.
    """
    pts, amps = scene(5)
    truth = 1.3
    fixed = np.array([[3.0, 0.5], [-2.0, 4.0], [5.0, -3.0]])
    artefacts = blob_image(fixed, amps=np.full(3, 6.0)).double()
    a = blob_image(pts, amps=amps).double() + artefacts
    b = blob_image(pts, (truth, 0.0, 0.0), amps=amps).double() + artefacts
    s = MatcherSettings(resolution_m=RES, max_translation_m=3.0)
    logits = torch.zeros_like(a, requires_grad=True)
    errors = []
    for _ in range(4):
        r = match_images(a * 2.0 * torch.sigmoid(logits), b, s)
        loss = (r.pose[0, 0] - truth) ** 2
        errors.append(float(loss.detach()))
        logits.grad = None
        loss.backward()
        with torch.no_grad():
            logits -= 2.0 * logits.grad / logits.grad.abs().max()
    assert errors[0] > 1.5  # the artefacts really do bias the match
    assert all(e1 < e0 for e0, e1 in zip(errors[:-1], errors[1:], strict=True))
    assert errors[-1] < 0.8 * errors[0]
    mask = torch.sigmoid(logits.detach())
    at_artefacts = [float(mask[tuple(int(round(v)) for v in GEO.pixel_of(x, y))]) for x, y in fixed]
    assert max(at_artefacts) < float(mask.mean())


@pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device")
def test_cuda_matches_cpu():
    pts, amps = scene(6)
    a = blob_image(pts, amps=amps)
    b = blob_image(pts, (1.0, -0.7, 0.03), amps=amps)
    s = MatcherSettings(resolution_m=RES, max_translation_m=3.0)
    cpu = match_images(a, b, s)
    gpu = match_images(a.cuda(), b.cuda(), s)
    torch.testing.assert_close(gpu.pose.cpu(), cpu.pose, rtol=1e-4, atol=1e-4)
