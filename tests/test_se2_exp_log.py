"""SE(2) exp/log against closed forms (circular arcs) and GTSAM's Pose2.Expmap."""

import gtsam
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fusionodom.errors import ConfigError
from fusionodom.geometry import compose, exp, log

twist = st.tuples(
    st.floats(-20, 20), st.floats(-20, 20), st.floats(-np.pi + 1e-6, np.pi - 1e-6)
).map(np.array)


def test_exp_straight_line_is_the_translation():
    np.testing.assert_allclose(exp([2.5, -0.3, 0.0]), [2.5, -0.3, 0.0], atol=0)


def test_exp_is_a_circular_arc():
    # Forward speed v, yaw rate w for time t: a circle of radius v/w about (0, v/w)
    # (clockwise turn to the right in x-forward/y-right): x = R sin(wt), y = R (1 - cos(wt)).
    v, w, t = 10.0, 0.4, 0.25
    r = v / w
    expected = [r * np.sin(w * t), r * (1.0 - np.cos(w * t)), w * t]
    np.testing.assert_allclose(exp([v * t, 0.0, w * t]), expected, rtol=1e-14, atol=1e-15)


def test_exp_quarter_turn_closed_form():
    # Arc length pi/2 with a pi/2 turn: the unit circle from (0,0) to (1,1).
    np.testing.assert_allclose(exp([np.pi / 2, 0.0, np.pi / 2]), [1.0, 1.0, np.pi / 2], atol=1e-15)


def test_log_closed_form_half_turn_coefficients():
    # V(θ)⁻¹ = [[(θ/2)cot(θ/2), θ/2], [-θ/2, (θ/2)cot(θ/2)]]; at θ = π/2: cot(π/4) = 1.
    t = np.pi / 2
    out = log([1.0, 2.0, t])
    np.testing.assert_allclose(out, [t / 2 * 1 + t / 2 * 2, -t / 2 * 1 + t / 2 * 2, t], atol=1e-14)


@settings(max_examples=200, deadline=None)
@given(twist.filter(lambda w: abs(w[2]) > 1e-3))
def test_exp_matches_gtsam(w):
    # GTSAM switches to a cruder approximation for tiny angles (off by ~1e-9 at θ ~ 1e-8);
    # small angles are checked against the series in test_small_angles_... below.
    np.testing.assert_allclose(exp(w), _pose2(gtsam.Pose2.Expmap(w)), atol=1e-9)


def _pose2(p):
    return np.array([p.x(), p.y(), p.theta()])


@settings(max_examples=200, deadline=None)
@given(twist)
def test_log_inverts_exp(w):
    np.testing.assert_allclose(log(exp(w)), w, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(twist.filter(lambda w: abs(w[2]) > 1e-3))
def test_log_matches_gtsam(w):
    # As for exp: GTSAM's Logmap loses ~1e-7 at θ ~ 1e-9 (log_inverts_exp covers those).
    p = gtsam.Pose2(*exp(w))
    np.testing.assert_allclose(log(exp(w)), gtsam.Pose2.Logmap(p), atol=1e-9)


def test_exp_of_scaled_twist_is_a_one_parameter_group():
    # exp(s w) ∘ exp(u w) = exp((s + u) w): the same arc travelled in two pieces.
    w = np.array([3.0, 0.4, 0.7])
    np.testing.assert_allclose(compose(exp(0.3 * w), exp(0.5 * w)), exp(0.8 * w), atol=1e-14)


@pytest.mark.parametrize("theta", [1e-12, 5e-5, 1e-4, 2e-4, 1e-3])
def test_small_angles_are_continuous_and_accurate(theta):
    # Around the series switch-over the result must match high-precision references
    # (atol 1e-15: wrap_angle rounds θ by ~1e-16 absolute).
    w = np.array([1.7, -0.4, theta])
    sin_c = 1 - theta**2 / 6 + theta**4 / 120
    cos_c = theta / 2 - theta**3 / 24 + theta**5 / 720
    expected = [sin_c * 1.7 + cos_c * 0.4, cos_c * 1.7 - sin_c * 0.4, theta]
    np.testing.assert_allclose(exp(w), expected, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(log(exp(w)), w, rtol=1e-13, atol=1e-15)


def test_vectorised_over_leading_dimensions():
    w = np.random.default_rng(0).normal(size=(4, 5, 3))
    out = exp(w)
    assert out.shape == (4, 5, 3)
    np.testing.assert_allclose(out[2, 3], exp(w[2, 3]))
    np.testing.assert_allclose(log(out), w, atol=1e-12)


def test_bad_shape_raises_config_error():
    with pytest.raises(ConfigError, match="twist"):
        exp(np.zeros(2))
    with pytest.raises(ConfigError, match="pose"):
        log(np.zeros((3, 2)))


def test_series_and_closed_forms_agree_at_the_shared_cut_off():
    # One cut-off for exp, log and their Jacobians: just below it the series, just above
    # it the closed forms; a smooth map must not jump between the two (a missing series
    # term would jump by ~θ⁴/120 · 2.5 = 2e-10; the closed-form Jacobians carry ~eps/θ² =
    # 2e-12 of round-off at the cut-off).
    from fusionodom.geometry import exp_jacobian, log_jacobian
    from fusionodom.geometry.se2 import SERIES_ANGLE

    for sign in (1.0, -1.0):
        lo, hi = sign * SERIES_ANGLE * (1 - 1e-12), sign * SERIES_ANGLE * (1 + 1e-12)
        w_lo, w_hi = np.array([2.5, 0.3, lo]), np.array([2.5, 0.3, hi])
        np.testing.assert_allclose(exp(w_lo), exp(w_hi), rtol=0, atol=5e-12)
        np.testing.assert_allclose(log(w_lo), log(w_hi), rtol=0, atol=5e-12)
        np.testing.assert_allclose(exp_jacobian(w_lo), exp_jacobian(w_hi), rtol=0, atol=5e-12)
        np.testing.assert_allclose(log_jacobian(w_lo), log_jacobian(w_hi), rtol=0, atol=5e-12)
