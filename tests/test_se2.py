import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fusionodom.errors import ConfigError
from fusionodom.geometry import (
    between,
    compose,
    from_matrix,
    integrate,
    inverse,
    relative_poses,
    to_matrix,
    transform_points,
    wrap_angle,
)

pose = st.tuples(st.floats(-50, 50), st.floats(-50, 50), st.floats(-np.pi, np.pi - 1e-9)).map(
    np.array
)


def test_compose_closed_form():
    # Drive 1 m forward, turn 90° clockwise (yaw +π/2), drive 1 m forward: end at (1, 1).
    a = np.array([1.0, 0.0, np.pi / 2])
    b = np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(compose(a, b), [1.0, 1.0, np.pi / 2], atol=1e-12)


def test_clockwise_yaw_turns_towards_right():
    # x forward, y right: a clockwise (positive) yaw points the forward axis to +y.
    p = transform_points(np.array([0.0, 0.0, np.pi / 2]), np.array([2.0, 0.0]))
    np.testing.assert_allclose(p, [0.0, 2.0], atol=1e-12)


def test_inverse_closed_form():
    a = np.array([2.0, 0.0, np.pi / 2])
    # Inverse of "2 m forward then turn right": origin seen from the end pose.
    np.testing.assert_allclose(inverse(a), [0.0, 2.0, -np.pi / 2], atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(pose, pose)
def test_matrices_agree(a, b):
    np.testing.assert_allclose(to_matrix(compose(a, b)), to_matrix(a) @ to_matrix(b), atol=1e-9)
    np.testing.assert_allclose(to_matrix(inverse(a)), np.linalg.inv(to_matrix(a)), atol=1e-9)
    d = between(a, b)
    np.testing.assert_allclose(to_matrix(compose(a, d)), to_matrix(b), atol=1e-9)


def test_vectorised_and_broadcast():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(10, 3))
    b = rng.normal(size=(10, 3))
    c = compose(a, b)
    for i in range(10):
        np.testing.assert_allclose(c[i], compose(a[i], b[i]))
    np.testing.assert_allclose(compose(a[0], b)[3], compose(a[0], b[3]))


def test_integrate_circle_closes():
    # 8 equal steps along a circle of radius R: a regular octagon back to the start.
    n, R = 8, 10.0
    ang = 2 * np.pi / n
    chord = 2 * R * np.sin(ang / 2)
    step = np.array([chord * np.cos(ang / 2), chord * np.sin(ang / 2), ang])
    poses = integrate(np.tile(step, (n, 1)))
    assert poses.shape == (n + 1, 3)
    np.testing.assert_allclose(poses[-1], [0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(np.hypot(poses[:, 0], poses[:, 1] - R), R, atol=1e-9)
    np.testing.assert_allclose(relative_poses(poses), np.tile(step, (n, 1)), atol=1e-9)


def test_from_matrix_round_trip_and_wrap():
    p = np.array([[1.0, -2.0, 3.0], [0.5, 0.25, -3.1]])
    np.testing.assert_allclose(from_matrix(to_matrix(p)), p, atol=1e-12)
    assert wrap_angle(np.pi) == pytest.approx(-np.pi)
    assert wrap_angle(3 * np.pi / 2) == pytest.approx(-np.pi / 2)


def test_bad_shape_raises():
    with pytest.raises(ConfigError):
        compose(np.zeros(2), np.zeros(3))
    with pytest.raises(ConfigError):
        from_matrix(np.zeros((2, 2)))
