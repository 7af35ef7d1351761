"""Input conditioning of polar scans: the per-range background quantile and the range-local
background (closed forms, a known synthetic motion)."""

from __future__ import annotations

import numpy as np
import pytest

from fusionodom.errors import ConfigError
from fusionodom.radar.conditioning import ConditioningSettings, condition_polar


def _ramp(a: int = 400, b: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Rows whose value is the row index (every range the same), and the ranges."""
    polar = np.repeat(np.arange(a, dtype=np.float32)[:, None], b, axis=1)
    return polar, 3.0 + np.arange(b, dtype=np.float64)


@pytest.mark.parametrize("q", [0.5, 0.75, 0.9])
def test_background_quantile_subtracts_the_quantile_of_the_even_rows(q: float) -> None:
    polar, ranges = _ramp()
    out = condition_polar(polar, ranges, ConditioningSettings(background_quantile=q))
    # Even rows hold 0, 2, …, 398: their q-quantile (linear interpolation) is 2·199·q.
    floor = 2.0 * 199.0 * q
    want = np.maximum(np.arange(400.0) - floor, 0.0)
    np.testing.assert_allclose(out[:, 0], want, atol=1e-3)
    np.testing.assert_allclose(out, out[:, :1].repeat(out.shape[1], 1))


def test_a_high_quantile_removes_diffuse_clutter_and_keeps_what_stands_out() -> None:
    rng = np.random.default_rng(3)
    a, b = 400, 50
    clutter = rng.uniform(10.0, 20.0, size=(a, b)).astype(np.float32)  # every azimuth
    polar = clutter.copy()
    polar[37, 20] += 100.0  # one target, far above its range's clutter
    ranges = 3.0 + np.arange(b, dtype=np.float64)
    median = condition_polar(polar, ranges, ConditioningSettings(background_quantile=0.5))
    high = condition_polar(polar, ranges, ConditioningSettings(background_quantile=0.9))
    # The median leaves the upper half of the clutter (about half the cells); the 90th
    # percentile about a tenth of them, and the target keeps its excess over that.
    assert 0.4 < np.mean(median > 0) < 0.6
    assert np.mean(high > 0) < 0.12
    floor = np.quantile(polar[::2, 20], 0.9)
    assert high[37, 20] == pytest.approx(polar[37, 20] - floor, rel=1e-6)


@pytest.mark.parametrize("q", [-0.1, 1.0, 1.5, float("nan"), True])
def test_background_quantile_out_of_range_is_refused(q: float) -> None:
    with pytest.raises(ConfigError, match="background_quantile"):
        ConditioningSettings(background_quantile=q)


def _shadowed_scene(pose, occluded: bool):
    """Diffuse clutter (weak points on a jittered grid, 4–33 m) with eight strong discs
    (poles, trees) in it; with ``occluded`` the clutter behind a disc, as seen from
    ``pose``, is missing: the disc's shadow, bound to the sensor's position."""
    from synthetic_radar import Scene

    rng = np.random.default_rng(0)
    g = np.arange(-33.0, 33.0, 0.6)
    gx, gy = np.meshgrid(g, g)
    pts = np.c_[gx.ravel(), gy.ravel()] + rng.uniform(-0.3, 0.3, (gx.size, 2))
    r = np.hypot(*pts.T)
    pts = pts[(r > 4) & (r < 33)]
    amps = rng.uniform(0.05, 0.3, len(pts))
    discs = np.array([[6, 5], [-4, -6], [12, -5], [-10, 5], [18, 6], [2, -8], [-16, -5], [9, 9]])
    keep = np.ones(len(pts), bool)
    if occluded:
        d = pts - np.asarray(pose[:2])
        dist = np.hypot(*d.T)
        u = d / dist[:, None]
        for c in discs - np.asarray(pose[:2]):
            along = u @ c
            across = np.abs(u[:, 0] * c[1] - u[:, 1] * c[0])
            keep &= ~((along > 0) & (along < dist) & (across < 2.5))
    return Scene(np.r_[pts[keep], discs], np.r_[amps[keep], np.ones(len(discs))])


@pytest.mark.parametrize("occluded", [True, False])
def test_high_quantile_and_range_local_background_remove_the_shadow_bias_of_a_known_motion(
    occluded: bool,
) -> None:
    """2 m forward (8 m/s at 4 Hz): the clutter's occlusion shadows sweep with the
    sensor, faster than the scene (parallax ``t·(R/d − 1)``), and pull the median-
    conditioned translation long; the 90th-percentile background removes the clutter
    and them, the range-local background (8 m blocks) each row's clutter level, so the
    shadows, whose edges are radial, stop being holes. Without occlusion none is
    biased."""
    from synthetic_radar import render_scan

    from fusionodom.estimators.correlative import CorrelativeEstimator
    from fusionodom.radar.deskew import DeskewSettings

    p0, p1 = (0.0, 0.0, 0.0), (2.0, 0.0, 0.0)
    kw = dict(bins=360, bin_size=0.1, counts_per_db=2.0, noise=0.01)
    s0 = render_scan(_shadowed_scene(p0, occluded), p0, seed=1, **kw)
    s1 = render_scan(_shadowed_scene(p1, occluded), p1, seed=2, t0=1_600_000_000_250_000, **kw)
    err = {}
    for name, cond in (
        ("median", ConditioningSettings()),
        ("q0.9", ConditioningSettings(background_quantile=0.9)),
        ("local", ConditioningSettings(background_range_window_m=8.0)),
    ):
        est = CorrelativeEstimator(
            cart_pixels=128,
            max_range_m=32.0,
            deskew=DeskewSettings(enabled=False, doppler_shift=False, lookahead=0),
            conditioning=cond,
        )
        err[name] = est.estimate(s0, s1).mean[0] - p1[0]
    if occluded:
        assert err["median"] > 0.006  # measured +9.2 mm: long, as on the simulated routes
        assert abs(err["q0.9"]) < 0.004  # measured −2.8 mm
        assert abs(err["local"]) < 0.003  # measured −0.5 mm
    else:
        # measured −0.7, −1.0, −0.2 mm
        assert all(abs(e) < 0.002 for e in err.values()), err


def test_range_local_background_is_the_larger_of_the_ring_median_and_the_row_level() -> None:
    # Row a holds the level a at every range (a cluttered half and a quiet half): the
    # ring median over the even rows is 199, each row's block median is its own level,
    # so every cell is removed, and a return on a bright row keeps its excess over
    # that row's level (over the ring median with the median alone, it would be 151
    # higher and the whole bright half would stay).
    a, b = 400, 200
    polar = np.repeat(np.arange(a, dtype=np.float32)[:, None], b, axis=1)
    polar[350, 120] += 50.0
    polar[100, 60] += 50.0
    ranges = 3.0 + 0.2 * np.arange(b)
    out = condition_polar(polar, ranges, ConditioningSettings(background_range_window_m=8.0))
    assert out[350, 120] == pytest.approx(50.0, abs=1e-3)
    assert out[100, 60] == 0.0  # 150 on a quiet row: below the ring median 199
    rest = out.copy()
    rest[350, 120] = 0.0
    assert np.all(rest == 0.0)
    median = condition_polar(polar, ranges, ConditioningSettings())
    assert median[350, 120] == pytest.approx(350.0 + 50.0 - 199.0, abs=1e-3)


def test_capped_range_local_background_is_the_row_level_up_to_the_ring_quartile() -> None:
    # Row a holds the level a (as above): ring median 199 and upper quartile 298.5 over
    # the even rows 0, 2, …, 398. With the cap the floor is max(199, min(a, 298.5)): a
    # row brighter than its ring's upper quartile (a hedge along the road, bright at
    # every range) keeps its excess over the quartile; rows below the cap lose their
    # own level as without it.
    a, b = 400, 200
    polar = np.repeat(np.arange(a, dtype=np.float32)[:, None], b, axis=1)
    polar[251, 120] += 50.0  # an odd row: the ring statistics (even rows) stay as they are
    ranges = 3.0 + 0.2 * np.arange(b)
    cfg = ConditioningSettings(background_range_window_m=8.0, background_range_cap_quantile=0.75)
    out = condition_polar(polar, ranges, cfg)
    level = np.arange(a, dtype=np.float64)
    floor = np.maximum(199.0, np.minimum(level, 298.5))
    want = np.repeat(np.maximum(level - floor, 0.0)[:, None], b, axis=1)
    want[251, 120] += 50.0  # its row's level is below the cap: it keeps its excess, 50
    np.testing.assert_allclose(out, want, atol=1e-3)
    assert out[350, 0] == pytest.approx(51.5, abs=1e-3)  # uncapped: 0 (its own level)
    uncapped = condition_polar(polar, ranges, ConditioningSettings(background_range_window_m=8.0))
    assert uncapped[350, 0] == 0.0
    # cap 1 is the uncapped background exactly
    same = ConditioningSettings(background_range_window_m=8.0, background_range_cap_quantile=1.0)
    np.testing.assert_array_equal(condition_polar(polar, ranges, same), uncapped)


@pytest.mark.parametrize("c", [0.4, 1.1, float("nan"), True])
def test_background_range_cap_quantile_out_of_range_is_refused(c: float) -> None:
    with pytest.raises(ConfigError, match="background_range_cap_quantile"):
        ConditioningSettings(background_range_cap_quantile=c)


def test_range_local_background_keeps_weak_structure_in_a_sparse_scene() -> None:
    """Noise only, a weak isolated target (4× the mean noise in one cell) and a weak
    facade (3× along 120 contiguous azimuths, one range bin): the range-local
    background must keep (nearly) what the median keeps of both; a background that
    removes weak structure where the scene is sparse (the 90th percentile, which
    costs them 1.6 noise means; a window along azimuth, which the facade fills) keeps
    well under that."""
    rng = np.random.default_rng(7)
    a, b = 400, 300
    polar = rng.exponential(1.0, (a, b)).astype(np.float32)
    polar[37, 200] += 4.0
    polar[100:220, 150] += 3.0
    ranges = 3.0 + 0.2 * np.arange(b)
    kept = {
        name: condition_polar(polar, ranges, cond)
        for name, cond in (
            ("median", ConditioningSettings()),
            ("local", ConditioningSettings(background_range_window_m=8.0)),
            ("q0.9", ConditioningSettings(background_quantile=0.9)),
        )
    }
    target = {k: float(v[37, 200]) for k, v in kept.items()}
    facade = {k: float(v[100:220, 150].mean()) for k, v in kept.items()}
    assert target["local"] > 0.9 * target["median"]
    assert facade["local"] > 0.9 * facade["median"]
    assert target["q0.9"] < 0.8 * target["median"]  # the reference fails the same bound
    assert facade["q0.9"] < 0.8 * facade["median"]
    # and off the structure it removes at least as much noise as the median
    assert np.mean(kept["local"] > 0) <= np.mean(kept["median"] > 0)


@pytest.mark.parametrize("w", [-1.0, float("nan"), float("inf"), True])
def test_background_range_window_out_of_range_is_refused(w: float) -> None:
    with pytest.raises(ConfigError, match="background_range_window_m"):
        ConditioningSettings(background_range_window_m=w)


def test_cen_speckle_filter_is_the_zigzag_denoising_with_the_conditioning_settings() -> None:
    # speckle="cen" once raised a TypeError (a keyword call to a settings-object API):
    # it must be exactly the Cen filter of radar/zigzag.py with σ and z_q from the
    # conditioning settings, and keep a strong return while zeroing most of the noise.
    from fusionodom.radar.zigzag import DenoiseSettings, denoise_profiles

    rng = np.random.default_rng(5)
    polar = rng.exponential(10.0, (40, 300)).astype(np.float32)
    polar[:, 150] += 400.0
    ranges = 3.0 + 0.05 * np.arange(300)
    cfg = ConditioningSettings(
        background=False, min_range_m=0.0, speckle="cen", cen_sigma_bins=15.0, cen_z_q=2.5
    )
    out = condition_polar(polar, ranges, cfg)
    want = denoise_profiles(polar, DenoiseSettings(sigma_bins=15.0, z_q=2.5, soft=True))
    np.testing.assert_allclose(out, want, rtol=1e-6, atol=1e-4)
    assert np.all(out[:, 150] > 300.0)
    assert np.mean(out[:, :100] == 0.0) > 0.9
