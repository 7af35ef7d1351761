"""RadarReplayEnv under Gymnasium's vector environments and wrappers."""

import gymnasium
import numpy as np
import pytest
from test_env_replay import REL, write_log

import fusionodom  # noqa: F401  (registers the environment)
from fusionodom.envs import ENV_ID, RadarReplayEnv


@pytest.fixture
def logs(tmp_path, scan_factory):
    return [write_log(tmp_path / f"log{i}", scan_factory, n=4, t0=1_600_000_000_000_000 + i * 10**9)
            for i in range(2)]


def _make(logs, **kw):
    return lambda: gymnasium.make(ENV_ID, logs=[str(p) for p in logs], **kw)


def _single_run(logs, seed, n_steps, actions, **kw):
    """Observations, rewards and flags of one env stepped by hand (the reference)."""
    env = _make(logs, **kw)()
    obs, info = env.reset(seed=seed)
    out = [(obs, 0.0, False, False)]
    for t in range(n_steps):
        obs, r, term, trunc, info = env.step(actions[t])
        out.append((obs, r, term, trunc))
        if term or trunc:
            break
    return out


@pytest.mark.parametrize("vector", ["sync", "async"])
def test_vector_env_matches_single_envs(logs, vector):
    kw = {"observation": ("polar", "cartesian"), "cartesian_size": 16}
    if vector == "async":
        kw["scan_in_info"] = False  # keep the pipes light; the scan is named by log/index
        venv = gymnasium.vector.AsyncVectorEnv([_make(logs, **kw)] * 2)
    else:
        venv = gymnasium.vector.SyncVectorEnv([_make(logs, **kw)] * 2)
    assert venv.single_observation_space["polar"].shape == (64, 128)
    assert venv.observation_space["polar"].shape == (2, 64, 128)
    seeds = [3, 11]
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.2, 0.2, size=(3, 2, 3))
    obs, info = venv.reset(seed=seeds)
    assert info["scan_index"].shape == (2,)
    got = [(obs, np.zeros(2), np.zeros(2, bool), np.zeros(2, bool))]
    for t in range(3):
        obs, r, term, trunc, info = venv.step(actions[t])
        got.append((obs, r, term, trunc))
    venv.close()
    for i, seed in enumerate(seeds):
        ref = _single_run(logs, seed, 3, actions[:, i], **kw)
        for t, (o, r, term, trunc) in enumerate(ref):  # before any autoreset
            np.testing.assert_array_equal(got[t][0]["polar"][i], o["polar"])
            np.testing.assert_array_equal(got[t][0]["cartesian"][i], o["cartesian"])
            assert got[t][1][i] == pytest.approx(r)
            assert bool(got[t][2][i]) == term and bool(got[t][3][i]) == trunc


def test_record_episode_statistics_and_time_limit(logs):
    env = gymnasium.wrappers.RecordEpisodeStatistics(
        gymnasium.wrappers.TimeLimit(RadarReplayEnv(logs=logs), max_episode_steps=10)
    )
    obs, info = env.reset(options={"log": 0, "start": 0})
    total, steps = 0.0, 0
    while True:
        obs, r, term, trunc, info = env.step(np.zeros(3))
        total += r
        steps += 1
        if term or trunc:
            break
    assert term and not trunc and steps == 4
    assert info["episode"]["l"] == 4
    assert info["episode"]["r"] == pytest.approx(total)
    # Zero answers against REL: reward −(‖t‖ + 10 |θ|) summed over the 3 scored steps.
    expect = -sum(np.hypot(*REL[k, :2]) + 10 * abs(REL[k, 2]) for k in range(3))
    assert total == pytest.approx(expect)

    short = gymnasium.wrappers.TimeLimit(RadarReplayEnv(logs=logs), max_episode_steps=2)
    short.reset(options={"log": 1, "start": 0})
    assert short.step(np.zeros(3))[3] is False
    assert short.step(np.zeros(3))[3] is True
