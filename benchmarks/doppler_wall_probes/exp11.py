# ruff: noqa: E501  (diagnostic probe of session 6)
"""The moving-object guard of the velocity fit on the wall's scans (no 2r ghosts).

Renders the selected scans once (default sensor, chase car on, or ``nochase``) and fits
each with ``FitSettings.moving_guard_deg`` = 0 (off; the default was 0 until session 7, now 4) and the given guards.
Usage: ``python exp11.py SEED [turn|straight] GUARDS [nochase] [EVERY]``, GUARDS e.g. ``2,4,8``.
"""

import dataclasses
import sys

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
import numpy as np
from wallscans import nan_se, render

from fusionodom.estimators.doppler import DopplerConfig, FitSettings, scan_velocity
from fusionodom.sim import SensorConfig, build_route
from fusionodom.sim.routes import RouteOptions

seed = int(sys.argv[1])
which = sys.argv[2]
guards = [0.0] + [float(g) for g in sys.argv[3].split(",")]
chase = not (len(sys.argv) > 4 and sys.argv[4] == "nochase")
every = int(sys.argv[5]) if len(sys.argv) > 5 else 1
scene = build_route("wall", duration_s=60.0, seed=seed, options=RouteOptions(chase_car=chase))
n = 240
tmid = (np.arange(n) + 0.5) / 4
bv = scene.ego.body_velocity(tmid)
sel = (np.abs(bv[:, 2]) > 0.45) if which == "turn" else ((np.abs(bv[:, 2]) < 1e-6) & (bv[:, 0] > 4.4))
ks = np.flatnonzero(sel & (bv[:, 0] > 1))[::every]
items = render(scene, SensorConfig(ghost_2r_max_range_m=0.01), seed, ks)
res = {}
for g in guards:
    cfg = DopplerConfig(fit=dataclasses.replace(FitSettings(), moving_guard_deg=g))
    e, inl = [], []
    for scan, truth in items:
        f = scan_velocity(dataclasses.replace(scan), cfg)
        e.append(1e3 * (f.v[0] - truth.velocity[0]) if f.valid else np.nan)
        inl.append(f.inliers)
    res[g] = (np.array(e), np.mean(inl))

se = nan_se


vx = bv[ks, 0].mean()
e0 = res[0.0][0]
for g, (e, ni) in res.items():
    d = e - e0
    print(
        f"seed {seed} {which} chase={chase} guard {g:4.1f}°: {np.nanmean(e):+6.2f} ± {se(e):.2f} mm/s ({100 * np.nanmean(e) / 1e3 / vx:+.3f} %), minus guard 0: {np.nanmean(d):+6.2f} ± {se(d):.2f}, RMS {np.sqrt(np.nanmean(e**2)):.1f}, inliers {ni:.0f}  ({len(ks)} scans)",
        flush=True,
    )
