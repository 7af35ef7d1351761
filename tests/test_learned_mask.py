"""The masking network G: the differentiable seam, training through the matcher, checkpoints."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
from learned_fixtures import tiny_log, tiny_mask
from test_correlation_core import RES, N, blob_image, scene

import fusionodom
from fusionodom.errors import ConfigError
from fusionodom.estimators.correlative import (
    CorrelativeConfig,
    MaskedMatcher,
    MatcherSettings,
    match_images,
    scan_image,
)
from fusionodom.estimators.doppler import DopplerConfig, scan_velocity
from fusionodom.estimators.learned import MaskNet
from fusionodom.geometry import log as se2_log
from fusionodom.io import RadarLog
from fusionodom.radar.conditioning import ConditioningSettings
from fusionodom.radar.deskew import DeskewSettings
from fusionodom.train import MaskPairDataset, fit

TRUTH = (1.3, -0.6, np.deg2rad(4.0))


def test_soft_pose_is_the_motion_of_a_clean_pair():
    pts, amps = scene(3)
    a, b = blob_image(pts, amps=amps), blob_image(pts, TRUTH, amps=amps)
    r = match_images(a, b, MatcherSettings(resolution_m=RES, max_translation_m=4.0))
    np.testing.assert_allclose(r.soft_pose[0, :2].numpy(), TRUTH[:2], atol=0.12)
    assert abs(float(r.soft_pose[0, 2]) - TRUTH[2]) < np.deg2rad(0.5)
    np.testing.assert_allclose(r.soft_pose[0].numpy(), r.pose[0].numpy(), atol=0.12)


def _loss_and_grads(net, prev, cur, target):
    matcher = MaskedMatcher(MatcherSettings(resolution_m=RES, max_translation_m=4.0), net)
    res = matcher(prev, cur)
    loss = (res.soft_pose - target).abs().sum()
    net.zero_grad()
    loss.backward()
    return float(loss.detach()), {n: p.grad.clone() for n, p in net.named_parameters()
                                  if p.grad is not None}


def test_gradients_reach_the_mask_through_the_matcher_and_lower_the_loss():
    """Clutter that moves with the sensor biases the match; a step along −∇ reduces it."""
    pts, amps = scene(4)
    rng = np.random.default_rng(0)
    clutter = rng.uniform(-10, 10, size=(40, 2))  # fixed in the sensor frame in both scans
    prev = blob_image(pts, amps=amps) + blob_image(clutter)
    cur = blob_image(pts, TRUTH, amps=amps) + blob_image(clutter)
    prev, cur = prev[None, None].repeat(1, 2, 1, 1), cur[None, None].repeat(1, 2, 1, 1)
    target = torch.tensor([TRUTH], dtype=torch.float32)
    torch.manual_seed(0)
    net = MaskNet(dataclasses.replace(tiny_mask().net, init_bias=0.0))
    loss0, grads = _loss_and_grads(net, prev, cur, target)
    assert grads and all(torch.isfinite(g).all() for g in grads.values())
    enc = [g for n, g in grads.items() if n.startswith("encoder")]
    head = [g for n, g in grads.items() if n.startswith("head")]
    assert max(float(g.abs().max()) for g in enc) > 0
    assert max(float(g.abs().max()) for g in head) > 0
    with torch.no_grad():
        for n, p in net.named_parameters():
            if n in grads:
                p -= 1e-3 * grads[n] / max(float(g.norm()) for g in grads.values())
    loss1, _ = _loss_and_grads(net, prev, cur, target)
    assert loss1 < loss0


def test_training_through_the_matcher_then_the_estimator_uses_the_checkpoint(tmp_path):
    tr, va = tiny_log(tmp_path / "tr", seed=21), tiny_log(tmp_path / "va", seed=22)
    cfg = dataclasses.replace(
        tiny_mask(epochs=1),
        conditioning=ConditioningSettings(min_range_m=3.0),
        deskew=DeskewSettings(refine=False, iterations=2),
    )
    r = fit(cfg, [tr], [va], tmp_path / "g.pt", progress=False, max_steps=2)
    assert r.history[0]["val_samples"] == len(RadarLog(va)) - 1
    est = fusionodom.create_estimator("correlative", mask=str(r.best))
    assert (est.config.mode, est.config.cart_pixels, est.config.resolution_m) == (
        "2-channel-doppler", 64, 0.5)
    # The conditioning and de-skew it was trained with are adopted from the checkpoint …
    assert est.config.conditioning == ConditioningSettings(min_range_m=3.0)
    assert est.config.deskew == DeskewSettings(refine=False, iterations=2)
    same = fusionodom.create_estimator("correlative", mask=str(r.best), deskew={"refine": False})
    assert same.config.deskew == est.config.deskew
    # … and contradicting options are refused, naming the field.
    with pytest.raises(ConfigError, match=r"deskew\.refine=True \(checkpoint: False\)"):
        fusionodom.create_estimator("correlative", mask=str(r.best), deskew={"refine": True})
    with pytest.raises(ConfigError, match=r"conditioning\.min_range_m=2\.5 \(checkpoint: 3\.0\)"):
        fusionodom.create_estimator(
            "correlative", mask=str(r.best), conditioning=ConditioningSettings()
        )
    lg = RadarLog(va)
    e = est.estimate(lg[1], lg[2])
    assert e.valid
    # The estimator masks exactly as the trained network does.
    net = r.model.eval()
    img = torch.from_numpy(scan_image(lg[2], est.config))[None]
    with torch.no_grad():
        want = img[:, 0] * net(img)[:, 0]
        got = est.matcher.masked(img)
    torch.testing.assert_close(got, want)
    with pytest.raises(ConfigError, match=r"cart_pixels=128 \(checkpoint: 64\)"):
        fusionodom.create_estimator("correlative", mask=str(r.best), cart_pixels=128)
    with pytest.raises(ConfigError, match="a 'mask' checkpoint, but a 'dave'"):
        fusionodom.create_estimator("dave", checkpoint=str(r.best))


def test_pair_mirror_flips_both_images_and_the_labels(tmp_path):
    lg = tiny_log(tmp_path / "m", seed=23)
    image = tiny_mask().image_spec()
    cc = CorrelativeConfig(mode=image["mode"], cart_pixels=64, cart_resolution_m=0.5)
    plain = MaskPairDataset([lg], cc, mirror_prob=0.0)[2]
    flip = MaskPairDataset([lg], cc, mirror_prob=1.0)[2]
    for i in (0, 1):
        np.testing.assert_array_equal(flip[i].numpy(), plain[i].numpy()[..., ::-1])
    np.testing.assert_allclose(flip[2].numpy(), plain[2].numpy() * [1, -1, -1])
    # The matcher on the mirrored pair measures the mirrored motion (physics kept).
    s = MatcherSettings(resolution_m=0.5, max_translation_m=6.0, n_angles=90)
    r0 = match_images(plain[0][0], plain[1][0], s)
    r1 = match_images(flip[0][0], flip[1][0], s)
    np.testing.assert_allclose(r1.pose[0].numpy(), r0.pose[0].numpy() * [1, -1, -1], atol=0.05)


def test_training_images_are_de_skewed_as_at_inference(tmp_path):
    # The campus: on the tiny sensor's tunnel (128 azimuths) the default Doppler fit,
    # moving-object guard included, keeps under 20 inliers and is invalid.
    lg = RadarLog(tiny_log(tmp_path / "d", seed=24, route="campus"))
    cc = CorrelativeConfig(mode="2-channel-doppler", cart_pixels=64, cart_resolution_m=0.5,
                           deskew=DeskewSettings(refine=False))
    k = 3
    _, cur, _ = MaskPairDataset([lg.path], cc)[k - 1]  # the pair (k−1, k)
    # Reference: the scan's own Doppler velocity, and the yaw rate of the last pair the
    # estimator would have estimated before imaging scan k (k−2 → k−1), from the truth.
    fit_ = scan_velocity(lg[k], DopplerConfig())
    assert fit_.valid, fit_.reason  # else the estimator falls back to the previous twist
    dt = (int(lg.timestamps[k - 1]) - int(lg.timestamps[k - 2])) * 1e-6
    w = se2_log(lg.gt_relative(k - 1))[2] / dt
    want = scan_image(lg[k], cc, np.array([fit_.v[0], fit_.v[1], w]))
    np.testing.assert_allclose(cur.numpy(), want, atol=1e-6)
    plain = scan_image(lg[k], cc)  # the image without de-skew differs
    assert np.abs(plain - want).max() > 0.05


def test_nested_and_flat_matcher_options_agree():
    a = fusionodom.create_estimator("correlative", cart_pixels=N, max_translation_m=5.0)
    b = fusionodom.create_estimator("correlative", cart_pixels=N,
                                    matcher={"max_translation_m": 5.0})
    assert a.config == b.config and a.config.matcher.max_translation_m == 5.0
    assert a.config.matcher.resolution_m == a.config.resolution_m
    with pytest.raises(ConfigError, match="disagrees with the image geometry"):
        fusionodom.create_estimator(
            "correlative", cart_pixels=N, matcher=MatcherSettings(resolution_m=0.1)
        )
