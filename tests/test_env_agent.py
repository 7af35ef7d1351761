"""PipelineAgent in RadarReplayEnv gives exactly what Pipeline.run gives on the same log."""

import numpy as np
import pytest
from test_env_replay import write_log

import fusionodom  # noqa: F401  (registers the built-in fusers)
from fusionodom.core import Estimate, invalid_estimate
from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.envs import PipelineAgent, RadarReplayEnv, scan_of
from fusionodom.errors import ConfigError
from fusionodom.io import RadarLog
from fusionodom.pipeline import Pipeline, PipelineConfig
from fusionodom.radar import CartesianGeometry, polar_to_cartesian
from fusionodom.registry import create_fuser


class Centroid:
    """Cheap deterministic estimator: the shift of the power centroid of the Cartesian image."""

    name = "centroid"

    def __init__(self):
        self.geometry = CartesianGeometry(size=32, resolution=1.0)

    def _centroid(self, scan):
        img = polar_to_cartesian(scan.power_float, scan, self.geometry).astype(np.float64)
        c = self.geometry.coords()
        w = img.sum()
        return np.array([(img.sum(axis=1) @ -c) / w, (img.sum(axis=0) @ c) / w])

    def estimate(self, previous, current):
        if previous is None:
            return invalid_estimate(self.name, "first scan")
        d = self._centroid(previous) - self._centroid(current)
        theta = 0.01 * (float(current.power[0, 0]) - float(previous.power[0, 0])) / 255.0
        return Estimate(mean=[d[0], d[1], theta], cov=np.diag([0.1, 0.1, 0.01]), name=self.name)


class First:
    """Minimal fuser: the first valid estimate."""

    name = "first"

    def reset(self):
        pass

    def update(self, estimates, dt):
        for e in estimates.values():
            if e.valid:
                return e
        return invalid_estimate(self.name, "nothing valid")


class Speed:
    """Cheap deterministic forward-only estimator (θ unobserved), like a Doppler one."""

    name = "speed"

    def estimate(self, previous, current):
        if previous is None:
            return invalid_estimate(self.name, "first scan")
        tx = 0.5 + float(current.power.mean()) / 255.0
        return Estimate(mean=[tx, 0.0, 0.0], cov=np.diag([0.05, 0.2, UNOBSERVED_VARIANCE]),
                        name=self.name)


def _pipeline(fuser="first"):
    if fuser == "first":
        return Pipeline(estimators={"centroid": Centroid()}, fuser=First())
    # The built-in fusers refer to estimators by name: give the cheap ones those names.
    return Pipeline(estimators={"correlative": Centroid(), "doppler": Speed()},
                    fuser=create_fuser(fuser))


def _replay(env, agent, options):
    obs, info = env.reset(options=options)
    relative, poses = [], []
    while True:
        action = agent.act(obs, info)
        if info["episode_step"] > 0:
            relative.append(agent.last_step.relative.copy())
        obs, r, term, trunc, info = env.step(action)
        if info["episode_step"] > 1:
            poses.append(info["agent_relative"])
        if term or trunc:
            return np.array(relative), np.array(poses), info


@pytest.mark.parametrize(
    ("fuser", "scan_in_info"),
    [("first", True), ("first", False), ("none", True), ("softmax", True), ("kalman", True),
     ("pose-graph", True)],
)
def test_agent_equals_pipeline_run(tmp_path, scan_factory, fuser, scan_in_info):
    log = write_log(tmp_path / "log", scan_factory, n=7, rel=np.tile([1.0, 0.0, 0.0], (6, 1)))
    traj = _pipeline(fuser).run(RadarLog(log), progress=False)
    env = RadarReplayEnv(logs=[log], scan_in_info=scan_in_info)
    agent = PipelineAgent(_pipeline(fuser))
    relative, decoded, info = _replay(env, agent, {"start": 0})
    np.testing.assert_array_equal(relative, traj.relative)  # bit-identical pipeline output
    # The env's decoded action differs from it by at most the rounding of ÷scale then ×scale.
    np.testing.assert_allclose(decoded, traj.relative, rtol=0, atol=1e-14)
    np.testing.assert_allclose(info["agent_pose"], traj.poses[-1], rtol=0, atol=1e-12)
    # A second episode on the same agent resets the pipeline and gives the same answers.
    relative2, _, _ = _replay(env, agent, {"start": 0})
    np.testing.assert_array_equal(relative2, traj.relative)
    # An episode from a later start equals Pipeline.run on that suffix of the log.
    relative3, _, _ = _replay(env, agent, {"start": 3})
    suffix = _pipeline(fuser).run(list(RadarLog(log))[3:], progress=False)
    np.testing.assert_array_equal(relative3, suffix.relative)


def test_agent_repeats_its_answer_on_the_terminal_observation(tmp_path, scan_factory):
    log = write_log(tmp_path / "log", scan_factory, n=3)
    env = RadarReplayEnv(logs=[log])
    agent = PipelineAgent(_pipeline())
    obs, info = env.reset(options={"start": 0})
    for _ in range(3):
        a = agent.act(obs, info)
        obs, r, term, trunc, info = env.step(a)
    assert term
    np.testing.assert_array_equal(agent.act(obs, info), a)  # same scan: same answer


def test_scan_of_and_bad_info(tmp_path, scan_factory):
    log = write_log(tmp_path / "log", scan_factory, n=3)
    env = RadarReplayEnv(logs=[log], scan_in_info=False)
    obs, info = env.reset(options={"start": 1})
    assert "scan" not in info
    scan = scan_of(info)
    np.testing.assert_array_equal(scan.power, env.current_scan.power)
    assert scan.timestamp == info["timestamp"]
    with pytest.raises(ConfigError, match="info lacks"):
        PipelineAgent(_pipeline()).act(obs, {"log": str(log)})
    with pytest.raises(ConfigError, match="Pipeline"):
        PipelineAgent(object())


@pytest.fixture(scope="module")
def sim_log(tmp_path_factory):
    from fusionodom.sim import SensorConfig, write_log

    path = tmp_path_factory.mktemp("sim") / "log"
    # Small enough to be quick, large enough for the Doppler estimator to answer.
    write_log(path, route="mixed", duration_s=2.0, seed=5,
              sensor=SensorConfig(num_azimuths=128, num_bins=512, bin_size_m=0.25))
    return path


@pytest.mark.parametrize("fuser", ["softmax", "kalman", "pose-graph"])
def test_agent_equals_pipeline_run_with_built_in_estimators(sim_log, fuser):
    # The agent streams (it must act on each scan as it comes): it equals a run of the
    # causal matcher; with the default lookahead a run also sees the next scan.
    config = PipelineConfig(estimators=("correlative", "doppler"), fuser=fuser,
                            estimator_options={"correlative": {"cart_pixels": 64,
                                                               "deskew": {"lookahead": 0}}})
    traj = Pipeline.from_config(config).run(RadarLog(sim_log), progress=False)
    env = RadarReplayEnv(logs=[sim_log], observation="doppler")
    relative, decoded, info = _replay(env, PipelineAgent(Pipeline.from_config(config)),
                                      {"start": 0})
    assert relative.shape == traj.relative.shape == (len(RadarLog(sim_log)) - 1, 3)
    for name in ("correlative", "doppler"):  # both built-ins really took part
        assert np.isfinite(traj.estimates[name]).all()
    np.testing.assert_array_equal(relative, traj.relative)
    np.testing.assert_allclose(decoded, traj.relative, rtol=0, atol=1e-14)
    np.testing.assert_allclose(info["agent_pose"], traj.poses[-1], rtol=0, atol=1e-12)
