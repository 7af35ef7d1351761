"""The kalman fuser against a bare filterpy KalmanFilter, gating, and its Jacobians."""

import gtsam
import numpy as np
import pytest
from filterpy.kalman import KalmanFilter
from hypothesis import given, settings
from hypothesis import strategies as st

from fusionodom.core import Estimate, invalid_estimate
from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.errors import ConfigError, EstimatorError
from fusionodom.fusers import KalmanFuser
from fusionodom.fusers.kalman import KalmanConfig
from fusionodom.geometry import exp, exp_jacobian, log, log_jacobian


def est(mean, cov, name):
    return Estimate(mean=mean, cov=cov, name=name)


def test_linear_case_equals_bare_filterpy():
    # θ = 0 in every estimate makes log(p) = p, so z = p / dt is linear; the first-order
    # R = J Σ Jᵀ / dt² with J = ∂log/∂p at θ = 0 = [[1, 0, t_y/2], [0, 1, −t_x/2], [0, 0, 1]].
    rng = np.random.default_rng(0)
    sigma = (0.8, 0.3, 0.2)
    fuser = KalmanFuser(accel_noise=sigma, gate_probability=None)
    kf = KalmanFilter(dim_x=3, dim_z=3)
    kf.x = np.zeros((3, 1))
    kf.P = np.eye(3) * UNOBSERVED_VARIANCE
    kf.F = np.eye(3)
    for k in range(25):
        dt = 0.25 + 0.01 * (k % 3)
        kf.predict(Q=np.diag(np.square(sigma)) * dt)
        estimates = {}
        for name in ("a_scan", "b_other"):
            tx, ty = 2.5 + rng.normal(0, 0.1), rng.normal(0, 0.05)
            c = np.array([[0.01, 0.002, 0.0], [0.002, 0.02, 0.0], [0.0, 0.0, 1e-4]])
            c *= rng.uniform(0.5, 2.0)
            estimates[name] = est([tx, ty, 0.0], c, name)
        # filterpy sequentially in the fuser's order (most consistent first).
        order = sorted(estimates, key=lambda n: nis(kf, estimates[n], dt))
        for name in order:
            e = estimates[name]
            J = np.array([[1, 0, e.mean[1] / 2], [0, 1, -e.mean[0] / 2], [0, 0, 1.0]])
            kf.update(e.mean.reshape(3, 1) / dt, R=J @ e.cov @ J.T / dt**2, H=np.eye(3))
        out = fuser.update(estimates, dt)
        np.testing.assert_allclose(fuser.state, kf.x[:, 0], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(fuser.state_cov, kf.P, rtol=1e-10, atol=1e-14)
        # Output: the SE(2) exp of the twist × dt (GTSAM as the reference).
        ref = gtsam.Pose2.Expmap(kf.x[:, 0] * dt)
        np.testing.assert_allclose(out.mean, [ref.x(), ref.y(), ref.theta()], atol=1e-12)
        assert out.info["rejected"] == 0.0


def nis(kf, e, dt):
    J = np.array([[1, 0, e.mean[1] / 2], [0, 1, -e.mean[0] / 2], [0, 0, 1.0]])
    y = e.mean / dt - kf.x[:, 0]
    S = kf.P + J @ e.cov @ J.T / dt**2
    return float(y @ np.linalg.solve(S, y))


def test_dt_scaling_option_is_plain_division():
    fuser = KalmanFuser(measurement_jacobian="dt-scaling", accel_noise=(1.0, 0.5, 0.5))
    kf = KalmanFilter(dim_x=3, dim_z=3)
    kf.x, kf.P, kf.F = np.zeros((3, 1)), np.eye(3) * UNOBSERVED_VARIANCE, np.eye(3)
    c = np.diag([0.01, 0.02, 1e-4])
    for _ in range(5):
        kf.predict(Q=np.diag([1.0, 0.25, 0.25]) * 0.25)
        kf.update(np.array([[2.0], [0.1], [0.0]]) / 0.25, R=c / 0.25**2, H=np.eye(3))
        fuser.update({"s": est([2.0, 0.1, 0.0], c, "s")}, 0.25)
    np.testing.assert_allclose(fuser.state_cov, kf.P, rtol=1e-10)
    np.testing.assert_allclose(fuser.state, kf.x[:, 0], rtol=1e-10)


def drive(n, outlier_at=(), dt=0.25, gate=0.99, seed=1):
    """10 m/s and a gentle turn; the scan matcher jumps 3 m forward at ``outlier_at``."""
    rng = np.random.default_rng(seed)
    fuser = KalmanFuser(gate_probability=gate)
    truth = np.array([10.0 * dt, 0.0, 0.05 * dt])
    outs = []
    for k in range(n):
        s = truth + rng.normal(0, [0.05, 0.05, 0.002])
        if k in outlier_at:
            s[0] += 3.0
        d = truth + rng.normal(0, [0.05, 0.05, 0.0])
        estimates = {
            "correlative": est(s, np.diag([0.05, 0.05, 0.002]) ** 2, "correlative"),
            "doppler": est(d, np.diag([0.05**2, 0.05**2, UNOBSERVED_VARIANCE]), "doppler"),
        }
        outs.append(fuser.update(estimates, dt))
    return truth, outs


def test_known_outlier_is_gated_out_and_reported():
    truth, outs = drive(30, outlier_at=(20,))
    o = outs[20]
    assert o.info["gated_correlative"] == 1.0 and o.info["gated_doppler"] == 0.0
    assert o.info["accepted"] == "doppler" and o.info["rejected"] == 1.0
    assert outs[-1].info["rejected_total"] == 1.0
    assert abs(o.mean[0] - truth[0]) < 0.1
    # The same data without gating: the 3 m jump drags the fused t_x by a metre or more.
    _, ungated = drive(30, outlier_at=(20,), gate=None)
    assert abs(ungated[20].mean[0] - truth[0]) > 0.5
    # Everywhere else both gated and ungated runs track the truth.
    for k in (5, 15, 29):
        assert abs(outs[k].mean[0] - truth[0]) < 0.1


def twist_est(v_dt, sigma, name="doppler"):
    """A Doppler-like estimate: translation is a twist ``v·dt``, θ unobserved."""
    cov = np.diag([sigma**2, sigma**2, UNOBSERVED_VARIANCE])
    return Estimate(mean=[v_dt[0], v_dt[1], 0.0], cov=cov, name=name,
                    info={"translation": "twist"})


@pytest.mark.parametrize("sigma_x", [0.035, 0.5, 2.0])
def test_tight_velocity_wins_over_a_broad_wrong_scan_match_from_the_first_frame(sigma_x):
    # The tunnel case: a scan matcher stuck near zero motion (t_x 0.03 m, its σ_x from
    # the tunnel's 0.035 m to 2 m) against a tight, right Doppler velocity (2.5 m per
    # frame, σ 0.01 m). The fused t_x must follow Doppler within 3 σ_D in every frame,
    # the first included, and the state must equal a bare filterpy filter that applies
    # Doppler and then only the matcher's θ row (the marginal of the rows Doppler does
    # not observe), when the matcher was set aside (0.035, 0.5 m: the pair's
    # disagreement fails the test in every frame). At 2 m the pair mostly agrees within
    # the covariances and the matcher is used, with a weight of 0.01² / 2² on t_x.
    dt, truth = 0.25, np.array([2.5, 0.0, 0.01])
    rng = np.random.default_rng(3)
    fuser = KalmanFuser()
    kf = KalmanFilter(dim_x=3, dim_z=3)
    kf.x, kf.P, kf.F = np.zeros((3, 1)), np.eye(3) * UNOBSERVED_VARIANCE, np.eye(3)
    c_s = np.diag([sigma_x**2, 0.02**2, 0.002**2])
    for k in range(40):
        s = np.array([0.03, rng.normal(0, 0.02), truth[2] + rng.normal(0, 0.002)])
        d = truth[:2] + rng.normal(0, 0.01, 2)
        out = fuser.update({"correlative": est(s, c_s, "correlative"),
                            "doppler": twist_est(d, 0.01)}, dt)
        assert abs(out.mean[0] - truth[0]) < 0.03, k
        kf.predict(Q=np.diag(np.square(KalmanConfig().accel_noise)) * dt)
        kf.update(d.reshape(2, 1) / dt, R=np.eye(2) * 0.01**2 / dt**2, H=np.eye(3)[:2])
        if sigma_x < 1.0:
            assert out.info["conflict_correlative"] == 1.0
            assert out.info["gated_correlative"] == 1.0 and out.info["accepted"] == "doppler"
            # θ of a chord: log keeps θ, and the last row of J_log is (0, 0, 1).
            kf.update(np.array([[s[2] / dt]]), R=c_s[2:, 2:] / dt**2, H=np.eye(3)[2:])
            np.testing.assert_allclose(fuser.state, kf.x[:, 0], rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(fuser.state_cov, kf.P, rtol=1e-9, atol=1e-12)
    # Set aside in every frame, or (2 m) used in most: 99 % gates, 40 frames.
    if sigma_x < 1.0:
        assert out.info["rejected_total"] == 40.0
    else:
        assert out.info["rejected_total"] <= 4


def test_the_prediction_decides_a_conflict_it_can_tell():
    # Both estimators right for 20 frames, then Doppler alone jumps by 1 m with a
    # tighter σ than the matcher's: the covariances would pick Doppler, but the
    # prediction passes the matcher and rejects Doppler, so Doppler loses.
    dt, truth = 0.25, np.array([2.5, 0.0, 0.0])
    rng = np.random.default_rng(4)
    fuser = KalmanFuser()
    c_s = np.diag([0.05**2, 0.05**2, 0.002**2])
    for k in range(21):
        s = truth + rng.normal(0, [0.05, 0.05, 0.002])
        d = truth[:2] + rng.normal(0, 0.01, 2) + (1.0 if k == 20 else 0.0) * np.array([1, 0])
        out = fuser.update({"correlative": est(s, c_s, "correlative"),
                            "doppler": twist_est(d, 0.01)}, dt)
        if k < 20:
            assert out.info["conflict_doppler"] == out.info["conflict_correlative"] == 0.0
    assert out.info["conflict_doppler"] == 1.0 and out.info["accepted"] == "correlative"
    assert abs(out.mean[0] - truth[0]) < 0.1


def test_doppler_only_leaves_theta_unobserved():
    fuser = KalmanFuser()
    doppler = est([2.5, 0.05, 0.0], np.diag([1e-3, 1e-3, UNOBSERVED_VARIANCE]), "doppler")
    for _ in range(10):
        out = fuser.update({"doppler": doppler}, 0.25)
    assert fuser.state[2] == 0.0 and fuser.state_cov[2, 2] >= UNOBSERVED_VARIANCE
    assert out.cov[2, 2] == UNOBSERVED_VARIANCE and out.cov[0, 2] == 0.0
    assert out.mean[0] == pytest.approx(2.5, abs=1e-3)
    assert out.cov[0, 0] < 1e-3


def test_reinitialises_after_persistent_rejections():
    # A real jump in speed that every estimator agrees on: gated out at first, then
    # after max_rejected_steps steps the filter accepts it as the new truth.
    fuser = KalmanFuser(max_rejected_steps=3)
    c = np.diag([1e-4, 1e-4, 1e-6])
    for _ in range(10):
        fuser.update({"s": est([2.5, 0.0, 0.0], c, "s"), "t": est([2.5, 0.0, 0.0], c, "t")}, 0.25)
    infos = [fuser.update({"s": est([6.0, 0.0, 0.0], c, "s"), "t": est([6.0, 0, 0], c, "t")}, 0.25)
             .info for _ in range(4)]
    assert [i["rejected"] for i in infos[:2]] == [2.0, 2.0]
    assert infos[2]["reinitialised"] == 1.0
    assert fuser.state[0] == pytest.approx(24.0, rel=1e-3)


def test_reinitialises_when_the_only_theta_sensor_stays_rejected():
    # Doppler (θ blind) keeps agreeing with the state while the scan matcher, the only
    # estimate observing θ, reports a real change of yaw rate (0 → 2 rad/s) that the
    # gate rejects: after max_rejected_steps steps the filter re-initialises on it
    # instead of running on a predicted yaw rate for ever.
    fuser = KalmanFuser(max_rejected_steps=3, accel_noise=(1.0, 0.5, 0.5))
    c = np.diag([1e-4, 1e-4, 1e-6])
    d = est([2.5, 0.0, 0.0], np.diag([1e-4, 1e-4, UNOBSERVED_VARIANCE]), "doppler")
    for _ in range(10):
        fuser.update({"correlative": est([2.5, 0.0, 0.0], c, "correlative"), "doppler": d}, 0.25)
    turned = est(list(exp(np.array([2.5 / 0.25, 0.0, 2.0]) * 0.25)), c, "correlative")
    infos = [fuser.update({"correlative": turned, "doppler": d}, 0.25).info for _ in range(4)]
    assert [i["gated_correlative"] for i in infos[:2]] == [1.0, 1.0]
    assert [i["gated_doppler"] for i in infos[:2]] == [0.0, 0.0]
    assert infos[2]["reinitialised"] == 1.0
    assert fuser.state[2] == pytest.approx(2.0, rel=0.05)


def test_nothing_valid_coasts_and_returns_invalid():
    fuser = KalmanFuser(accel_noise=(1.0, 0.5, 0.5))
    c = np.diag([1e-3, 1e-3, 1e-5])
    fuser.update({"s": est([2.5, 0.0, 0.01], c, "s")}, 0.25)
    p = fuser.state_cov
    out = fuser.update({"s": invalid_estimate("s", "no data")}, 0.25)
    assert not out.valid
    np.testing.assert_allclose(fuser.state_cov - p, np.diag([1.0, 0.25, 0.25]) * 0.25)


def test_estimators_option_restricts_inputs():
    fuser = KalmanFuser(estimators=("s",))
    c = np.diag([1e-3, 1e-3, 1e-5])
    out = fuser.update({"s": est([2.5, 0, 0], c, "s"), "x": est([9.0, 0, 0], c, "x")}, 0.25)
    assert out.mean[0] == pytest.approx(2.5, abs=1e-6) and out.info["accepted"] == "s"


def test_bad_dt_and_options():
    with pytest.raises(EstimatorError, match="dt"):
        KalmanFuser().update({}, 0.0)
    with pytest.raises(ConfigError, match="gate_probability"):
        KalmanFuser(gate_probability=1.5)
    with pytest.raises(ConfigError, match="accel_noise"):
        KalmanFuser(accel_noise=(1.0, 0.0, 1.0))
    with pytest.raises(ConfigError, match="measurement_jacobian"):
        KalmanFuser(measurement_jacobian="exact")


pose = st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-3.0, 3.0)).map(np.array)


def numeric_jacobian(f, x, h=1e-6):
    J = np.zeros((3, 3))
    for i in range(3):
        d = np.zeros(3)
        d[i] = h
        J[:, i] = (f(x + d) - f(x - d)) / (2 * h)
    return J


@settings(max_examples=100, deadline=None)
@given(pose)
def test_log_and_exp_jacobians_match_finite_differences(p):
    np.testing.assert_allclose(log_jacobian(p), numeric_jacobian(log, p), atol=1e-6)
    np.testing.assert_allclose(exp_jacobian(p), numeric_jacobian(exp, p), atol=1e-6)


@pytest.mark.parametrize("theta", [0.0, 1e-7, 0.0099, 0.0101, 0.3])
def test_jacobians_are_inverse_around_the_series_switch(theta):
    # exp ∘ log = id, so J_exp(log p) · J_log(p) = I.
    p = np.array([2.0, -0.7, theta])
    np.testing.assert_allclose(exp_jacobian(log(p)) @ log_jacobian(p), np.eye(3), atol=1e-12)
