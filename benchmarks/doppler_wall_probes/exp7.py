# ruff: noqa: E501, F403, F405, B007  (diagnostic probes of session 6, kept as they were run)
"""Controlled geometry: straight drive with rows of parked cars across the path vs alongside."""

import sys

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
import numpy as np

from fusionodom.estimators.doppler import DopplerConfig, scan_velocity
from fusionodom.sim import Scene, SensorConfig, simulate
from fusionodom.sim.builder import WorldBuilder
from fusionodom.sim.motion import RoadPath, SpeedProfile, VehicleMotion
from fusionodom.sim.scenery import add_car, add_pole
from fusionodom.sim.world import ClutterZone

QUIET = (ClutterZone(s_start=-np.inf, cnr_db_at_10m=-60.0),)
geom = sys.argv[1]
nsc = int(sys.argv[2])
dist = float(sys.argv[3]) if len(sys.argv) > 3 else 18.0
what = sys.argv[4] if len(sys.argv) > 4 else "cars"
speed = 4.47
cfg = SensorConfig(artefacts=False, ghost_2r_max_range_m=0.01)
dcfg = DopplerConfig()
errs = []
for seed in range(nsc):
    r = np.random.default_rng(seed)
    b = WorldBuilder(np.random.default_rng(seed))
    for side in (1, -1):
        for x in np.arange(-40.0, 40.0, 2.9) + r.uniform(0, 2.9):
            if r.uniform() < 0.55:
                along = (x, side * dist)  # row parallel to the heading, at the side
                q = (along[1], along[0]) if geom == "across" else along
                head = np.pi / 2 if geom == "along" else 0.0  # car faces the lane
                if what == "cars":
                    add_car(b, (q[0], q[1], head))
                else:
                    add_pole(b, np.array(q), rcs_m2=6.0)
    k = 1
    t_mid = (k + 0.5) / 4
    path = RoadPath.from_curvature([0.0], [0.0], s0=-100.0, s1=100.0)
    ego = VehicleMotion(path=path, profile=SpeedProfile.constant(speed, s_at_zero=-speed * t_mid))
    scene = Scene(name="t", world=b.build(), ego=ego, clutter=QUIET, duration_s=(k + 1) / 4)
    it = list(simulate(scene, sensor=cfg, seed=seed))[k]
    f = scan_velocity(it.scan, dcfg)
    if f.valid:
        errs.append(1e3 * (f.v[0] - it.truth.velocity[0]))
e = np.array(errs)
print(
    f"{what} rows {geom} at {dist:g} m: v_x err {e.mean():+.2f} ± {e.std(ddof=1) / np.sqrt(e.size):.2f} mm/s ({100 * e.mean() / 1e3 / speed:+.3f} %), sd {e.std():.1f}, {e.size} scans"
)
