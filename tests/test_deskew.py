"""Motion-distortion and Doppler compensation (fusionodom.radar.deskew) against closed forms."""

from __future__ import annotations

import numpy as np
import torch

from fusionodom.estimators.correlative import MatcherSettings, match_images
from fusionodom.geometry import exp, inverse, transform_points
from fusionodom.radar.cartesian import CartesianGeometry, polar_rows_to_cartesian
from fusionodom.radar.deskew import PolarTiming, compensated_cartesian

A, NB, BIN = 400, 1000, 0.05
ROW_DT = 625e-6
BETA = 0.049
AZ = (np.arange(A) + 0.5) * 2 * np.pi / A
CHIRP = np.where(np.arange(A) % 2 == 0, 1, -1).astype(np.int8)
GEO = CartesianGeometry(size=256, resolution=0.2)
TARGETS = np.array(
    [
        [12.0, 3.0],
        [-8.0, 10.0],
        [5.0, -15.0],
        [-14.0, -6.0],
        [20.0, 8.0],
        [2.0, 18.0],
        [-19.0, 3.0],
        [9.0, 9.0],
        [-4.0, -21.0],
        [16.0, -11.0],
    ]
)


def render(twist, moving: bool) -> np.ndarray:
    """Float polar rows of point targets; row k seen from exp(τ_k ξ), shifted by ±βu."""
    sig_a, sig_r = np.deg2rad(0.6), 1.5
    out = np.zeros((A, NB))
    bins = np.arange(NB)
    for k in range(A):
        tau = k * ROW_DT
        pose = exp(np.asarray(twist) * tau) if moving else np.zeros(3)
        q = transform_points(inverse(pose), TARGETS)
        b = np.arctan2(q[:, 1], q[:, 0])
        da = (b - AZ[k] + np.pi) % (2 * np.pi) - np.pi
        r = np.hypot(q[:, 0], q[:, 1])
        if moving:
            u = twist[0] * np.cos(b) + twist[1] * np.sin(b)
            r = r + CHIRP[k] * BETA * u
        fb = r / BIN - 0.5
        amp = np.exp(-0.5 * (da / sig_a) ** 2)
        out[k] = (amp[:, None] * np.exp(-0.5 * ((bins[None, :] - fb[:, None]) / sig_r) ** 2)).sum(0)
    return out


def timing() -> PolarTiming:
    return PolarTiming(
        azimuths=AZ,
        times_s=np.arange(A) * ROW_DT,
        chirp=CHIRP,
        bin_size_m=BIN,
        range_offset_m=0.0,
        beta_s=BETA,
    )


def centroids(img: np.ndarray) -> np.ndarray:
    """Intensity centroid (row, col) in a 9 × 9 window at each target's true pixel."""
    out = []
    for x, y in TARGETS:
        r0, c0 = (int(round(v)) for v in GEO.pixel_of(x, y))
        win = img[r0 - 4 : r0 + 5, c0 - 4 : c0 + 5]
        rr, cc = np.mgrid[r0 - 4 : r0 + 5, c0 - 4 : c0 + 5]
        out.append([(win * rr).sum() / win.sum(), (win * cc).sum() / win.sum()])
    return np.asarray(out)


def test_compensated_scan_matches_the_instantaneous_scan():
    twist = np.array([10.0, 1.0, 0.5])  # 10 m/s forward, 1 m/s right, 0.5 rad/s
    moving = torch.from_numpy(render(twist, True))
    still = torch.from_numpy(render(twist, False))
    ref = centroids(
        compensated_cartesian(still, timing(), GEO, torch.zeros(3, dtype=torch.float64)).numpy()
    )
    raw = centroids(
        compensated_cartesian(moving, timing(), GEO, torch.zeros(3, dtype=torch.float64)).numpy()
    )
    fixed = compensated_cartesian(moving, timing(), GEO, torch.from_numpy(twist))
    comp = centroids(fixed.numpy())
    err_raw = np.hypot(*(raw - ref).T)
    err = np.hypot(*(comp - ref).T)
    assert err_raw.max() > 3.0  # the distortion is real: up to 2.5 m over the sweep
    assert err.max() < 0.1, err  # a tenth of a pixel


def test_doppler_shift_only_removes_the_zigzag():
    twist = np.array([10.0, 0.0, 0.0])
    moving = torch.from_numpy(render(twist, True))
    tm = timing()
    from fusionodom.radar.deskew import doppler_range_correction

    fixed = doppler_range_correction(moving, tm, torch.from_numpy(twist)).numpy()
    # Row k's target straight ahead (bearing ≈ 0) at 12.4 m: up/down rows agree after.
    prof = fixed[:4]
    peaks = [(p * np.arange(NB)).sum() / p.sum() for p in prof]
    raw = [(p * np.arange(NB)).sum() / p.sum() for p in moving[:4].numpy()]
    assert abs(raw[0] - raw[1]) > 10 * BIN / BIN  # 2βu = 0.98 m = 19.6 bins apart
    # The sensor also moves 6 mm per row; neighbours then agree to a fraction of a bin.
    assert abs(peaks[0] - peaks[1]) < 0.5


def test_zero_twist_is_the_plain_projection():
    polar = render(np.zeros(3), False).astype(np.float32)
    plain = polar_rows_to_cartesian(polar, AZ, BIN, 0.0, GEO)
    mine = compensated_cartesian(torch.from_numpy(polar), timing(), GEO, torch.zeros(3)).numpy()
    inner = np.hypot(*np.meshgrid(GEO.coords(), GEO.coords())) < 45.0
    np.testing.assert_allclose(mine[inner], plain[inner], atol=2e-3 * polar.max())


def test_gradcheck_through_compensation_and_matcher():
    torch.manual_seed(0)
    a_rows, bins = 24, 20
    az = (np.arange(a_rows) + 0.5) * 2 * np.pi / a_rows
    tm = PolarTiming(
        azimuths=az,
        times_s=np.arange(a_rows) * 0.25 / a_rows,
        chirp=np.where(np.arange(a_rows) % 2 == 0, 1, -1).astype(np.int8),
        bin_size_m=0.5,
        range_offset_m=0.0,
        beta_s=0.049,
    )
    geo = CartesianGeometry(size=16, resolution=1.0)
    s = MatcherSettings(resolution_m=1.0, max_translation_m=3.0, n_angles=24)
    p1 = torch.rand(a_rows, bins, dtype=torch.float64, requires_grad=True)
    p2 = torch.roll(p1.detach(), 1, 0) + 0.1 * torch.rand(a_rows, bins, dtype=torch.float64)
    p2.requires_grad_(True)
    tw = torch.tensor([3.0, 0.4, 0.2], dtype=torch.float64, requires_grad=True)

    def f(x, y, w):
        ia = compensated_cartesian(x, tm, geo, w)
        ib = compensated_cartesian(y, tm, geo, w)
        r = match_images(ia[None], ib[None], s)
        return r.pose, r.volume

    assert torch.autograd.gradcheck(f, (p1, p2, tw), eps=1e-6, atol=1e-5, fast_mode=True)
