"""The velocity fit's moving-object guard, against known motion."""

from __future__ import annotations

import numpy as np
import pytest

from fusionodom.errors import ConfigError
from fusionodom.estimators.doppler import FitSettings, fit_body_velocity
from fusionodom.estimators.doppler.fit import moving_object_guard

V = np.array([4.47, 0.3])  # body velocity (m/s), x forward, y right


def _measurements(edge_mix: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Radial velocities of a static scene on 360 rows, with a car following behind.

    The car (rows 172–188, bearing 172–188°) moves with the ego vehicle, so its radial
    velocity is 0; the three rows either side of it mix its return with the static
    scene's, ``u = (1 − edge_mix) u_static``: inside the 1 m/s inlier threshold for a
    small mix, but biased towards zero.
    """
    rng = np.random.default_rng(3)
    az = np.radians(np.arange(360.0))
    u = V[0] * np.cos(az) + V[1] * np.sin(az) + rng.normal(0.0, 0.02, az.size)
    car = np.arange(172, 189)
    u[car] = rng.normal(0.0, 0.02, car.size)
    for k in (*range(169, 172), *range(189, 192)):
        u[k] *= 1.0 - edge_mix
    return az, u, np.zeros_like(az)


def test_guard_marks_runs_and_their_neighbours_only():
    az = np.radians(np.arange(0.0, 360.0, 1.0))
    out = np.zeros(360, bool)
    out[100:105] = True  # a run of 5
    out[200] = True  # a lone outlier: a bad peak, not an object
    out[358:] = True
    out[:2] = True  # a run of 4 through 0°
    got = np.flatnonzero(moving_object_guard(az, out, np.radians(2.0), 3))
    want = [0, 1, 2, 3, 98, 99, 100, 101, 102, 103, 104, 105, 106, 356, 357, 358, 359]
    np.testing.assert_array_equal(got, want)
    # Measurement order does not matter.
    perm = np.random.default_rng(0).permutation(360)
    got_perm = moving_object_guard(az[perm], out[perm], np.radians(2.0), 3)
    np.testing.assert_array_equal(np.flatnonzero(got_perm[np.argsort(perm)]), want)


def test_guard_removes_the_edge_bias_of_a_following_car():
    az, u, t = _measurements(edge_mix=0.15)
    plain = fit_body_velocity(az, u, t, FitSettings(moving_guard_deg=0.0))
    guarded = fit_body_velocity(az, u, t, FitSettings(moving_guard_deg=4.0))
    # Without the guard the six mixed edge rows (|u| 15 % low at the rear) pull v_x low
    # (by about 15 mm/s here); with it the fit is unbiased to its noise (≈ 1.6 mm/s).
    assert plain.v[0] - V[0] < -0.010
    assert abs(guarded.v[0] - V[0]) < 0.003
    # The guard sets aside the rows within 4° of the car: 168–171 and 189–192.
    assert guarded.inliers == plain.inliers - 8


def test_guard_changes_nothing_without_a_moving_object():
    az, u, t = _measurements(edge_mix=0.0)
    u[172:189] = V[0] * np.cos(az[172:189]) + V[1] * np.sin(az[172:189])
    u[50] = 3.0  # one bad peak: no run
    plain = fit_body_velocity(az, u, t, FitSettings(moving_guard_deg=0.0))
    guarded = fit_body_velocity(az, u, t, FitSettings(moving_guard_deg=4.0))
    np.testing.assert_array_equal(guarded.v, plain.v)
    assert guarded.inliers == plain.inliers


@pytest.mark.parametrize("kw", [{"moving_guard_deg": -1.0}, {"moving_min_run": 0}])
def test_guard_settings_are_checked(kw):
    with pytest.raises(ConfigError):
        FitSettings(**kw)
