"""EpisodeTrack's running KITTI drift against fusionodom.metrics; reward and action maths."""

import numpy as np
import pytest

from fusionodom.envs import (
    EpisodeTrack,
    RewardConfig,
    decode_action,
    encode_pose,
    pose_error,
    reward_of,
)
from fusionodom.envs.action import action_scale
from fusionodom.errors import ConfigError
from fusionodom.geometry import integrate
from fusionodom.metrics import segment_errors


def _noisy_drive(n, seed):
    rng = np.random.default_rng(seed)
    gt = np.column_stack([rng.uniform(1.5, 3.5, n), rng.normal(0, 0.05, n), rng.normal(0, 0.02, n)])
    est = gt + np.column_stack([rng.normal(0.02, 0.05, n), rng.normal(0, 0.03, n),
                                rng.normal(0.001, 0.003, n)])
    return gt, est


@pytest.mark.parametrize("seed", [0, 1])
def test_running_kitti_drift_equals_metrics_at_every_step(seed):
    gt, est = _noisy_drive(420, seed)  # ≈ 1 km: every segment length 100 … 800 m occurs
    track = EpisodeTrack()
    checked_segments = 0
    for k in range(gt.shape[0]):
        track.add(est[k], gt[k])
        if k % 60 == 59 or k == gt.shape[0] - 1:
            ref = segment_errors(integrate(gt[: k + 1]), integrate(est[: k + 1]))
            t, r = track.drift()
            assert t == pytest.approx(ref.translation_error_pct, rel=1e-10)
            assert r == pytest.approx(ref.rotation_error_deg_per_km, rel=1e-10)
            assert track.segments == (0 if ref.whole_trajectory else ref.count)
            checked_segments = max(checked_segments, ref.count)
    assert checked_segments > 1000 and 800.0 in set(ref.nominal_length_m)
    np.testing.assert_allclose(track.agent_pose, integrate(est)[-1], atol=1e-9)
    np.testing.assert_allclose(track.gt_pose, integrate(gt)[-1], atol=1e-9)
    assert track.gt_path_length_m == pytest.approx(np.hypot(gt[:, 0], gt[:, 1]).sum())


def test_drift_is_undefined_without_motion_and_after_a_gap():
    track = EpisodeTrack()
    assert track.drift() is None
    track.add([0.5, 0, 0], [0.0, 0.0, 0.0])
    assert track.drift() is None  # the ground truth has not moved
    track.add([1.0, 0, 0], [1.0, 0.0, 0.0])
    assert track.drift() == pytest.approx((50.0, 0.0))  # 0.5 m off after 1 m
    track.add([1.0, 0, 0], None)
    assert track.drift() is None and track.gt_pose is None and track.ground_truth is None
    track.add([1.0, 0, 0], [1.0, 0.0, 0.0])
    assert track.drift() is None
    np.testing.assert_allclose(track.agent_pose, [3.5, 0, 0])
    blind = EpisodeTrack(has_ground_truth=False)
    assert blind.gt_pose is None and blind.drift() is None
    blind.add([1.0, 0, 0], None)
    np.testing.assert_allclose(blind.agent, [[0, 0, 0], [1.0, 0, 0]])


def test_reward_closed_forms():
    gt = np.array([1.0, 0.5, 3.1])
    pose = np.array([1.3, 0.1, -3.1])  # angle error wraps: 2π − 6.2 ≈ 0.0832 rad
    e = pose_error(pose, gt)
    np.testing.assert_allclose(e, [0.3, -0.4, 2 * np.pi - 6.2], atol=1e-12)
    assert reward_of(e, RewardConfig()) == pytest.approx(-(0.5 + 10 * (2 * np.pi - 6.2)))
    sq = RewardConfig(translation_weight=3.0, rotation_weight=0.0, norm="squared")
    assert reward_of(e, sq) == pytest.approx(-3.0 * 0.25)
    assert reward_of(np.zeros(3), RewardConfig()) == 0.0
    assert str(reward_of(np.zeros(3), RewardConfig())) == "0.0"  # not −0.0
    for bad in ({"translation_weight": -1.0}, {"rotation_weight": float("nan")}, {"norm": "l3"}):
        with pytest.raises(ConfigError):
            RewardConfig(**bad)


def test_action_round_trip():
    scale = action_scale(10.0, np.pi / 4)
    pose = np.array([2.5, -0.3, 0.05])
    a = encode_pose(pose, scale)
    np.testing.assert_allclose(a, [0.25, -0.03, 0.05 / (np.pi / 4)])
    np.testing.assert_allclose(decode_action(a, scale), pose, rtol=0, atol=1e-15)
    with pytest.raises(ConfigError):
        action_scale(-1.0, 1.0)
