# ruff: noqa: E501, F403, F405, B007  (diagnostic probes of session 6, kept as they were run)
"""Controlled turn experiment: same point scene, ego straight vs on an arc."""

import time

import numpy as np

from fusionodom.estimators.doppler import DopplerConfig, scan_velocity
from fusionodom.sim import Scene, SensorConfig, simulate
from fusionodom.sim.builder import WorldBuilder
from fusionodom.sim.motion import RoadPath, SpeedProfile, VehicleMotion
from fusionodom.sim.world import ClutterZone

QUIET = (ClutterZone(s_start=-np.inf, cnr_db_at_10m=-60.0),)


def scene_points(seed, n=600, rmin=5.0, rmax=60.0):
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform(rmin**2, rmax**2, n))
    a = rng.uniform(0, 2 * np.pi, n)
    xy = np.stack([r * np.cos(a), r * np.sin(a)], 1)
    rcs = 10 ** rng.uniform(-0.5, 1.5, n)
    return xy, rcs


def one(seed, speed, kappa, cfg, dcfg, k=1, artefacts=False, clutter=QUIET):
    xy, rcs = scene_points(seed)
    b = WorldBuilder(np.random.default_rng(seed))
    b.add_points(xy, rcs)
    # ego passes (0,0) heading 0 at t = k/4 + 1/8 (mid-sweep of scan k)
    t_mid = (k + 0.5) / cfg.rotation_hz
    path = RoadPath.from_curvature([0.0], [kappa], s0=-100.0, s1=100.0)
    prof = SpeedProfile.constant(speed, s_at_zero=-speed * t_mid)
    ego = VehicleMotion(path=path, profile=prof)
    scene = Scene(
        name="t", world=b.build(), ego=ego, clutter=clutter, duration_s=(k + 1) / cfg.rotation_hz
    )
    items = list(simulate(scene, sensor=cfg, seed=seed))
    scan, truth = items[k].scan, items[k].truth
    fit = scan_velocity(scan, dcfg)
    return fit, truth, scan


if __name__ == "__main__":
    cfg = SensorConfig(artefacts=False, ghost_2r_max_range_m=0.01)
    dcfg = DopplerConfig()
    t0 = time.process_time()
    fit, truth, scan = one(0, 4.47, 0.0, cfg, dcfg)
    print(fit.v, truth.velocity, time.process_time() - t0)


def run(label, speed, kappa, seeds, cfg, dcfg, **kw):
    e = []
    for s in seeds:
        fit, truth, scan = one(s, speed, kappa, cfg, dcfg, **kw)
        if fit.valid:
            e.append(fit.v[0] - truth.velocity[0])
    e = np.array(e) * 1e3
    return e
