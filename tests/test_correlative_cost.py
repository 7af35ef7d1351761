"""Cost-saving paths of the correlative estimator against independent references."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import uniform_filter1d
from synthetic_radar import render_scan, rich_scene

import fusionodom.estimators.doppler.estimator as doppler_module
from fusionodom.estimators.correlative import CorrelativeEstimator
from fusionodom.estimators.doppler import DopplerEstimator
from fusionodom.geometry import log
from fusionodom.radar.conditioning import box_decimate
from fusionodom.radar.deskew import DeskewSettings

T0 = 1_650_000_000_000_000


@pytest.mark.parametrize(("size", "step"), [(11, 5), (10, 5), (4, 2), (3, 1), (1, 3)])
def test_box_decimate_equals_scipy_box_filter_then_decimation(size, step):
    x = np.random.default_rng(size * 10 + step).random((7, 101)).astype(np.float32)
    rows, bin_m, off_m = box_decimate(x, 0.04, 0.1, size, step)
    ref = uniform_filter1d(x, size=size, axis=1, mode="nearest")[:, ::step]
    np.testing.assert_allclose(rows, ref, atol=1e-6)
    # centre of output bin i' is the centre of input bin step·i'
    assert off_m + 0.5 * bin_m == pytest.approx(0.1 + 0.5 * 0.04)
    assert bin_m == pytest.approx(0.04 * step)


def test_doppler_fit_is_made_once_per_scan_for_both_estimators(monkeypatch):
    """correlative (de-skew, refine) and doppler on one pair: one velocity fit per scan."""
    calls: list[int] = []
    real = doppler_module.scan_velocity

    def counting(scan, config):
        calls.append(int(scan.timestamp))
        return real(scan, config)

    monkeypatch.setattr(doppler_module, "scan_velocity", counting)
    import fusionodom.estimators.motion_source as ms

    monkeypatch.setattr(ms, "scan_velocity", counting)
    kw = dict(body_velocity=(8.0, 0.0), yaw_rate=0.4, chirp="even_up", distort=True)
    sc = rich_scene(5)
    a = render_scan(sc, np.zeros(3), t0=T0, seed=1, **kw)
    b = render_scan(sc, np.array([2.0, 0.0, 0.1]), t0=T0 + 250_000, seed=2, **kw)
    corr = CorrelativeEstimator(cart_resolution_m=0.25, deskew=DeskewSettings())
    dop = DopplerEstimator()
    e = corr.estimate(a, b)
    d = dop.estimate(a, b)
    assert e.info["deskew_source"] == "doppler" and d.valid
    assert sorted(calls) == sorted({int(a.timestamp), int(b.timestamp)})
    # the de-skew used the same velocity the doppler estimator reports
    assert e.info["deskew_vx"] == pytest.approx(d.info["vx"])


@pytest.mark.parametrize("fused_prior", [True, False])
def test_fused_pose_sets_the_next_scans_yaw_rate(fused_prior):
    """observe_fused (the pipeline hook) replaces the matcher's own twist prediction."""
    kw = dict(body_velocity=(8.0, 0.0), yaw_rate=0.4, chirp="even_up", distort=True)
    sc = rich_scene(6)
    poses = [np.zeros(3), np.array([2.0, 0.0, 0.1]), np.array([3.99, 0.2, 0.2])]
    scans = [
        render_scan(sc, p, t0=T0 + 250_000 * i, seed=i, **kw) for i, p in enumerate(poses)
    ]
    est = CorrelativeEstimator(
        cart_resolution_m=0.25,
        deskew=DeskewSettings(refine=False, fused_prior=fused_prior, lookahead=0),
    )
    own = est.estimate(scans[0], scans[1])
    fused = np.array([2.0, 0.0, 0.05])  # a fused pose that disagrees in yaw
    est.observe_fused(scans[0], scans[1], fused, 0.25)
    nxt = est.estimate(scans[1], scans[2])
    expected = (log(fused) if fused_prior else log(own.mean))[2] / 0.25
    assert nxt.info["deskew_yaw_rate"] == pytest.approx(expected, rel=1e-9)
