"""``correlative`` on synthetic scans rendered from known sensor poses."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.ndimage import uniform_filter1d
from synthetic_radar import render_scan, rich_scene, tunnel_scene

import fusionodom
from fusionodom.estimators.correlative import CorrelativeEstimator, scan_image
from fusionodom.geometry import between
from fusionodom.radar.cartesian import polar_rows_to_cartesian
from fusionodom.radar.conditioning import ConditioningSettings
from fusionodom.radar.deskew import DeskewSettings

T0 = 1_650_000_000_000_000
#: The synthetic scans here are instantaneous (no sweep motion): no de-skew for them.
STILL = DeskewSettings(enabled=False, doppler_shift=False)


def pair(scene, pose_prev, pose_cur, seed=0, **kw):
    a = render_scan(scene, pose_prev, t0=T0, seed=2 * seed, **kw)
    b = render_scan(scene, pose_cur, t0=T0 + 250_000, seed=2 * seed + 1, **kw)
    return a, b


def sc_shift(sc, p0):
    """The scene moved so that it surrounds the world point p0 (renders stay in range)."""
    return type(sc)(sc.points + p0[:2], sc.amps, sc.velocity)


def test_recovers_motion_up_to_3_m_and_5_deg_at_quarter_metre_pixels():
    """Static world points seen from two known sensor poses (non-identity first pose)."""
    rng = np.random.default_rng(42)
    est = CorrelativeEstimator(cart_resolution_m=0.25, cart_pixels=256, deskew=STILL)
    errs_t, errs_r = [], []
    for k in range(6):
        sc = rich_scene(100 + k)
        p0 = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-np.pi, np.pi)])
        rel = np.array([rng.uniform(-3, 3), rng.uniform(-3, 3), np.deg2rad(rng.uniform(-5, 5))])
        p1 = p0.copy()
        p1[:2] = (
            p0[:2]
            + np.array([[np.cos(p0[2]), -np.sin(p0[2])], [np.sin(p0[2]), np.cos(p0[2])]]) @ rel[:2]
        )
        p1[2] = p0[2] + rel[2]
        truth = between(p0, p1)  # pose of the current scan in the previous scan's frame
        # The scene is given in the world frame; render it around p0.
        a, b = pair(sc_shift(sc, p0), p0, p1, seed=k)
        e = est.estimate(a, b)
        assert e.valid
        errs_t.append(np.abs(e.mean[:2] - truth[:2]).max())
        errs_r.append(abs(np.rad2deg(e.mean[2] - truth[2])))
    assert max(errs_t) < 0.05, errs_t
    assert max(errs_r) < 0.1, errs_r


def test_tunnel_gives_a_flat_low_confidence_volume_along_the_track():
    # 256 px at 0.25 m/px: the ±32 m image the scenes are drawn for.
    rich_est = CorrelativeEstimator(cart_pixels=256, cart_resolution_m=0.25, deskew=STILL)
    move = (2.0, 0.2, np.deg2rad(0.5))
    a, b = pair(rich_scene(5), (0, 0, 0), move)
    rich = rich_est.estimate(a, b)
    a, b = pair(tunnel_scene(), (0, 0, 0), move)
    tun = CorrelativeEstimator(cart_pixels=256, cart_resolution_m=0.25, deskew=STILL).estimate(a, b)
    assert rich.valid and tun.valid
    # Feature-rich: sharp and right.
    assert abs(rich.mean[0] - 2.0) < 0.05 and rich.std[0] < 0.15
    # Tunnel: along-track variance at least (1 m)² and 10× the feature-rich one, while
    # the lateral offset and rotation stay well determined.
    assert tun.std[0] > 1.0 and tun.std[0] > 10 * rich.std[0]
    assert abs(tun.mean[1] - 0.2) < 0.1 and tun.std[1] < 0.2
    assert abs(np.rad2deg(tun.mean[2]) - 0.5) < 0.3
    # The volume is a ridge: along t_x it stays within 15 % of its peak over ±4 m.
    g = tun.grids["txy"]
    j = int(np.argmax(g.scores.max(axis=0)))
    ridge = g.scores[np.abs(g.support_x) <= 4.0, j]
    assert ridge.min() > 0.85 * ridge.max()


def test_grids_and_info():
    a, b = pair(rich_scene(6), (0, 0, 0), (1.0, -0.5, 0.01))
    est = CorrelativeEstimator(cart_resolution_m=0.25, max_translation_m=6.0, deskew=STILL)
    e = est.estimate(a, b)
    g = e.grids["txy"]
    assert g.support_x[0] == pytest.approx(-6.0) and g.support_x[-1] == pytest.approx(6.0)
    i, j = np.unravel_index(np.argmax(g.scores), g.scores.shape)
    assert abs(g.support_x[i] - 1.0) <= 0.125 and abs(g.support_y[j] + 0.5) <= 0.125
    th = e.grids["theta"]
    assert th.support[np.argmax(th.logits)] == pytest.approx(0.01, abs=np.deg2rad(0.5))
    assert th.support[-1] - th.support[0] == pytest.approx(np.pi, abs=0.01)
    assert 0 < e.info["peak"] <= 1 and e.info["sharpness"] > 3
    assert e.info["flipped"] is False


@pytest.mark.parametrize(
    "mode", ["no-doppler-400", "no-doppler-200", "full-scan", "2-channel-doppler"]
)
def test_input_modes(mode):
    kw = dict(chirp="odd_up", body_velocity=(6.0, 0.0))
    a, b = pair(rich_scene(7), (0, 0, 0), (1.5, 0.3, 0.02), **kw)
    est = CorrelativeEstimator(
        mode=mode, cart_pixels=256, cart_resolution_m=0.25, deskew=DeskewSettings(enabled=False)
    )
    img = scan_image(a, est.config)
    assert img.shape == ((2 if mode == "2-channel-doppler" else 1), 256, 256)
    e = est.estimate(a, b)
    assert e.valid and e.info["mode"] == mode
    # The zig-zag (±β·u along range) blurs the single-modulation images less than
    # the mixed ones, but all recover the motion to a pixel.
    assert np.abs(e.mean[:2] - [1.5, 0.3]).max() < 0.25


def test_no_doppler_200_uses_one_modulation():
    a, _ = pair(rich_scene(8), (0, 0, 0), (0, 0, 0), chirp="even_up", body_velocity=(10.0, 0.0))
    # Raw input: this checks the row selection, not the conditioning.
    raw = ConditioningSettings(enabled=False)
    est = CorrelativeEstimator(mode="no-doppler-200", cart_resolution_m=0.25, conditioning=raw)
    img = scan_image(a, est.config)[0]
    up = np.flatnonzero(a.chirp > 0)
    polar = uniform_filter1d(a.power_float, 2, axis=1, mode="nearest")  # anti-aliasing
    ref = polar_rows_to_cartesian(polar[up], a.azimuths[up], a.bin_size_m, 0.0, est.config.geometry)
    np.testing.assert_allclose(img, ref, atol=1e-6)


def test_two_channel_mode_without_modulation_is_invalid():
    a, b = pair(rich_scene(9), (0, 0, 0), (1, 0, 0))
    e = CorrelativeEstimator(mode="2-channel-doppler").estimate(a, b)
    assert not e.valid and "modulation" in e.info["reason"]


def test_mask_hook_callable_and_module():
    a, b = pair(rich_scene(10), (0, 0, 0), (1.2, 0.4, 0.0))
    seen = []

    def keep_front(img):
        seen.append(tuple(img.shape))
        m = torch.zeros_like(img)
        m[..., :128, :] = 1.0  # the forward half only
        return m

    e = CorrelativeEstimator(
        cart_pixels=256, cart_resolution_m=0.25, mask=keep_front, deskew=STILL
    ).estimate(a, b)
    assert seen == [(1, 1, 256, 256)] * 2  # once per scan
    assert e.valid and np.abs(e.mean[:2] - [1.2, 0.4]).max() < 0.1

    class Half(torch.nn.Module):
        def forward(self, img):
            return torch.full_like(img, 0.5)

    e2 = CorrelativeEstimator(cart_resolution_m=0.25, mask=Half(), deskew=STILL).estimate(a, b)
    e0 = CorrelativeEstimator(cart_resolution_m=0.25, deskew=STILL).estimate(a, b)
    # A constant mask only scales the images: normalised correlation is unchanged (to
    # float32 rounding, which the 1/16-px DFT-upsampled peak resolves: ~2e-5 m).
    np.testing.assert_allclose(e2.mean, e0.mean, atol=1e-4)


def test_bad_masks_raise():
    a, b = pair(rich_scene(11), (0, 0, 0), (1, 0, 0))
    with pytest.raises(fusionodom.EstimatorError, match="image size"):
        CorrelativeEstimator(mask=lambda img: img[..., :10, :10]).estimate(a, b)
    with pytest.raises(fusionodom.EstimatorError, match=r"\[0, 1\]"):
        CorrelativeEstimator(mask=lambda img: img * 0 + 2.0).estimate(a, b)
    with pytest.raises(fusionodom.ConfigError):
        CorrelativeEstimator(mask=3)


def test_previous_scan_features_are_reused(monkeypatch):
    import fusionodom.estimators.correlative.estimator as correlative_module

    computed = []
    original = correlative_module.scan_features

    def counting(img, settings):
        computed.append(float(img.sum()))
        return original(img, settings)

    monkeypatch.setattr(correlative_module, "scan_features", counting)
    sc = rich_scene(12)
    scans = [render_scan(sc, (1.0 * k, 0, 0), t0=T0 + 250_000 * k, seed=k) for k in range(3)]
    est = CorrelativeEstimator(cart_resolution_m=0.25, deskew=STILL)
    first = est.estimate(scans[0], scans[1])
    est.estimate(scans[1], scans[2])
    assert len(computed) == 3  # scan 1's features are computed once for both pairs
    # Reusing them gives what a fresh estimator computes from scratch.
    fresh = CorrelativeEstimator(cart_resolution_m=0.25, deskew=STILL).estimate(scans[0], scans[1])
    np.testing.assert_array_equal(first.mean, fresh.mean)


def test_config_errors():
    with pytest.raises(fusionodom.ConfigError, match="mode"):
        CorrelativeEstimator(mode="bogus")
    with pytest.raises(fusionodom.ConfigError, match="max_translation_m"):
        CorrelativeEstimator(cart_pixels=64, cart_resolution_m=0.25, max_translation_m=20.0)
    est = fusionodom.create_estimator("correlative", cart_pixels=128, max_range_m=40.0)
    assert est.config.resolution_m == pytest.approx(80.0 / 128)


def test_motion_distorted_pair_is_recovered_with_compensation():
    """A sweep with 8 m/s and 0.4 rad/s of ego motion: de-skew (Doppler v, refined ω) fixes it."""
    kw = dict(body_velocity=(8.0, 0.0), yaw_rate=0.4, chirp="even_up", distort=True)
    sc = rich_scene(21)
    p0 = np.zeros(3)
    rel = np.array([2.0, 0.0, 0.1])  # 0.25 s of the same motion
    a = render_scan(sc, p0, t0=T0, seed=1, **kw)
    b = render_scan(sc, rel, t0=T0 + 250_000, seed=2, **kw)
    errs = {}
    for name, ds in (("off", STILL), ("on", DeskewSettings())):
        e = CorrelativeEstimator(cart_resolution_m=0.25, deskew=ds).estimate(a, b)
        errs[name] = np.hypot(*(e.mean[:2] - rel[:2]))
        if name == "on":
            assert e.info["deskew_source"] == "doppler"
    # Measured: 0.055 m without, 0.004 m with compensation (a cold start: both scans
    # are re-imaged with the refined yaw rate).
    assert errs["on"] < 0.015 and errs["off"] > 3 * errs["on"], errs


def test_nested_settings_from_a_json_style_mapping():
    est = fusionodom.create_estimator(
        "correlative", deskew={"refine": False}, conditioning={"speckle": "cfar"},
        subpixel={"upsample": 8},
    )
    assert est.config.deskew == DeskewSettings(refine=False)
    assert est.config.conditioning == ConditioningSettings(speckle="cfar")
    assert est.config.subpixel.upsample == 8
    with pytest.raises(fusionodom.ConfigError, match="deskew"):
        fusionodom.create_estimator("correlative", deskew={"bogus": 1})
    with pytest.raises(fusionodom.ConfigError, match="subpixel"):
        fusionodom.create_estimator("correlative", subpixel=3)


def test_whole_image_profiles_extend_the_search_window_volume():
    """``grids["cx"]``/``["cy"]``: the same correlation over every shift of the image."""
    est = CorrelativeEstimator(cart_resolution_m=0.25, cart_pixels=128, deskew=STILL)
    a, b = pair(rich_scene(7), (0, 0, 0), (2.0, -0.5, 0.0))
    e = est.estimate(a, b)
    cx, cy, vol = e.grids["cx"], e.grids["cy"], e.grids["txy"]
    # Every shift of a 128-pixel image but the Nyquist one: ±63 px at 0.25 m.
    np.testing.assert_allclose(cx.support, (np.arange(127) - 63) * 0.25)
    assert cx.support[np.argmax(cx.logits)] == pytest.approx(2.0)
    assert cy.support[np.argmax(cy.logits)] == pytest.approx(-0.5)
    # Inside the search window, and along the window's own t_y extent, the window's
    # C_xy is a crop of the whole correlation image.
    k = (vol.support_x.size - 1) // 2
    inner = slice(63 - k, 63 + k + 1)
    np.testing.assert_allclose(cx.support[inner], vol.support_x)
    assert np.all(cx.logits[inner] >= vol.scores.max(axis=1) - 1e-6)
    peak_row = np.argmax(vol.scores.max(axis=1))
    assert cx.logits[inner][peak_row] == pytest.approx(vol.scores.max(), abs=1e-6)
