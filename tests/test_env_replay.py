"""RadarReplayEnv: Gymnasium API conformance, episode semantics, rewards, bad input."""

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import fusionodom  # noqa: F401  (registers the environment)
from fusionodom.envs import (
    ENV_ID,
    FIRST_SCAN_REASON,
    InvalidActionError,
    RadarReplayEnv,
    RewardConfig,
)
from fusionodom.envs.frame import AGENT_COLOUR, GT_COLOUR
from fusionodom.errors import ConfigError, FusionOdomError, LogFormatError
from fusionodom.geometry import compose, integrate
from fusionodom.io import LogWriter, RadarConfig
from fusionodom.metrics import evaluate_relative

T0 = 1_600_000_000_000_000
DT_US = 250_000
REL = np.array(
    [[1.0, 0.1, 0.02], [1.2, -0.1, 0.01], [0.9, 0.0, -0.03], [1.1, 0.05, 0.0], [1.0, 0.0, 0.01]]
)


def write_log(path, scan_factory, *, n=6, rel=REL, gt_pairs=None, bins=128, chirp="even_up",
              zero_power=False, t0=T0):
    """A tiny log of n random scans (64 azimuths) with ground truth ``rel`` (or a subset)."""
    power = np.zeros((64, bins), np.uint8) if zero_power else None
    scans = [scan_factory(t0=t0 + k * DT_US, seed=k, bins=bins, power=power,
                          chirp="even_up" if chirp != "none" else "none") for k in range(n)]
    ts = np.array([s.timestamp for s in scans])
    with LogWriter(path, config=RadarConfig(bin_size_m=0.25, chirp=chirp)) as w:
        for s in scans:
            w.write(s)
        if rel is not None:
            keep = np.arange(n - 1) if gt_pairs is None else np.asarray(gt_pairs)
            w.write_odometry(ts[:-1][keep], ts[1:][keep], np.asarray(rel)[: n - 1][keep])
    return path


@pytest.fixture
def log_dir(tmp_path, scan_factory):
    return write_log(tmp_path / "log", scan_factory)


def run_episode(env, actions_for, options=None, seed=None):
    """Step to the end; ``actions_for(info)`` gives each action. Returns the transitions."""
    obs, info = env.reset(seed=seed, options=options)
    out = []
    while True:
        obs, r, term, trunc, info = env.step(actions_for(info))
        out.append((obs, r, term, trunc, info))
        if term or trunc:
            return out


# ------------------------------------------------------------------ check_env
FORMS = ["polar", "doppler", "cartesian", "doppler_cartesian", ("polar", "doppler", "cartesian")]


@pytest.mark.parametrize("form", FORMS, ids=str)
@pytest.mark.parametrize("dtype", ["float32", "uint8"])
def test_check_env_passes_without_warnings(log_dir, form, dtype):
    env = gymnasium.make(ENV_ID, logs=[log_dir], observation=form, dtype=dtype,
                         cartesian_size=32, render_mode="rgb_array", render_size=32)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
        # Gymnasium's passive checker (on by default in make) stays quiet over an episode.
        env.reset(seed=1, options={"start": 0})
        while not any(env.step(env.action_space.sample())[2:4]):
            pass
    forms = (form,) if isinstance(form, str) else form
    assert set(env.observation_space.spaces) == {*forms, "dt"}
    env.close()


def test_spaces_shapes_and_bounds(log_dir):
    env = RadarReplayEnv(logs=log_dir, observation=("polar", "doppler", "cartesian"),
                         dtype="uint8", cartesian_size=40)
    sp = env.observation_space.spaces
    assert sp["polar"].shape == (64, 128) and sp["polar"].dtype == np.uint8
    assert sp["doppler"].shape == (2, 32, 128)
    assert sp["cartesian"].shape == (40, 40)
    assert np.isfinite(sp["dt"].high).all() and sp["dt"].dtype == np.float32
    assert env.action_space.shape == (3,)
    np.testing.assert_array_equal(env.action_space.low, -1.0)
    np.testing.assert_array_equal(env.action_space.high, 1.0)
    obs, info = env.reset(options={"log": 0, "start": 0})
    scan = info["scan"]
    np.testing.assert_array_equal(obs["polar"], scan.power)
    np.testing.assert_array_equal(obs["doppler"][0], scan.power[0::2])  # even_up: rows 0, 2, …
    np.testing.assert_array_equal(obs["doppler"][1], scan.power[1::2])
    assert obs["dt"][0] == 0.0


def test_cartesian_observation_matches_radar_module(log_dir):
    from fusionodom.radar import CartesianGeometry, polar_to_cartesian

    env = RadarReplayEnv(logs=log_dir, observation="cartesian", cartesian_size=48,
                         cartesian_resolution=0.5)
    obs, info = env.reset(options={"start": 2})
    ref = polar_to_cartesian(info["scan"].power_float, info["scan"],
                             CartesianGeometry(size=48, resolution=0.5))
    np.testing.assert_allclose(obs["cartesian"], np.clip(ref, 0, 1), atol=0)


# ---------------------------------------------------------- episode semantics
def test_episode_timing_rewards_and_info(log_dir):
    cfg = RewardConfig(translation_weight=2.0, rotation_weight=5.0)
    env = RadarReplayEnv(logs=[log_dir], reward=cfg)
    delta = np.array([0.3, -0.4, 0.02])  # ‖Δt‖ = 0.5 m

    def act(info):
        k = info["scan_index"]
        return env.pose_to_action(REL[k - 1] + delta if k > 0 else np.zeros(3))

    obs, info = env.reset(options={"start": 0})
    assert info["episode_step"] == 0 and info["scan_index"] == 0 and info["dt"] == 0.0
    assert "previous_timestamp" not in info
    steps = []
    while True:
        obs, r, term, trunc, info = env.step(act(info))
        steps.append((r, term, trunc, info))
        if term or trunc:
            break
    assert len(steps) == 6  # one step per scan
    r0, _, _, i0 = steps[0]
    assert r0 == 0.0 and i0["reward_reason"] == FIRST_SCAN_REASON and "gt_relative" not in i0
    assert i0["scan_index"] == 1 and i0["scored_index"] == 0
    assert i0["dt"] == pytest.approx(0.25) and obs["dt"].dtype == np.float32
    assert i0["previous_timestamp"] == T0 and i0["timestamp"] == T0 + DT_US
    for k, (r, term, trunc, info) in enumerate(steps[1:], start=1):
        assert info["scored_index"] == k
        np.testing.assert_allclose(info["gt_relative"], REL[k - 1])
        np.testing.assert_allclose(info["error"], delta, atol=1e-12)
        assert r == pytest.approx(-(2.0 * 0.5 + 5.0 * 0.02), abs=1e-12)
        assert term == (k == 5) and trunc is False
    # The terminal observation repeats the last scan.
    assert steps[-1][3]["scan_index"] == 5
    # Running drift: the metrics module's number for the episode so far.
    est = REL + delta
    ref = evaluate_relative(REL, est)
    last = steps[-1][3]
    assert last["drift_pct"] == pytest.approx(ref.translation_error_pct, rel=1e-9)
    assert last["drift_deg_per_km"] == pytest.approx(ref.rotation_error_deg_per_km, rel=1e-9)
    np.testing.assert_allclose(last["agent_pose"], integrate(est)[-1], atol=1e-12)
    np.testing.assert_allclose(last["gt_pose"], integrate(REL)[-1], atol=1e-12)
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(np.zeros(3))


def test_squared_reward_and_action_scale(log_dir):
    env = RadarReplayEnv(logs=log_dir, reward={"norm": "squared", "rotation_weight": 100.0},
                         max_translation_m=4.0, max_rotation_rad=0.5)
    np.testing.assert_array_equal(env.action_scale, [4.0, 4.0, 0.5])
    env.reset(options={"start": 1})
    env.step(np.zeros(3))
    _, r, *_ = env.step(np.array([1.0, 0.0, 0.1]))  # pose (4, 0, 0.05) against REL[1]
    e = np.array([4.0, 0.0, 0.05]) - REL[1]
    assert r == pytest.approx(-(e[0] ** 2 + e[1] ** 2) - 100.0 * e[2] ** 2, abs=1e-12)


def test_truncation_by_time_limit_as_gymnasium_does(log_dir):
    # The environment itself only terminates, at the end of the log (N scans: N steps).
    env = RadarReplayEnv(logs=log_dir)
    n = len(env.logs[0])
    out = run_episode(env, lambda info: np.zeros(3), options={"start": 0})
    assert [(t, u) for _, _, t, u, _ in out] == [(False, False)] * (n - 1) + [(True, False)]
    # make(..., max_episode_steps=n) wraps it in TimeLimit: truncated after n steps.
    wrapped = gymnasium.make(ENV_ID, logs=[log_dir], max_episode_steps=3)
    assert wrapped.spec.max_episode_steps == 3
    out = run_episode(wrapped, lambda info: np.zeros(3), options={"start": 0})
    assert [(t, u) for _, _, t, u, _ in out] == [(False, False)] * 2 + [(False, True)]
    with pytest.raises(TypeError, match="max_episode_steps"):
        RadarReplayEnv(logs=log_dir, max_episode_steps=2)  # no second, hand-written limit


def test_seeded_resets_are_deterministic(tmp_path, scan_factory):
    logs = [write_log(tmp_path / f"log{i}", scan_factory, n=6, t0=T0 + i * 10**9) for i in range(3)]

    def starts(seed):
        env = RadarReplayEnv(logs=logs)
        seq = [env.reset(seed=seed)[1]]
        seq += [env.reset()[1] for _ in range(11)]
        return [(i["log_index"], i["scan_index"]) for i in seq]

    a, b, c = starts(7), starts(7), starts(8)
    assert a == b
    assert a != c
    assert {k for k, _ in a} == {0, 1, 2}  # every log gets drawn
    assert all(0 <= s <= 4 for _, s in a)  # the last scan never starts an episode
    env = RadarReplayEnv(logs=logs, random_start=False)
    assert all(env.reset(seed=s)[1]["scan_index"] == 0 for s in range(5))
    obs1, _ = env.reset(seed=3)
    obs2, _ = env.reset(seed=3)
    np.testing.assert_array_equal(obs1["polar"], obs2["polar"])


def test_reset_options(tmp_path, scan_factory):
    logs = [write_log(tmp_path / f"log{i}", scan_factory, t0=T0 + i * 10**9) for i in range(2)]
    env = RadarReplayEnv(logs=logs)
    _, info = env.reset(options={"log": 1, "start": 3})
    assert (info["log_index"], info["scan_index"]) == (1, 3)
    _, info = env.reset(options={"log": str(logs[0]), "start": 5})
    assert (info["log_index"], info["scan_index"]) == (0, 5)
    for bad in ({"log": 2}, {"log": "/nowhere"}, {"start": 6}, {"start": -1}, {"begin": 0}):
        with pytest.raises(ConfigError):
            env.reset(options=bad)


def test_log_without_ground_truth_replays_with_zero_reward(tmp_path, scan_factory):
    log = write_log(tmp_path / "nogt", scan_factory, rel=None)
    env = RadarReplayEnv(logs=[log])
    out = run_episode(env, lambda info: np.array([0.5, 0.0, 0.0]), options={"start": 0})
    assert len(out) == 6
    for _, r, _, _, info in out:
        assert r == 0.0 and info["has_ground_truth"] is False
        assert "gt_relative" not in info and "drift_pct" not in info and "gt_pose" not in info
    reason = out[1][4]["reward_reason"]
    assert "no ground truth" in reason and str(log) in reason
    walk = integrate(np.tile([5.0, 0, 0], (5, 1)))  # the answers still integrate
    np.testing.assert_allclose(out[-1][4]["agent_pose"], walk[-1])


def test_partial_ground_truth_scores_what_it_can(tmp_path, scan_factory):
    log = write_log(tmp_path / "part", scan_factory, gt_pairs=[0, 1, 3, 4])  # pair 2→3 missing
    env = RadarReplayEnv(logs=[log])
    out = run_episode(env, lambda info: np.zeros(3), options={"start": 0})
    rewards = [r for _, r, *_ in out]
    assert rewards[3] == 0.0 and "scan 3 in scan 2's frame" in out[3][4]["reward_reason"]
    assert rewards[4] < 0 and "gt_relative" in out[4][4]
    assert "drift_pct" in out[2][4] and "drift_pct" not in out[4][4]  # a gap ends the drift


def test_corrupt_scan_is_skipped_and_ground_truth_chained(tmp_path, scan_factory):
    log = write_log(tmp_path / "bad", scan_factory)
    bad_png = sorted((log / "radar").glob("*.png"))[2]
    bad_png.write_bytes(b"not a png")
    env = RadarReplayEnv(logs=[log])
    out = run_episode(env, lambda info: np.zeros(3), options={"start": 0})
    idx = [info["scan_index"] for *_, info in out]
    assert idx == [1, 3, 4, 5, 5]
    assert out[1][4]["skipped"][0][0] == 2 and str(bad_png) in out[1][4]["skipped"][0][1]
    np.testing.assert_allclose(out[2][4]["gt_relative"], compose(REL[1], REL[2]), atol=1e-12)
    assert out[1][4]["dt"] == pytest.approx(0.5)


# ------------------------------------------------------------------ bad input
def test_construction_refuses_bad_logs(tmp_path, scan_factory):
    with pytest.raises(ConfigError, match="empty"):
        RadarReplayEnv(logs=[])
    not_log = tmp_path / "notalog"
    not_log.mkdir()
    with pytest.raises(LogFormatError, match=str(not_log)):
        RadarReplayEnv(logs=[not_log])
    with pytest.raises(LogFormatError, match=str(tmp_path / "missing")):
        RadarReplayEnv(logs=[tmp_path / "missing"])
    a = write_log(tmp_path / "a", scan_factory, n=3)
    b = write_log(tmp_path / "b", scan_factory, n=3, bins=96)
    with pytest.raises(LogFormatError, match=r"b: scans of 64 azimuths × 96 bins"):
        RadarReplayEnv(logs=[a, b])
    plain = write_log(tmp_path / "plain", scan_factory, n=3, chirp="none")
    with pytest.raises(ConfigError, match=str(plain)):
        RadarReplayEnv(logs=[plain], observation="doppler")
    RadarReplayEnv(logs=[plain], observation="polar")  # fine without Doppler forms
    for kwargs in ({"observation": "sonar"}, {"dtype": "float16"}, {"reward": {"w": 1}},
                   {"render_mode": "human"}, {"max_translation_m": 0.0},
                   {"cartesian_size": 1}):
        with pytest.raises(ConfigError):
            RadarReplayEnv(logs=[a], **kwargs)


@pytest.mark.parametrize(
    "action", [np.zeros(2), np.zeros((3, 1)), np.array([0.0, np.nan, 0.0]),
               np.array([np.inf, 0.0, 0.0]), "forward", [0.1, 0.2]],
    ids=["short", "column", "nan", "inf", "string", "list2"],
)
def test_bad_actions_raise_a_clear_error(log_dir, action):
    env = RadarReplayEnv(logs=[log_dir])
    env.reset(options={"start": 0})
    with pytest.raises(InvalidActionError, match="action") as exc:
        env.step(action)
    assert isinstance(exc.value, gymnasium.error.InvalidAction)
    assert isinstance(exc.value, FusionOdomError)
    env.step([0.0, 0.0, 0.0])  # a plain list of 3 numbers is fine; the episode goes on


def test_step_before_reset_raises_reset_needed(log_dir):
    with pytest.raises(gymnasium.error.ResetNeeded):
        RadarReplayEnv(logs=[log_dir]).step(np.zeros(3))
    with pytest.raises(gymnasium.error.ResetNeeded):
        gymnasium.make(ENV_ID, logs=[log_dir]).step(np.zeros(3))
    with pytest.raises(gymnasium.error.ResetNeeded):
        RadarReplayEnv(logs=[log_dir], render_mode="rgb_array").render()


# ---------------------------------------------------------------------- render
def _colour_near(frame, row, col, colour):
    win = frame[row - 1: row + 2, col - 1: col + 2].reshape(-1, 3).astype(int)
    return bool(np.any(np.all(np.abs(win - np.array(colour)) < 60, axis=1)))


def test_render_draws_ground_truth_and_agent_trajectories(tmp_path, scan_factory):
    straight = np.tile([2.0, 0.0, 0.0], (5, 1))
    log = write_log(tmp_path / "straight", scan_factory, rel=straight, zero_power=True)
    env = RadarReplayEnv(logs=[log], render_mode="rgb_array", render_size=64)  # 1 m / pixel
    assert env.render_geometry.resolution == pytest.approx(1.0)
    env.reset(options={"start": 0})
    for _ in range(4):  # the agent answers half the motion; now at scan 4, scored up to 3
        env.step(env.pose_to_action([1.0, 0.0, 0.0]))
    frame = env.render()
    assert frame.shape == (64, 64, 3) and frame.dtype == np.uint8
    c = 31.5
    # Anchor: scan 4's true pose (8, 0). GT runs from x = −8 (scan 0) to 0 behind the
    # sensor; the agent believes scans 0..3 are at 0..3 m, i.e. x = −8 … −5 here.
    assert _colour_near(frame, int(c + 1.0), int(c), GT_COLOUR)
    assert _colour_near(frame, int(c + 6.5), int(c), AGENT_COLOUR)
    assert not _colour_near(frame, int(c + 1.0), int(c), AGENT_COLOUR)
    assert not _colour_near(frame, int(c + 6.5), int(c) + 8, AGENT_COLOUR)
    assert frame[50, 5].max() == 0 and frame[60, 60].max() == 0  # the empty scan stays black
    with pytest.warns(UserWarning, match="render_mode"):
        RadarReplayEnv(logs=[log]).render()


def test_registration_is_idempotent(log_dir):
    import importlib

    import fusionodom.envs

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        importlib.reload(fusionodom.envs)  # a second registration would warn
    spec = gymnasium.spec(ENV_ID)
    assert spec.entry_point == "fusionodom.envs.replay:RadarReplayEnv"
    env = gymnasium.make(ENV_ID, logs=str(log_dir))
    assert isinstance(env.unwrapped, RadarReplayEnv)
