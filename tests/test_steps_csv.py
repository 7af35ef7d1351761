"""steps.csv: per-step estimates, sigmas and fuser diagnostics; NEES against known errors."""

import numpy as np
import pytest
from test_pipeline import REL, Oracle, _log

from fusionodom import create_fuser
from fusionodom.metrics import axis_calibration, calibration
from fusionodom.pipeline import Pipeline, ground_truth_trajectory
from fusionodom.pipeline.steps import StepRecorder


class Biased(Oracle):
    """The oracle's motion with a known t_x error per step and a claimed σ_x of 0.1 m."""

    name = "biased"

    def __init__(self, table, errors):
        super().__init__(table)
        self.errors = errors

    def estimate(self, previous, current):
        e = super().estimate(previous, current)
        if not e.valid:
            return e
        from fusionodom.core import Estimate

        k = sorted(self.table).index((previous.timestamp, current.timestamp))
        mean = e.mean.copy()
        mean[0] += self.errors[k]
        return Estimate(mean=mean, cov=np.diag([0.01, 0.01, 1e-4]), name=self.name)


def test_rows_hold_each_estimate_and_the_fusers_weights(tmp_path, scan_factory):
    log, table, ts = _log(tmp_path, scan_factory)
    errors = np.array([0.1, -0.2, 0.0, 0.3, -0.1, 0.05])
    rec = StepRecorder(["oracle", "biased"])
    pipe = Pipeline(
        estimators={"oracle": Oracle(table), "biased": Biased(table, errors)},
        fuser=create_fuser("kalman"),
    )
    pipe.run(log, progress=False, on_step=rec)
    path = rec.write(tmp_path / "steps.csv")
    back = StepRecorder.from_csv(path)
    assert back.estimators == ("oracle", "biased")
    assert len(back.rows) == len(ts) - 1
    # Oxford's convention, as odometry.csv: source = the later scan, destination = earlier.
    np.testing.assert_array_equal(back.column("source_radar_timestamp"), ts[1:])
    np.testing.assert_array_equal(back.column("destination_radar_timestamp"), ts[:-1])
    np.testing.assert_allclose(back.column("oracle_x"), REL[:, 0])
    np.testing.assert_allclose(back.column("biased_x"), REL[:, 0] + errors)
    np.testing.assert_allclose(back.column("biased_sx"), 0.1)
    np.testing.assert_allclose(back.column("oracle_syaw"), 0.01)
    # The Kalman filter reports its gate decision per estimator (0 or 1).
    assert set(back.column("fuser_gated_oracle")) <= {0.0, 1.0}
    assert "fuser_nis_biased" in back.columns()


def test_calibration_of_known_errors(tmp_path, scan_factory):
    log, table, ts = _log(tmp_path, scan_factory)
    errors = np.array([0.1, -0.2, 0.0, 0.3, -0.1, 0.05])
    rec = StepRecorder(["biased"])
    none = create_fuser("none", source="biased")
    pipe = Pipeline(estimators={"biased": Biased(table, errors)}, fuser=none)
    pipe.run(log, progress=False, on_step=rec)
    cal = rec.calibration(ground_truth_trajectory(log))
    # e/σ = errors / 0.1: NEES = mean((10 e)²); inside 2σ: |e| <= 0.2 (5 of 6).
    assert cal["biased"]["tx"]["nees"] == pytest.approx(np.mean((errors / 0.1) ** 2))
    assert cal["biased"]["tx"]["within_2sigma"] == pytest.approx(5 / 6)
    assert cal["biased"]["ty"]["nees"] == pytest.approx(0.0, abs=1e-20)


def test_softmax_weights_are_columns_named_by_estimator():
    from test_fuser_softmax import scan, velocity

    from fusionodom.pipeline.steps import fuser_columns

    out = create_fuser("softmax", tau_w=0.05).update(
        {"correlative": scan(), "doppler": velocity()}, 0.25
    )
    cols = fuser_columns(out)
    assert cols["fuser_w_correlative"] + cols["fuser_w_doppler"] == pytest.approx(1.0)
    assert cols["fuser_c_doppler"] == out.info["c_D"]
    assert "fuser_used" not in cols  # text diagnostics stay out of the CSV


def test_gaussian_errors_are_calibrated_and_unobserved_axes_are_not_scored():
    rng = np.random.default_rng(0)
    n = 20000
    sigma = np.full((n, 3), [0.05, 0.02, 1e3])
    gt = np.zeros((n, 3))
    est = rng.normal(0.0, sigma[0, :2], (n, 2))
    cal = calibration(gt, np.column_stack([est, np.zeros(n)]), sigma)
    assert cal["tx"].nees == pytest.approx(1.0, abs=0.03)
    assert cal["ty"].within_2sigma == pytest.approx(0.9545, abs=0.005)
    assert cal["theta"].frames == 0
    # Over-confident by 2x in σ: NEES 4.
    assert axis_calibration(est[:, 0], np.full(n, 0.025)).nees == pytest.approx(4.0, rel=0.03)


def test_evaluate_reports_nees_from_a_runs_steps_csv(tmp_path, scan_factory, capsys):
    import json

    from fusionodom.cli import main

    log, table, ts = _log(tmp_path, scan_factory)
    errors = np.array([0.1, -0.2, 0.0, 0.3, -0.1, 0.05])
    rec = StepRecorder(["biased"])
    pipe = Pipeline(
        estimators={"biased": Biased(table, errors)}, fuser=create_fuser("none", source="biased")
    )
    traj = pipe.run(log, progress=False, on_step=rec)
    rec.write(tmp_path / "steps.csv")
    traj.to_csv(tmp_path / "odometry.csv")
    gt = str(log.path / "gt" / "radar_odometry.csv")
    argv = ["evaluate", "--gt", gt, "--est", str(tmp_path / "odometry.csv")]
    assert main([*argv, "--steps", str(tmp_path / "steps.csv"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["calibration"]["biased"]["tx"]["nees"] == pytest.approx(np.mean((errors / 0.1) ** 2))
    assert out["step"] == 1
    assert main([*argv, "--steps", str(tmp_path / "steps.csv")]) == 0
    assert "NEES" in capsys.readouterr().out


def test_theta_blind_estimators_are_scored_against_the_twist(tmp_path, scan_factory):
    # An estimator that cannot see θ reports v·dt = log(T)'s translation: exact here, so
    # its NEES is 0 against the twist, where the chord would call it wrong by θ ρ_x / 2.
    from fusionodom.geometry import log as se2_log

    log, table, ts = _log(tmp_path, scan_factory)
    twist_table = {k: np.array([*se2_log(v)[:2], 0.0]) for k, v in table.items()}
    rec = StepRecorder(["oracle"])
    pipe = Pipeline(
        estimators={"oracle": Oracle(twist_table, hide_theta=True)},
        fuser=create_fuser("none", source="oracle"),
    )
    pipe.run(log, progress=False, on_step=rec)
    cal = rec.calibration(ground_truth_trajectory(log))["oracle"]
    assert cal["ty"]["nees"] == pytest.approx(0.0, abs=1e-20)
    assert cal["theta"]["frames"] == 0
