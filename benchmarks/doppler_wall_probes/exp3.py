# ruff: noqa: E501, F403, F405, B007  (diagnostic probes of session 6, kept as they were run)
"""Wall U-turn scans: as driven (turning) vs the same pose and speed driven straight."""

import dataclasses
import pickle
import sys

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
import numpy as np
from wallscans import render

from fusionodom.estimators.doppler import DopplerConfig, scan_velocity
from fusionodom.sim import SensorConfig, build_route
from fusionodom.sim.motion import RoadPath, SpeedProfile, VehicleMotion

seed = int(sys.argv[1])
dur = 60.0
mode = sys.argv[2]  # which motion to impose: "straight" on turn scans, or "turn" on straight scans
kappa_set = float(sys.argv[3]) if len(sys.argv) > 3 else 0.125
speed_set = float(sys.argv[4]) if len(sys.argv) > 4 else None
scene = build_route("wall", duration_s=dur, seed=seed)
sensor = SensorConfig(ghost_2r_max_range_m=0.01)
n = int(dur * 4)
tmid = (np.arange(n) + 0.5) / 4
bv = scene.ego.body_velocity(tmid)
turn = (np.abs(bv[:, 2]) > 0.45) & (bv[:, 0] > 1)
straight = (np.abs(bv[:, 2]) < 1e-6) & (bv[:, 0] > 4.4)
ks = np.flatnonzero(turn if mode == "straight" else straight)
if mode == "turn":
    ks = ks[::4]
cfg = DopplerConfig()
rows = []
for k in ks:
    t = tmid[k]
    p = scene.ego.pose(t)
    v0 = float(bv[k, 0])
    v = speed_set or v0
    kap = 0.0 if mode == "straight" else kappa_set
    out = {}
    for name, kk in (("asis", None), ("alt", kap)):
        if kk is None:
            sc = scene
        else:
            path = RoadPath.from_curvature([0.0], [kk], s0=-60.0, s1=60.0, start_pose=p)
            prof = SpeedProfile.constant(v, s_at_zero=-v * t)  # s(t) = 0 at t
            sc = dataclasses.replace(scene, ego=VehicleMotion(path=path, profile=prof))
        ((scan, truth),) = render(sc, sensor, seed, [k])
        f = scan_velocity(scan, cfg)
        out[name] = (f.v[0] - truth.velocity[0]) if f.valid else np.nan
        out[name + "_v"] = truth.velocity.copy()
    rows.append((k, out["asis"], out["alt"], out["asis_v"], out["alt_v"]))
    print(
        k,
        f"{1e3 * out['asis']:+.1f} {1e3 * out['alt']:+.1f}",
        out["asis_v"],
        out["alt_v"],
        flush=True,
    )
a = np.array([r[1] for r in rows]) * 1e3
b = np.array([r[2] for r in rows]) * 1e3
d = a - b


def se(x):
    return x.std(ddof=1) / np.sqrt(x.size)


print(
    f"seed {seed} mode {mode}: as driven {a.mean():+.2f} ± {se(a):.2f} mm/s, altered {b.mean():+.2f} ± {se(b):.2f}, diff {d.mean():+.2f} ± {se(d):.2f} ({len(rows)} scans)"
)
pickle.dump(rows, open(f"/tmp/hwall_exp3_{seed}_{mode}.pkl", "wb"))
