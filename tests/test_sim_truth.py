"""Ego motion and ground truth of the simulator, against closed forms and the log reader."""

from __future__ import annotations

import numpy as np
import pytest

from fusionodom.geometry import between, integrate, wrap_angle
from fusionodom.io import RadarLog
from fusionodom.sim import (
    SensorConfig,
    build_route,
    plan_speed,
    simulate,
    write_scene_log,
)
from fusionodom.sim.motion import RoadPath, SpeedProfile, VehicleMotion

TINY = SensorConfig(num_azimuths=64, num_bins=256, bin_size_m=0.4)


# ------------------------------------------------------------------ paths and speeds
def test_constant_curvature_path_is_a_circle():
    r = 25.0
    path = RoadPath.from_curvature([0.0], [1.0 / r], s0=-10.0, s1=200.0, ds=0.3)
    s = np.linspace(-10.0, 200.0, 97)
    p = path.pose(s)
    th = s / r  # right turn: heading grows clockwise, the centre is at (0, r)
    np.testing.assert_allclose(p[:, 0], r * np.sin(th), atol=1e-9)
    np.testing.assert_allclose(p[:, 1], r * (1.0 - np.cos(th)), atol=1e-9)
    np.testing.assert_allclose(p[:, 2], th, atol=1e-12)


def test_clothoid_path_matches_fine_numerical_integration():
    ks, kk = [0.0, 20.0, 40.0, 60.0], [0.0, 0.05, 0.05, -0.02]
    path = RoadPath.from_curvature(ks, kk, s0=0.0, s1=80.0, ds=0.25, start_pose=(3.0, -2.0, 0.4))
    # Reference: RK4 on ψ' = κ(s), x' = cos ψ, y' = sin ψ with the same per-arc curvature.
    h = 0.25 / 64
    x, y, psi = 3.0, -2.0, 0.4
    out = {}
    for i in range(int(80.0 / h)):
        s = i * h
        k = path.curvature_at(np.array([s + 0.5 * h]))[0]

        def f(ps):
            return np.cos(ps), np.sin(ps)

        k1 = f(psi)
        k2 = f(psi + 0.5 * h * k)
        k4 = f(psi + h * k)
        x += h / 6 * (k1[0] + 4 * k2[0] + k4[0])
        y += h / 6 * (k1[1] + 4 * k2[1] + k4[1])
        psi += h * k
        if (i + 1) % 640 == 0:
            out[(i + 1) * h] = (x, y, psi)
    for s, ref in out.items():
        np.testing.assert_allclose(path.pose(np.array([s]))[0], ref, atol=1e-6)
    # The heading follows the integral of the piecewise-linear profile.
    assert path.pose(np.array([40.0]))[0, 2] - 0.4 == pytest.approx(
        0.5 * 20 * 0.05 + 20 * 0.05, abs=1e-9
    )


def test_speed_profile_constant_acceleration_closed_form():
    prof = SpeedProfile.from_speed_knots([0.0, 4.0, 10.0], [2.0, 10.0, 4.0], s_at_zero=5.0)
    t = np.array([0.0, 1.0, 4.0, 7.0, 10.0, 12.0])
    # 0–4 s: a = 2; 4–10 s: a = −1; then constant 4 m/s.
    s_ref = np.array([5.0, 5 + 2 + 1, 5 + 8 + 16, 29 + 30 - 4.5, 29 + 60 - 18, 71 + 8])
    np.testing.assert_allclose(prof.s_at(t), s_ref, atol=1e-12)
    np.testing.assert_allclose(prof.v_at(t), [2, 4, 10, 7, 4, 4], atol=1e-12)


def test_speed_planner_respects_limits_accelerations_and_stops():
    s = np.arange(0.0, 400.0, 1.0)
    vmax = np.where((s > 150) & (s < 200), 4.0, 14.0)
    prof = plan_speed(
        s, vmax, accel=1.5, decel=2.5, v_start=0.0, stops=((300.0, 2.0),), t_start_dwell=1.0
    )
    t = np.linspace(0.0, prof.end_time, 20001)
    v = prof.v_at(t)
    ss = prof.s_at(t)
    assert np.all(np.diff(ss) >= -1e-9)  # never backwards
    assert np.all(v <= np.interp(ss, s, vmax) + 1e-6)
    a = prof.a_at(t)
    assert a.max() <= 1.5 + 1e-9 and a.min() >= -2.5 - 1e-9
    assert np.all(v[t < 1.0] == 0.0)  # standing before moving off
    stopped = (np.abs(ss - 300.0) < 1e-6) & (v == 0.0)
    assert t[stopped].max() - t[stopped].min() == pytest.approx(2.0, abs=0.01)


def test_body_velocity_is_the_derivative_of_the_pose():
    path = RoadPath.from_curvature([0.0, 30.0, 50.0], [0.0, 0.04, -0.03], s0=-50.0, s1=400.0)
    prof = SpeedProfile.from_speed_knots([0.0, 5.0, 15.0], [3.0, 12.0, 6.0])
    for offset, backwards in ((0.0, False), (3.5, False), (3.5, True)):
        p = (
            prof
            if not backwards
            else SpeedProfile(t=prof.t, s=300.0 - prof.s, v=-prof.v, a=-prof.a)
        )
        traj = VehicleMotion(path=path, profile=p, offset_m=offset, backwards=backwards)
        t = np.linspace(0.5, 14.5, 9)
        h = 1e-5
        d = (traj.pose(t + h) - traj.pose(t - h)) / (2 * h)
        d[:, 2] = wrap_angle(traj.pose(t + h)[:, 2] - traj.pose(t - h)[:, 2]) / (2 * h)
        np.testing.assert_allclose(traj.world_velocity(t), d[:, :2], atol=1e-5)
        psi = traj.pose(t)[:, 2]
        body_x = np.cos(psi) * d[:, 0] + np.sin(psi) * d[:, 1]
        body_y = -np.sin(psi) * d[:, 0] + np.cos(psi) * d[:, 1]
        bv = traj.body_velocity(t)
        np.testing.assert_allclose(bv[:, 0], body_x, atol=1e-5)
        np.testing.assert_allclose(bv[:, 1], body_y, atol=1e-5)
        np.testing.assert_allclose(bv[:, 2], d[:, 2], atol=1e-5)


# ------------------------------------------------------------------ ground truth
@pytest.fixture(scope="module")
def campus():
    return build_route("campus", duration_s=30.0, seed=3)


def test_truth_poses_are_the_trajectory_at_each_rows_own_time(campus):
    items = list(simulate(campus, sensor=TINY, seed=3, duration_s=20.0))
    assert len(items) == 80
    t0 = items[0].scan.timestamp
    for k, it in enumerate(items):
        scan, tr = it.scan, it.truth
        assert scan.timestamp == tr.timestamp_us == t0 + k * 250_000  # 4 Hz, first row
        t_rows = (scan.timestamps - t0) * 1e-6
        np.testing.assert_allclose(tr.row_poses, campus.ego.pose(t_rows), atol=1e-9)
        np.testing.assert_allclose(
            tr.pose, campus.ego.pose((scan.timestamp - t0) * 1e-6), atol=1e-9
        )
        # Velocity: the instantaneous body velocity at the middle of the sweep.
        mid = 0.5 * (scan.timestamps[0] + scan.timestamps[-1])
        assert tr.velocity_time_us == pytest.approx(mid)
        np.testing.assert_allclose(
            tr.velocity, campus.ego.body_velocity((mid - t0) * 1e-6), atol=1e-12
        )
        if k:
            np.testing.assert_allclose(
                tr.relative, between(items[k - 1].truth.pose, tr.pose), atol=1e-12
            )
    # The drive has turns (so yaw and lateral motion are exercised).
    yaw = np.array([it.truth.pose[2] for it in items])
    assert np.ptp(np.unwrap(yaw)) > 1.0


def test_row_timing_is_1600_azimuths_per_second_for_the_default_sensor():
    cfg = SensorConfig()
    offs = cfg.row_offsets_us()
    assert offs.size == 400 and np.all(np.diff(offs) == 625)
    enc = cfg.encoder_counts()
    assert enc[0] == 7 and np.all(np.diff(enc.astype(int)) == 14)  # as in Boreas data


def test_logged_ground_truth_matches_the_trajectory_and_integrates_back(tmp_path, campus):
    summary = write_scene_log(tmp_path / "log", campus, sensor=TINY, seed=3)
    log = RadarLog(tmp_path / "log")
    assert len(log) == summary.scans == 120 and log.gt_count == 119
    t0 = int(log.timestamps[0])
    poses = campus.ego.pose((log.timestamps - t0) * 1e-6)
    for i in range(1, len(log)):
        np.testing.assert_allclose(log.gt_relative(i), between(poses[i - 1], poses[i]), atol=1e-6)
    rel = np.array([log.gt_relative(i) for i in range(1, len(log))])
    world = integrate(rel, start=poses[0])
    np.testing.assert_allclose(world[:, :2], poses[:, :2], atol=1e-6)
    np.testing.assert_allclose(wrap_angle(world[:, 2] - poses[:, 2]), 0.0, atol=1e-9)
    assert summary.distance_m == pytest.approx(np.sum(np.hypot(*np.diff(poses[:, :2], axis=0).T)))
    # Velocity per scan, at mid-sweep.
    for i in (0, 37, len(log) - 1):
        scan = log[i]
        mid = 0.5 * (scan.timestamps[0] + scan.timestamps[-1])
        np.testing.assert_allclose(
            log.gt_velocity(i), campus.ego.body_velocity((mid - t0) * 1e-6), atol=1e-9
        )
        # The scan's rows carry their own timestamps, motion-distorted like a real sweep.
        assert scan.timestamps[-1] - scan.timestamps[0] == round(63 * 1e6 / (4 * 64))
