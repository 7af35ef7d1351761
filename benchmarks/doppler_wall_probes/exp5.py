# ruff: noqa: E501, F403, F405, B007  (diagnostic probes of session 6, kept as they were run)
"""Turn scans as driven vs the same pose driven straight: per-measurement decomposition."""

import dataclasses
import pickle
import sys

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
import numpy as np
from decomp import decompose, summarize
from wallscans import render

from fusionodom.estimators.doppler import DopplerConfig
from fusionodom.sim import SensorConfig, build_route
from fusionodom.sim.motion import RoadPath, SpeedProfile, VehicleMotion

out = {}
for seed in map(int, sys.argv[1].split(",")):
    scene = build_route("wall", duration_s=60.0, seed=seed)
    sensor = SensorConfig(ghost_2r_max_range_m=0.01)
    tmid = (np.arange(240) + 0.5) / 4
    bv = scene.ego.body_velocity(tmid)
    ks = np.flatnonzero((np.abs(bv[:, 2]) > 0.45) & (bv[:, 0] > 1))[:: int(sys.argv[2])]
    asis = render(scene, sensor, seed, ks)
    st = []
    for k in ks:
        t = tmid[k]
        p = scene.ego.pose(t)
        v = float(bv[k, 0])
        path = RoadPath.from_curvature([0.0], [0.0], s0=-60.0, s1=60.0, start_pose=p)
        sc = dataclasses.replace(
            scene, ego=VehicleMotion(path=path, profile=SpeedProfile.constant(v, s_at_zero=-v * t))
        )
        st += render(sc, sensor, seed, [k])
    out[seed] = (ks, asis, st)
pickle.dump(out, open("/tmp/hwall_exp5.pkl", "wb"))
cfg = DopplerConfig()
A, B = [], []
for seed, (ks, asis, st) in out.items():
    A += decompose(asis, cfg)
    B += decompose(st, cfg)
summarize(A, "as driven")
summarize(B, "straight at the same poses")
