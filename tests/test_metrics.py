"""KITTI metrics against closed forms, a literal port of the devkit loop and evo's RPE."""

import json
import math

import numpy as np
import pytest

from fusionodom.errors import ConfigError
from fusionodom.geometry import compose, integrate, relative_poses
from fusionodom.metrics import (
    METRICS_JSON_KEYS,
    MetricsConfig,
    end_point_drift,
    evaluate_relative,
    evaluate_trajectory,
    frame_errors,
    segment_errors,
)

LENGTHS = [100.0 * k for k in range(1, 9)]


def straight(n: int, spacing: float) -> np.ndarray:
    """(n, 3) relative poses driving straight ahead ``spacing`` metres per frame."""
    return np.tile([spacing, 0.0, 0.0], (n, 1))


# --------------------------------------------------------------------------- closed forms


def devkit_counts(n_poses: int, spacing: float, step: int = 1):
    """For a straight line with uniform spacing: per length, (frames per segment, segments).

    A segment of length L from frame f ends at the first frame strictly beyond f·Δ + L,
    i.e. after m = floor(L/Δ) + 1 frames; it exists when f + m ≤ n_poses − 1.
    """
    out = []
    for L in LENGTHS:
        m = math.floor(L / spacing) + 1
        starts = [f for f in range(0, n_poses, step) if f + m <= n_poses - 1]
        out.append((L, m, len(starts)))
    return out


def test_pure_scale_error_is_exactly_two_percent_with_path_normalisation():
    gt = straight(1500, 0.73)
    est = gt * [1.02, 1.0, 1.0]
    m = evaluate_relative(gt, est, MetricsConfig(normalisation="path"))
    assert m.translation_error_pct == pytest.approx(2.0, abs=1e-10)
    assert m.rotation_error_deg_per_km == 0.0
    assert m.segments == sum(c for _, _, c in devkit_counts(1501, 0.73))


def test_pure_scale_error_with_devkit_normalisation_closed_form():
    # Devkit: error / nominal L, but the segment spans m·Δ > L: 2 % · m·Δ / L on average.
    spacing, n = 0.73, 1500  # L / Δ is far from integers for every L
    gt = straight(n, spacing)
    m = evaluate_relative(gt, gt * [1.02, 1.0, 1.0])
    counts = devkit_counts(n + 1, spacing)
    expected = sum(c * 2.0 * mm * spacing / L for L, mm, c in counts) / sum(c for *_, c in counts)
    assert m.translation_error_pct == pytest.approx(expected, rel=1e-10)  # cumsum rounding
    assert 2.0 < m.translation_error_pct < 2.0 * (1 + spacing / 100)
    assert m.segments == sum(c for *_, c in counts)


@pytest.mark.parametrize("step", [1, 4, 10])
def test_constant_yaw_rate_bias_closed_form(step):
    # Straight GT at v = 10 m/s, 4 Hz; the estimate turns ω_b = 1 mrad/s too much, so a
    # segment of m frames has a heading error m·ω_b·dt; its devkit score is m·ω_b·dt / L.
    v, dt, wb, n = 10.0, 0.25, 1e-3, 1300
    spacing = v * dt
    gt = straight(n, spacing)
    est = gt + [0.0, 0.0, wb * dt]
    cfg = MetricsConfig(step=step)
    counts = devkit_counts(n + 1, spacing, step)
    seg_sum = sum(c * mm * wb * dt / L for L, mm, c in counts)
    expected = math.degrees(seg_sum / sum(c for *_, c in counts)) * 1000.0
    m = evaluate_relative(gt, est, cfg)
    assert m.rotation_error_deg_per_km == pytest.approx(expected, rel=1e-9)
    # Normalised by the path actually covered it is exactly ω_b / v (rad/m).
    mp = evaluate_relative(gt, est, MetricsConfig(step=step, normalisation="path"))
    assert mp.rotation_error_deg_per_km == pytest.approx(math.degrees(wb / v) * 1000.0, rel=1e-9)


def test_catastrophic_frames_and_frame_errors():
    rng = np.random.default_rng(1)
    gt = np.column_stack(
        [rng.uniform(1, 3, 200), rng.normal(0, 0.05, 200), rng.normal(0, 0.01, 200)]
    )
    est = gt.copy()
    est[[10, 50, 120], 0] += [1.5, -2.0, 1.01]  # catastrophic at 1 m
    est[[30, 31], 0] += [0.9, -0.6]  # not at 1 m, yes at 0.5 m
    assert evaluate_relative(gt, est).catastrophic_frames == 3
    assert evaluate_relative(gt, est, MetricsConfig(catastrophic_tx_m=0.5)).catastrophic_frames == 5
    fe = frame_errors(gt, est)
    assert fe.frames == 200
    # A pure t_x offset δ of the later pose: E = T_gt⁻¹ T_est has translation R(θ_gt)ᵀ (δ, 0).
    np.testing.assert_allclose(fe.translation_m[10], 1.5, rtol=1e-12)
    np.testing.assert_allclose(fe.rotation_rad, 0.0, atol=1e-15)
    np.testing.assert_allclose(fe.tx_error_m[[10, 50]], [1.5, -2.0], rtol=1e-12)


def test_end_point_drift_closed_form():
    gt = integrate(straight(400, 2.5))
    est = integrate(straight(400, 2.5) * [1.02, 1, 1])
    d = end_point_drift(gt, est)
    assert d.translation_m == pytest.approx(0.02 * 1000.0, rel=1e-12)
    assert d.translation_pct == pytest.approx(2.0, rel=1e-12)
    assert d.path_length_m == pytest.approx(1000.0, rel=1e-12)


def test_short_trajectory_falls_back_to_the_whole_trajectory():
    # 40 m of driving: no 100 m segment; the whole trajectory is one segment.
    gt = straight(16, 2.5)
    m = evaluate_relative(gt, gt * [1.02, 1, 1])
    assert m.segments == 1
    assert m.translation_error_pct == pytest.approx(2.0, rel=1e-12)
    assert m.segment_lengths_m == pytest.approx((40.0,))
    assert "shorter than the shortest segment" in m.note
    bias = evaluate_relative(gt, gt + [0, 0, 1e-3])
    assert bias.rotation_error_deg_per_km == pytest.approx(math.degrees(16e-3 / 40.0) * 1000)


def test_stationary_ground_truth_gives_nan_and_json_nulls():
    gt = np.zeros((5, 3))
    m = evaluate_relative(gt, gt + [0.1, 0, 0])
    assert math.isnan(m.translation_error_pct) and m.segments == 0
    assert "does not move" in m.note
    d = m.to_dict()
    assert d["translation_error_pct"] is None and d["frames"] == 5
    json.dumps(d, allow_nan=False)
    json.dumps(m.details(), allow_nan=False)


def test_to_dict_has_exactly_the_metrics_json_keys():
    gt = straight(500, 2.5)
    d = evaluate_relative(gt, gt * 1.01).to_dict()
    assert list(d) == list(METRICS_JSON_KEYS) == [
        "translation_error_pct",
        "rotation_error_deg_per_km",
        "catastrophic_frames",
        "frames",
    ]
    assert d["frames"] == 500 and d["catastrophic_frames"] == 0
    json.dumps(d, allow_nan=False)


def test_absolute_and_relative_entry_points_agree_in_any_world_frame():
    gt_rel, est_rel = real_looking(600, seed=3)
    a = evaluate_relative(gt_rel, est_rel)
    # The estimate in a different world frame: metrics only use poses relative to each other.
    est_abs = compose([100.0, -40.0, 2.0], integrate(est_rel))
    b = evaluate_trajectory(integrate(gt_rel), est_abs)
    assert a.translation_error_pct == pytest.approx(b.translation_error_pct, rel=1e-9)
    assert a.rotation_error_deg_per_km == pytest.approx(b.rotation_error_deg_per_km, rel=1e-9)
    assert a.catastrophic_frames == b.catastrophic_frames and a.frames == b.frames


def test_bad_input_raises_config_error():
    with pytest.raises(ConfigError, match="match the timestamps"):
        evaluate_relative(np.zeros((5, 3)), np.zeros((4, 3)))
    with pytest.raises(ConfigError, match=r"\(N, 3\)"):
        evaluate_relative(np.zeros((5, 2)), np.zeros((5, 2)))
    with pytest.raises(ConfigError, match="NaN"):
        evaluate_relative(np.zeros((5, 3)), np.full((5, 3), np.nan))
    with pytest.raises(ConfigError, match="step"):
        MetricsConfig(step=0)
    with pytest.raises(ConfigError, match="normalisation"):
        MetricsConfig(normalisation="kitti")
    with pytest.raises(ConfigError, match="segment_lengths_m"):
        MetricsConfig(segment_lengths_m=())


# --------------------------------------------------------- independent reference implementations


def real_looking(n: int, seed: int, spacing=None):
    """GT and noisy estimated relative poses of a drive with turns and speed changes.

    With ``spacing`` every relative translation has exactly that norm (for evo, whose
    all-pairs matching picks the closest frame instead of the first one beyond L).
    """
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    dtheta = 0.02 * np.sin(k / 40.0) + 0.06 * np.exp(-(((k - n * 0.6) / 8.0) ** 2))
    dist = spacing if spacing is not None else 2.5 + 1.0 * np.sin(k / 70.0) + rng.uniform(0, 0.2, n)
    gt = np.column_stack([dist * np.cos(dtheta / 2), dist * np.sin(dtheta / 2), dtheta])
    est = gt * [1.015, 1.0, 1.0] + rng.normal(0, [0.05, 0.02, 0.002], (n, 3)) + [0, 0, 3e-4]
    return gt, est


def devkit_port(gt_abs, est_abs, step, lengths=LENGTHS):
    """A literal port of KITTI's calcSequenceErrors (4×4 matrices, plain loops)."""

    def mat(p):
        c, s = math.cos(p[2]), math.sin(p[2])
        return np.array([[c, -s, 0, p[0]], [s, c, 0, p[1]], [0, 0, 1, 0], [0, 0, 0, 1.0]])

    P_gt = [mat(p) for p in gt_abs]
    P_es = [mat(p) for p in est_abs]
    dist = [0.0]
    for i in range(1, len(P_gt)):
        d = P_gt[i - 1][:3, 3] - P_gt[i][:3, 3]
        dist.append(dist[i - 1] + math.sqrt(float(d @ d)))
    errs = []
    for first in range(0, len(P_gt), step):
        for L in lengths:
            last = next((i for i in range(first, len(dist)) if dist[i] > dist[first] + L), -1)
            if last == -1:
                continue
            dg = np.linalg.inv(P_gt[first]) @ P_gt[last]
            de = np.linalg.inv(P_es[first]) @ P_es[last]
            E = np.linalg.inv(de) @ dg
            a, b, c = E[0, 0], E[1, 1], E[2, 2]
            r = math.acos(max(min(0.5 * (a + b + c - 1.0), 1.0), -1.0))
            t = math.sqrt(E[0, 3] ** 2 + E[1, 3] ** 2 + E[2, 3] ** 2)
            errs.append((first, L, r / L, t / L))
    t_pct = 100.0 * sum(e[3] for e in errs) / len(errs)
    r_deg_km = math.degrees(sum(e[2] for e in errs) / len(errs)) * 1000.0
    return t_pct, r_deg_km, errs


@pytest.mark.parametrize("step", [1, 4])
def test_matches_a_literal_devkit_port(step):
    gt_rel, est_rel = real_looking(900, seed=7)
    gt, est = integrate(gt_rel), integrate(est_rel)
    t_ref, r_ref, errs = devkit_port(gt, est, step)
    m = evaluate_trajectory(gt, est, MetricsConfig(step=step))
    assert m.segments == len(errs)
    assert m.translation_error_pct == pytest.approx(t_ref, rel=1e-9)
    assert m.rotation_error_deg_per_km == pytest.approx(r_ref, rel=1e-7)  # acos near 1
    seg = segment_errors(gt, est, step=step)
    np.testing.assert_array_equal(seg.first_frame, [e[0] for e in errs])
    np.testing.assert_array_equal(seg.nominal_length_m, [e[1] for e in errs])
    np.testing.assert_allclose(seg.translation_error, [e[3] for e in errs], rtol=1e-9)
    assert 1.0 < m.translation_error_pct < 3.0  # the 1.5 % scale bias dominates


def test_matches_evo_rpe_all_pairs_in_metres():
    evo_metrics = pytest.importorskip("evo.core.metrics")
    from evo.core.trajectory import PosePath3D

    # 100/Δ = 40.97: for every L = 100 k the closest frame to dist + L (evo) is the first
    # one beyond it (devkit), so both select the same pairs.
    spacing = 100.0 / 40.97
    gt_rel, est_rel = real_looking(800, seed=11, spacing=spacing)
    gt, est = integrate(gt_rel), integrate(est_rel)

    def se3(poses):
        out = []
        for x, y, t in poses:
            m = np.eye(4)
            m[:2, :2] = [[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]]
            m[:2, 3] = [x, y]
            out.append(m)
        return PosePath3D(poses_se3=out)

    ref, es = se3(gt), se3(est)
    seg = segment_errors(gt, est)
    total_t, total_r, count = 0.0, 0.0, 0
    for L in LENGTHS:
        kw = dict(delta=L, delta_unit=evo_metrics.Unit.meters, rel_delta_tol=0.5 * spacing / L,
                  all_pairs=True, pairs_from_reference=True)
        rpe_t = evo_metrics.RPE(evo_metrics.PoseRelation.translation_part, **kw)
        rpe_t.process_data((ref, es))
        rpe_r = evo_metrics.RPE(evo_metrics.PoseRelation.rotation_angle_rad, **kw)
        rpe_r.process_data((ref, es))
        mine = seg.nominal_length_m == L
        np.testing.assert_array_equal(seg.last_frame[mine], rpe_t.delta_ids)
        np.testing.assert_allclose(seg.translation_error[mine] * L, rpe_t.error, rtol=1e-9)
        np.testing.assert_allclose(seg.rotation_error_rad_per_m[mine] * L, rpe_r.error, atol=1e-9)
        total_t += float(np.sum(rpe_t.error / L))
        total_r += float(np.sum(rpe_r.error / L))
        count += rpe_t.error.size
    m = evaluate_trajectory(gt, est)
    assert m.segments == count
    assert m.translation_error_pct == pytest.approx(100.0 * total_t / count, rel=1e-9)
    r_ref = math.degrees(total_r / count) * 1e3
    assert m.rotation_error_deg_per_km == pytest.approx(r_ref, rel=1e-7)


def test_relative_poses_roundtrip_used_by_evaluate_trajectory():
    gt_rel, _ = real_looking(50, seed=0)
    np.testing.assert_allclose(relative_poses(integrate(gt_rel)), gt_rel, atol=1e-12)


def test_package_names_are_the_functions_not_the_modules_named_like_them():
    # metrics.frame_errors / metrics.calibration are functions in modules of the same
    # name; a lazy export table would let the submodule shadow them once imported.
    import importlib
    import sys

    import fusionodom.metrics as m

    for name in ("frame_errors", "calibration"):
        importlib.import_module(f"fusionodom.metrics.{name}")
        assert getattr(m, name) is getattr(sys.modules[f"fusionodom.metrics.{name}"], name)
