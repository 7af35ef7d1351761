"""The benchmark's rows on unmodulated logs (``no-doppler-400``): plan, keys and the logs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_benchmark import HAVE_TRAIN, TINY_SENSOR, tiny_config

from fusionodom.benchmark import TaskGraph, plan_benchmark, simulate_task
from fusionodom.benchmark import plan as plan_module
from fusionodom.benchmark.rows import UNMODULATED, rows_for
from fusionodom.io import RadarLog
from fusionodom.sim import Scene, SensorConfig, simulate, write_log
from fusionodom.sim.builder import WorldBuilder
from fusionodom.sim.motion import RoadPath, SpeedProfile, VehicleMotion
from fusionodom.sim.splits import plan_splits
from fusionodom.sim.world import ClutterZone

NOMOD = ["no-doppler-400", "raw (unmodulated)"] if HAVE_TRAIN else ["raw (unmodulated)"]


def _betas(task) -> set[float]:
    """β of every simulated log ``task`` depends on (directly or through a training)."""
    if task.kind == "simulate":
        return {task.params["sensor"]["doppler_beta_s"]}
    return set().union(*(_betas(d) for d in task.deps.values()))


def test_unmodulated_rows_train_and_score_on_unmodulated_logs_of_the_same_recipe():
    cfg = tiny_config()
    plan = plan_benchmark(cfg)
    beta = TINY_SENSOR.doppler_beta_s
    assert beta > 0
    scored: dict[str, set[float]] = {}
    for item in plan.items:
        for t in item.tasks:
            for name in t.params["rows"]:
                scored.setdefault(name, set()).update(_betas(t))
    assert sorted(scored) == sorted(r.name for r in plan.rows)
    assert {n for n, b in scored.items() if b == {0.0}} == set(NOMOD)
    assert all(b == {beta} for n, b in scored.items() if n not in NOMOD)
    # The same routes, seeds and durations: only the sensor differs.
    graph = TaskGraph(plan.roots)
    sims = [t for t in graph if t.kind == "simulate"]
    mod = sorted((t.params["route"], t.params["seed"], t.params["duration_s"]) for t in sims
                 if t.params["sensor"]["doppler_beta_s"] == beta)
    unmod = sorted((t.params["route"], t.params["seed"], t.params["duration_s"]) for t in sims
                   if t.params["sensor"]["doppler_beta_s"] == 0.0)
    want = sorted((p.route, p.seed, p.duration_s) for s in range(cfg.seeds)
                  for p in plan_splits(cfg.recipe_for_seed(s))
                  if HAVE_TRAIN or p.split == "test")
    assert mod == unmod == want
    for t in sims:  # every sensor field but β as configured
        other = dict(t.params["sensor"], doppler_beta_s=beta)
        assert other == dataclasses.asdict(TINY_SENSOR)
    # Each unmodulated test log is paired with the modulated log of its route and seed.
    for item in plan.items:
        logs = {t.deps["log"].params["seed"] for t in item.tasks}
        assert len(logs) == 1 and item.log.endswith(f"_s{logs.pop()}")
        assert any("_nomod" in t.label for t in item.tasks)


def test_other_tasks_keep_the_keys_of_a_plan_without_the_unmodulated_rows(monkeypatch):
    cfg = tiny_config()
    with_rows = {t.key: t for t in TaskGraph(plan_benchmark(cfg).roots)}
    with monkeypatch.context() as m:
        m.setattr(plan_module, "rows_for",
                  lambda learned: tuple(r for r in rows_for(learned) if r.sensor is None))
        without = plan_benchmark(cfg)
    keys = {t.key for t in TaskGraph(without.roots)}
    assert keys <= set(with_rows)
    extra = [t for k, t in with_rows.items() if k not in keys]
    assert extra and all(_betas(t) == {0.0} for t in extra)
    # The modulated logs are the ones `simulate_task` gives for the benchmark's sensor.
    p = plan_splits(cfg.recipe_for_seed(0))[0]
    assert simulate_task(route=p.route, seed=p.seed, duration_s=p.duration_s,
                         sensor=cfg.sensor).key in keys


def test_users_own_logs_leave_the_unmodulated_rows_out(tmp_path, caplog):
    log = tmp_path / "log"
    write_log(log, route="tunnel", duration_s=1.0, seed=3, sensor=TINY_SENSOR)
    cfg = dataclasses.replace(tiny_config(), learned=False, seeds=1, test_logs=(str(log),))
    plan = plan_benchmark(cfg)
    assert "raw (unmodulated)" not in [r.name for r in plan.rows] and plan.rows
    assert "WARNING: rows raw (unmodulated)" in caplog.text
    assert plan.warnings == (
        "WARNING: rows raw (unmodulated) are defined on logs simulated by another sensor; "
        "with the user's own logs they are left out",
    )


def _point_scan(cfg: SensorConfig):
    """The first scan of a drive at 10 m/s past one point target at (20, 5) m."""
    b = WorldBuilder(np.random.default_rng(0))
    b.add_points(np.array([[20.0, 5.0]]), 10.0)
    path = RoadPath.from_curvature([0.0], [0.0], s0=-200.0, s1=800.0)
    scene = Scene(name="test", world=b.build(),
                  ego=VehicleMotion(path=path, profile=SpeedProfile.constant(10.0)),
                  clutter=(ClutterZone(s_start=-np.inf, cnr_db_at_10m=-60.0),),
                  duration_s=1.0 / cfg.rotation_hz)
    return next(iter(simulate(scene, sensor=cfg, seed=0))).scan


def _peak_offsets(scan, v=10.0, target=(20.0, 5.0)) -> dict[int, float]:
    """Per row near the target: apparent − true range of its peak (bins)."""
    t = (scan.timestamps - scan.timestamps[0]) * 1e-6
    r = np.hypot(target[0] - v * t, target[1])
    j = int(np.argmax(scan.power.max(axis=1)))
    floor = float(np.median(scan.power[:, 200:]))
    out = {}
    for jj in range(j - 2, j + 3):
        row = scan.power[jj].astype(float)
        true = r[jj] / scan.bin_size_m - 0.5
        k = int(true) - 40 + int(np.argmax(row[int(true) - 40: int(true) + 40]))
        if row[k] < floor + 60:
            continue
        c = np.polyfit(np.arange(-2, 3), row[k - 2: k + 3], 2)
        out[jj] = k - c[1] / (2 * c[0]) - true
    return out


def test_unmodulated_sensor_has_no_zigzag_and_says_so():
    base = SensorConfig(artefacts=False, num_azimuths=200, num_bins=1024)
    mod = _peak_offsets(_point_scan(base))
    # Modulated: even (up) rows beyond the target by β·u ≈ 11 bins, odd rows before it.
    assert {np.sign(d) for d in mod.values()} == {-1.0, 1.0}
    assert min(abs(d) for d in mod.values()) > 8
    cfg = dataclasses.replace(base, **UNMODULATED.overrides)
    scan = _point_scan(cfg)
    flat = _peak_offsets(scan)
    # Unmodulated: up and down rows alike at the true range (within half a bin).
    assert {j % 2 for j in flat} == {0, 1}
    assert max(abs(d) for d in flat.values()) < 0.5
    assert not scan.has_doppler and not np.any(scan.chirp) and np.all(scan.flags == 255)


@pytest.mark.parametrize("byte10", ["valid", "chirp"])
def test_unmodulated_log_declares_no_modulation(tmp_path, byte10):
    cfg = dataclasses.replace(TINY_SENSOR, byte10=byte10, **UNMODULATED.overrides)
    write_log(tmp_path / "log", route="tunnel", duration_s=0.5, seed=3, sensor=cfg)
    log = RadarLog(tmp_path / "log")
    assert log.config.chirp == "none" and log.chirp.resolved == "none"
    assert log.config.doppler_beta_s == 0.0
    scan = log[0]
    assert not scan.has_doppler and np.all(scan.flags == 255)
    # The same drive as the modulated log of the route and seed: the same ground truth.
    write_log(tmp_path / "mod", route="tunnel", duration_s=0.5, seed=3, sensor=TINY_SENSOR)
    for name in ("radar_odometry.csv", "velocity.csv"):
        gt = [(tmp_path / d / "gt" / name).read_bytes() for d in ("log", "mod")]
        assert gt[0] == gt[1]
    assert not np.array_equal(RadarLog(tmp_path / "mod")[0].power, scan.power)
