# ruff: noqa: E501  (diagnostic probe of session 6)
"""Paired sensor variants on the wall's U-turn scans (no 2r ghosts): do the antenna's
sidelobes pull |u| low in rows that point into a nearly empty sector?

Variants: ``base`` (the default antenna), ``nosl`` (pattern cut at 4 rows either side
and no far-sidelobe floor: only the main lobe and the first sidelobes), ``floor70``
(far-sidelobe floor −70 dB one-way instead of −40), ``nochase`` (the scene without its
chase car, which follows 14 m behind at the ego's speed). Same noise seed.
Usage: ``python exp10.py SEED [turn|straight] [VARIANTS] [EVERY]``.
"""

import dataclasses
import sys

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
import numpy as np
from wallscans import nan_se, render, vx_errors_mm_s

from fusionodom.estimators.doppler import DopplerConfig
from fusionodom.sim import SensorConfig, build_route
from fusionodom.sim.routes import RouteOptions

seed = int(sys.argv[1])
which = sys.argv[2] if len(sys.argv) > 2 else "turn"
variants = (sys.argv[3] if len(sys.argv) > 3 else "base,nosl,floor70").split(",")
every = int(sys.argv[4]) if len(sys.argv) > 4 else 1
scene = build_route("wall", duration_s=60.0, seed=seed)
n = 240
tmid = (np.arange(n) + 0.5) / 4
bv = scene.ego.body_velocity(tmid)
sel = (np.abs(bv[:, 2]) > 0.45) if which == "turn" else ((np.abs(bv[:, 2]) < 1e-6) & (bv[:, 0] > 4.4))
ks = np.flatnonzero(sel & (bv[:, 0] > 1))[::every]

base = SensorConfig(ghost_2r_max_range_m=0.01)
cfgs = {
    "base": base,
    "nosl": dataclasses.replace(base, beam_rows=4, sidelobe_floor_db=-200.0),
    "floor70": dataclasses.replace(base, sidelobe_floor_db=-70.0),
    "nochase": base,
}
scenes = {"nochase": build_route("wall", duration_s=60.0, seed=seed, options=RouteOptions(chase_car=False))}
dcfg = DopplerConfig()
res = {}
for v in variants:
    res[v] = vx_errors_mm_s(render(scenes.get(v, scene), cfgs[v], seed, ks), dcfg)

se = nan_se


vx = bv[ks, 0].mean()
for v, e in res.items():
    d = e - res[variants[0]]
    print(
        f"seed {seed} {which} {v:8s}: {np.nanmean(e):+6.2f} ± {se(e):.2f} mm/s ({100 * np.nanmean(e) / 1e3 / vx:+.3f} %), minus {variants[0]}: {np.nanmean(d):+6.2f} ± {se(d):.2f}  ({len(ks)} scans)",
        flush=True,
    )
