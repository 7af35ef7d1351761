import numpy as np
import pytest

from fusionodom.core import Estimate, invalid_estimate
from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.errors import ConfigError
from fusionodom.geometry import compose, integrate
from fusionodom.io import LogWriter, RadarConfig, RadarLog
from fusionodom.pipeline import Pipeline, PipelineConfig, Trajectory, ground_truth_trajectory

REL = np.array(
    [
        [1.0, 0.1, 0.02],
        [1.2, -0.1, 0.01],
        [0.9, 0.0, -0.03],
        [1.1, 0.05, 0.0],
        [1.0, 0.0, 0.01],
        [0.8, 0.02, 0.02],
    ]
)


class Oracle:
    """Answers with the known motion between two timestamps; optionally hides some."""

    name = "oracle"

    def __init__(self, table, invalid_at=(), hide_theta=False):
        self.table, self.invalid_at, self.hide_theta = table, set(invalid_at), hide_theta

    def estimate(self, previous, current):
        if previous is None or current.timestamp in self.invalid_at:
            return invalid_estimate(self.name, "hidden")
        mean = self.table[(previous.timestamp, current.timestamp)]
        cov = np.diag([0.01, 0.01, UNOBSERVED_VARIANCE if self.hide_theta else 1e-4])
        return Estimate(mean=mean, cov=cov, name=self.name)


class First:
    """Minimal fuser: the first valid estimate (the real fusers have their own tests)."""

    name = "first"

    def reset(self):
        self.calls = 0

    def update(self, estimates, dt):
        self.calls += 1
        for e in estimates.values():
            if e.valid:
                return e
        return invalid_estimate(self.name, "nothing valid")


def _log(tmp_path, scan_factory, n=7):
    scans = [scan_factory(t0=1_600_000_000_000_000 + k * 250_000, seed=k) for k in range(n)]
    ts = np.array([s.timestamp for s in scans])
    with LogWriter(tmp_path / "log", config=RadarConfig(bin_size_m=0.25, chirp="even_up")) as w:
        for s in scans:
            w.write(s)
        w.write_odometry(ts[:-1], ts[1:], REL[: n - 1])
    table = {(int(a), int(b)): REL[i] for i, (a, b) in enumerate(zip(ts[:-1], ts[1:], strict=True))}
    return RadarLog(tmp_path / "log"), table, ts


def test_run_integrates_known_motion(tmp_path, scan_factory):
    log, table, ts = _log(tmp_path, scan_factory)
    p = Pipeline(estimators={"oracle": Oracle(table)}, fuser=First())
    traj = p.run(log, progress=False)
    np.testing.assert_array_equal(traj.timestamps, ts)
    np.testing.assert_allclose(traj.relative, REL, atol=1e-12)
    np.testing.assert_allclose(traj.poses, integrate(REL), atol=1e-12)
    np.testing.assert_allclose(traj.estimates["oracle"], REL)
    assert not traj.coasted.any()
    gt = ground_truth_trajectory(log)
    np.testing.assert_allclose(gt.relative, REL)


def test_invalid_step_coasts_on_constant_velocity(tmp_path, scan_factory):
    log, table, ts = _log(tmp_path, scan_factory)
    p = Pipeline(estimators={"oracle": Oracle(table, invalid_at={int(ts[3])})}, fuser=First())
    traj = p.run(log, progress=False)
    # Step 3 (scan 2 → 3) repeats the previous fused motion (same dt).
    np.testing.assert_allclose(traj.relative[2], REL[1])
    assert traj.coasted.tolist() == [False, False, True, False, False, False]
    np.testing.assert_allclose(traj.relative[3:], REL[3:])


def test_unobserved_component_from_prior(tmp_path, scan_factory):
    log, table, _ = _log(tmp_path, scan_factory)
    p = Pipeline(estimators={"oracle": Oracle(table, hide_theta=True)}, fuser=First(), prior="zero")
    traj = p.run(log, progress=False)
    np.testing.assert_allclose(traj.relative[:, :2], REL[:, :2])
    np.testing.assert_allclose(traj.relative[:, 2], 0.0)
    assert traj.coasted.all()


def test_corrupt_scan_is_bridged(tmp_path, scan_factory):
    log, table, ts = _log(tmp_path, scan_factory)
    # Scan 3 unreadable; the oracle answers 2 → 4 with the composed true motion.
    table[(int(ts[2]), int(ts[4]))] = compose(REL[2], REL[3])
    p = log.scan_path(3)
    p.write_bytes(p.read_bytes()[:50])
    traj = Pipeline(estimators={"oracle": Oracle(table)}, fuser=First()).run(log, progress=False)
    assert [i for i, _ in traj.skipped] == [3]
    np.testing.assert_array_equal(traj.timestamps, ts)  # every listed scan has a pose
    # Scan 3 is bridged on the constant-velocity prior...
    np.testing.assert_allclose(traj.relative[2], REL[1])
    # ...and scan 4 lands exactly where it truly is.
    np.testing.assert_allclose(traj.poses[4], integrate(REL)[4], atol=1e-12)
    np.testing.assert_allclose(traj.poses[-1], integrate(REL)[-1], atol=1e-12)


def test_step_api_and_timing(tmp_path, scan_factory):
    log, table, ts = _log(tmp_path, scan_factory, n=3)
    p = Pipeline(estimators={"oracle": Oracle(table)}, fuser=First())
    s0 = p.step(log[0])
    assert s0.previous_timestamp is None and s0.fused is None
    s1 = p.step(log[1])
    assert s1.dt == pytest.approx(0.25)
    assert set(s1.timing_s) == {"oracle", "fuser", "total"}
    np.testing.assert_allclose(s1.relative, REL[0])
    with pytest.raises(ConfigError, match="time order"):
        p.step(log[0])


def test_csv_round_trip(tmp_path):
    ts = 1_000_000 + 250_000 * np.arange(7)
    t = Trajectory(timestamps=ts, relative=REL, name="x")
    t.to_csv(tmp_path / "o.csv")
    back = Trajectory.from_csv(tmp_path / "o.csv")
    np.testing.assert_array_equal(back.timestamps, ts)
    np.testing.assert_allclose(back.relative, REL)


def test_config_validation(tmp_path):
    with pytest.raises(ConfigError, match="at least one"):
        PipelineConfig(estimators=())
    with pytest.raises(ConfigError, match="unknown keys"):
        PipelineConfig.from_dict({"fuserr": "softmax"})
    with pytest.raises(ConfigError, match="prior"):
        PipelineConfig(prior="magic")
    assert PipelineConfig(estimators="correlative, doppler").estimators == (
        "correlative",
        "doppler",
    )
    (tmp_path / "c.json").write_text('{"estimators": ["doppler"], "fuser": "none"}')
    c = PipelineConfig.from_file(tmp_path / "c.json")
    assert c.estimators == ("doppler",) and c.fuser == "none"


@pytest.mark.parametrize(
    "data",
    [{"estimators": 5}, {"estimator_options": ["doppler"]}, {"fuser_options": [1]}],
)
def test_config_wrong_json_types_are_config_errors(data):
    # A number for the estimator list or a list for an options object is bad user input.
    with pytest.raises(ConfigError, match="cfg.json"):
        PipelineConfig.from_dict(data, where="cfg.json")


def test_fuser_reading_a_missing_estimator_is_refused():
    import fusionodom

    with pytest.raises(ConfigError, match=r"reads estimator\(s\) \['correlative'\]"):
        Pipeline(estimators={"oracle": Oracle({})}, fuser=fusionodom.create_fuser("none"))
    with pytest.raises(ConfigError, match="doppler"):
        Pipeline.from_config(PipelineConfig(estimators=("correlative",), fuser="softmax"))


@pytest.mark.parametrize("n", [0, -1])
def test_max_scans_must_be_positive(n):
    pipe = Pipeline.from_config()
    with pytest.raises(ConfigError, match="max_scans"):
        pipe.run([], max_scans=n, progress=False)


@pytest.mark.parametrize(
    ("cfg", "owner"),
    [
        ({"fuser": "kalman", "fuser_options": {"accel_noise": 5}}, "kalman"),
        ({"fuser_options": {"tx_support": 3}}, "softmax"),
        ({"estimator_options": {"doppler": {"tx_support_m": 3}}}, "doppler"),
    ],
)
def test_option_of_the_wrong_type_is_a_config_error(cfg, owner):
    # A JSON number where a tuple is expected raised a bare TypeError while validating.
    with pytest.raises(ConfigError, match=owner):
        Pipeline.from_config(cfg)


class _Listening(Oracle):
    """An oracle that records the fused poses the pipeline hands back."""

    def __init__(self, table):
        super().__init__(table)
        self.heard = []

    def observe_fused(self, previous, current, relative, dt):
        self.heard.append((int(previous.timestamp), int(current.timestamp), relative.copy(), dt))


def test_estimators_hear_the_fused_pose_of_each_pair(tmp_path, scan_factory):
    log, table, ts = _log(tmp_path, scan_factory)
    est = _Listening(table)
    Pipeline(estimators={"oracle": est}, fuser=First()).run(log, progress=False)
    pairs = list(zip(ts[:-1].tolist(), ts[1:].tolist(), strict=True))
    assert [(a, b) for a, b, _, _ in est.heard] == pairs
    np.testing.assert_allclose([r for _, _, r, _ in est.heard], REL, atol=1e-12)
    np.testing.assert_allclose([d for *_, d in est.heard], np.diff(ts) * 1e-6)


def test_compare_rows_equal_plain_runs_with_fused_feedback(sim_log):
    """An estimator that hears the fused poses is not shared between compared methods."""
    from fusionodom.pipeline.comparison import compare

    opts = {"correlative": {"cart_pixels": 64, "deskew": {"fused_prior": True, "lookahead": 0}}}
    methods = {
        f: PipelineConfig(estimators=("correlative", "doppler"), fuser=f, estimator_options=opts)
        for f in ("softmax", "kalman")
    }
    log = RadarLog(sim_log)
    results = compare(log, methods, progress=False, max_scans=12)
    for r in results:
        plain = Pipeline.from_config(methods[r.name]).run(log, progress=False, max_scans=12)
        np.testing.assert_array_equal(r.trajectory.relative, plain.relative)
