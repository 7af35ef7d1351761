"""The pose-graph fuser against known answers and batch Levenberg-Marquardt solves."""

import gtsam
import numpy as np
import pytest
from gtsam.symbol_shorthand import X

from fusionodom.core import Estimate, invalid_estimate
from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.errors import ConfigError, EstimatorError
from fusionodom.fusers import PoseGraphFuser
from fusionodom.fusers.pose_graph import smoothness_factor
from fusionodom.geometry import exp, integrate

DT = 0.25
TRUTH = exp([2.5, 0.1, 0.02])  # a constant twist: every relative pose is the same
COV_A = np.diag([0.01**2, 0.01**2, 0.001**2])
COV_B = np.diag([0.02**2, 0.02**2, 0.002**2])


def est(mean, cov, name):
    return Estimate(mean=mean, cov=cov, name=name)


def measurements(n, outlier_at=None, seed=None):
    rng = None if seed is None else np.random.default_rng(seed)
    out = []
    for k in range(n):
        a, b = TRUTH.copy(), TRUTH.copy()
        if rng is not None:
            a += rng.normal(0, np.sqrt(np.diag(COV_A)))
            b += rng.normal(0, np.sqrt(np.diag(COV_B)))
        if k == outlier_at:
            a[0] += 3.0
        out.append({"a": est(a, COV_A, "a"), "b": est(b, COV_B, "b")})
    return out


def batch_lm(steps, kernel, smooth=None):
    """The same graph over all poses, solved in one Levenberg-Marquardt batch."""
    g = gtsam.NonlinearFactorGraph()
    g.add(gtsam.PriorFactorPose2(X(0), gtsam.Pose2(), gtsam.noiseModel.Isotropic.Sigma(3, 1e-6)))
    for k, estimates in enumerate(steps, start=1):
        for e in estimates.values():
            # Isotropic translation covariances: the tangent covariance is the same matrix.
            noise = gtsam.noiseModel.Gaussian.Covariance(e.cov)
            if kernel == "cauchy":
                noise = gtsam.noiseModel.Robust.Create(
                    gtsam.noiseModel.mEstimator.Cauchy.Create(2.3849), noise
                )
            g.add(gtsam.BetweenFactorPose2(X(k - 1), X(k), gtsam.Pose2(*e.mean), noise))
        if smooth is not None and k >= 2:
            g.add(smoothness_factor((X(k - 2), X(k - 1), X(k)), DT, DT, smooth))
    init = gtsam.Values()
    for k, p in enumerate(integrate(np.tile(TRUTH, (len(steps), 1)))):
        init.insert(X(k), gtsam.Pose2(*(p + [0.05, -0.05, 0.01])))
    params = gtsam.LevenbergMarquardtParams()
    params.setRelativeErrorTol(1e-12)
    params.setAbsoluteErrorTol(1e-12)
    res = gtsam.LevenbergMarquardtOptimizer(g, init, params).optimize()
    return np.array([[res.atPose2(X(k)).x(), res.atPose2(X(k)).y(), res.atPose2(X(k)).theta()]
                     for k in range(len(steps) + 1)])


def test_exact_measurements_and_one_outlier_known_answer():
    steps = measurements(20, outlier_at=12)
    fuser = PoseGraphFuser(window=30, smoothness=False, robust_kernel="cauchy")
    outs = [fuser.update(s, DT) for s in steps]
    for k, o in enumerate(outs):
        tol = 1e-2 if k == 12 else 1e-6
        np.testing.assert_allclose(o.mean, TRUTH, atol=tol)
    assert outs[12].info["residual_a"] > 100 and outs[12].info["residual_b"] < 1
    # Without a robust kernel the outlier is averaged in: t_x off by 3·(1/σa²)/(1/σa²+1/σb²).
    plain = PoseGraphFuser(window=30, smoothness=False, robust_kernel="none")
    o12 = [plain.update(s, DT) for s in steps][12]
    assert o12.mean[0] - TRUTH[0] == pytest.approx(3.0 * 4 / 5, rel=1e-3)


def test_matches_batch_levenberg_marquardt_without_marginalisation():
    steps = measurements(20, outlier_at=7, seed=3)
    # iSAM2 relinearises the Cauchy weights once per update, so give it enough of them.
    fuser = PoseGraphFuser(window=30, smoothness=False, robust_kernel="cauchy", iterations=20)
    for s in steps:
        fuser.update(s, DT)
    np.testing.assert_allclose(fuser.poses, batch_lm(steps, "cauchy"), atol=2e-6)


def test_fixed_lag_latest_pose_matches_batch_with_smoothness():
    # With a window of 5 the older poses are marginalised; the latest relative pose must
    # still agree with the batch solution of the full graph (same factors, smoothness on).
    steps = measurements(25, seed=5)
    acc = (1.0, 0.5, 0.5)
    fuser = PoseGraphFuser(window=5, robust_kernel="none", accel_noise=acc, iterations=3)
    outs = [fuser.update(s, DT) for s in steps]
    ref = batch_lm(steps, "none", smooth=acc)
    ref_rel = gtsam.Pose2(*ref[-2]).between(gtsam.Pose2(*ref[-1]))
    np.testing.assert_allclose(outs[-1].mean, [ref_rel.x(), ref_rel.y(), ref_rel.theta()],
                               atol=1e-6)
    assert fuser.poses.shape == (5, 3)
    # And its covariance is the batch marginal of the relative pose (first order).
    np.testing.assert_allclose(np.diag(outs[-1].cov) ** 0.5, relative_sigma(steps, acc, ref),
                               rtol=1e-3)


def relative_sigma(steps, acc, ref):
    g = gtsam.NonlinearFactorGraph()
    g.add(gtsam.PriorFactorPose2(X(0), gtsam.Pose2(), gtsam.noiseModel.Isotropic.Sigma(3, 1e-6)))
    vals = gtsam.Values()
    for k, p in enumerate(ref):
        vals.insert(X(k), gtsam.Pose2(*p))
    for k, estimates in enumerate(steps, start=1):
        for e in estimates.values():
            g.add(gtsam.BetweenFactorPose2(X(k - 1), X(k), gtsam.Pose2(*e.mean),
                                           gtsam.noiseModel.Gaussian.Covariance(e.cov)))
        if k >= 2:
            g.add(smoothness_factor((X(k - 2), X(k - 1), X(k)), DT, DT, acc))
    n = len(steps)
    J = gtsam.Marginals(g, vals).jointMarginalCovariance(gtsam.KeyVector([X(n - 1), X(n)]))
    h1, h2 = np.zeros((3, 3), order="F"), np.zeros((3, 3), order="F")
    rel = vals.atPose2(X(n - 1)).between(vals.atPose2(X(n)), h1, h2)
    H = np.hstack([h1, h2])
    tangent = H @ J.fullMatrix() @ H.T
    c, s = np.cos(rel.theta()), np.sin(rel.theta())
    G = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    return np.diag(G @ tangent @ G.T) ** 0.5


def test_smoothness_factor_jacobians_match_finite_differences():
    acc = (1.0, 0.5, 0.5)
    f = smoothness_factor((X(0), X(1), X(2)), 0.25, 0.3, acc)
    poses = [gtsam.Pose2(0.1, 0.2, 0.3), gtsam.Pose2(2.4, 1.0, 0.35), gtsam.Pose2(4.9, 2.1, 0.5)]
    vals = gtsam.Values()
    for i, p in enumerate(poses):
        vals.insert(X(i), p)
    A, _ = f.linearize(vals).jacobian()
    sigma = np.sqrt(np.square(acc) * (0.25 + 0.3) / 3.0)
    h = 1e-6
    for i in range(3):
        for j in range(3):
            d = np.zeros(3)
            d[j] = h
            vp, vm = gtsam.Values(vals), gtsam.Values(vals)
            vp.update(X(i), poses[i].retract(d))
            vm.update(X(i), poses[i].retract(-d))
            col = (f.unwhitenedError(vp) - f.unwhitenedError(vm)) / (2 * h)
            np.testing.assert_allclose(A[:, 3 * i + j], col / sigma, atol=1e-6)


def test_window_bounds_the_graph():
    """Only the last 6 poses are kept, and marginalising the rest changes no answer."""
    steps = measurements(60, seed=2)
    fuser = PoseGraphFuser(window=6, smoothness=False, robust_kernel="none")
    shapes = []
    for k, s in enumerate(steps):
        fuser.update(s, DT)
        if k in (29, 59):
            shapes.append(fuser.poses.shape)
    assert shapes == [(6, 3), (6, 3)]
    np.testing.assert_allclose(fuser.poses, batch_lm(steps, "none")[-6:], atol=1e-5)


def test_outage_coasts_on_constant_velocity_and_returns_invalid():
    fuser = PoseGraphFuser(window=8)
    steps = measurements(12)
    for s in steps[:8]:
        fuser.update(s, DT)
    bad = {"a": invalid_estimate("a", "tunnel"), "b": invalid_estimate("b", "tunnel")}
    assert not fuser.update(bad, DT).valid
    assert not fuser.update({}, DT).valid
    out = fuser.update(steps[8], DT)
    assert out.valid
    # The coasted poses are on the constant-velocity path.
    p = fuser.poses
    rel = gtsam.Pose2(*p[-3]).between(gtsam.Pose2(*p[-2]))
    np.testing.assert_allclose([rel.x(), rel.y(), rel.theta()], TRUTH, atol=1e-6)


def test_unobserved_theta_stays_unobserved_without_smoothness():
    fuser = PoseGraphFuser(smoothness=False)
    c = np.diag([1e-3, 1e-3, UNOBSERVED_VARIANCE])
    for _ in range(5):
        out = fuser.update({"doppler": est([2.5, 0.0, 0.0], c, "doppler")}, DT)
    assert out.cov[2, 2] == UNOBSERVED_VARIANCE and out.cov[0, 2] == 0.0
    assert out.mean[0] == pytest.approx(2.5, abs=1e-6)
    assert out.cov[0, 0] == pytest.approx(1e-3, rel=1e-3)


def test_bad_options_and_dt():
    with pytest.raises(ConfigError, match="window"):
        PoseGraphFuser(window=2)
    with pytest.raises(ConfigError, match="robust_kernel"):
        PoseGraphFuser(robust_kernel="tukey")
    with pytest.raises(EstimatorError, match="dt"):
        PoseGraphFuser().update({}, -1.0)
