# ruff: noqa: E501, F403, F405, B007  (diagnostic probes of session 6, kept as they were run)
"""Paired variants of the sensor on wall scans (no 2r ghosts): which artefact pulls v_x low."""

import dataclasses
import sys

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
import numpy as np
from wallscans import nan_se, render, vx_errors_mm_s

import fusionodom.sim.artefacts as art
from fusionodom.estimators.doppler import DopplerConfig
from fusionodom.sim import SensorConfig, build_route
from fusionodom.sim.artefacts import ArtefactSettings

seed = int(sys.argv[1])
which = sys.argv[2]
variants = sys.argv[3].split(",")
every = int(sys.argv[4]) if len(sys.argv) > 4 else 1
scene = build_route("wall", duration_s=60.0, seed=seed)
n = 240
tmid = (np.arange(n) + 0.5) / 4
bv = scene.ego.body_velocity(tmid)
sel = (
    (np.abs(bv[:, 2]) > 0.45) if which == "turn" else ((np.abs(bv[:, 2]) < 1e-6) & (bv[:, 0] > 4.4))
)
ks = np.flatnonzero(sel & (bv[:, 0] > 1))[::every]

orig_add = art.add_artefacts


def patched_add(
    field,
    *,
    settings,
    ranges_m,
    azimuths,
    row_poses,
    range_gain,
    noise_gain,
    rng,
    first_surface_m=None,
    unit_noise=None,
    range_shift_m=None,
    transmission=None,
):
    # Clutter stops at the first surface's *apparent* range on each row (r + c β u),
    # i.e. the edge moves with the zig-zag like the returns.
    fs = (
        first_surface_m
        if (first_surface_m is None or range_shift_m is None)
        else first_surface_m + range_shift_m
    )
    return orig_add(
        field,
        settings=settings,
        ranges_m=ranges_m,
        azimuths=azimuths,
        row_poses=row_poses,
        range_gain=range_gain,
        noise_gain=noise_gain,
        rng=rng,
        first_surface_m=fs,
        unit_noise=unit_noise,
        range_shift_m=range_shift_m,
        transmission=transmission,
    )


base = SensorConfig(ghost_2r_max_range_m=0.01)
cfgs = {
    "base": base,
    "noclutter": dataclasses.replace(base, artefacts=ArtefactSettings(clutter=False)),
    "noveh": dataclasses.replace(base, artefacts=ArtefactSettings(vehicle_returns=False)),
    "noint": dataclasses.replace(base, artefacts=ArtefactSettings(interference=False)),
    "noart": dataclasses.replace(base, artefacts=False),
    "edge": base,
}
dcfg = DopplerConfig()
res = {}
for v in variants:
    art.add_artefacts = patched_add if v == "edge" else orig_add
    res[v] = vx_errors_mm_s(render(scene, cfgs[v], seed, ks), dcfg)

se = nan_se


for v, e in res.items():
    d = e - res[variants[0]]
    vx = bv[ks, 0].mean()
    print(
        f"seed {seed} {which} {v:10s}: {np.nanmean(e):+6.2f} ± {se(e):.2f} mm/s ({100 * np.nanmean(e) / 1e3 / vx:+.3f} %), minus {variants[0]}: {np.nanmean(d):+6.2f} ± {se(d):.2f}  ({len(ks)} scans)",
        flush=True,
    )
np.save(f"/tmp/hwall_exp4_{seed}_{which}.npy", np.array([res[v] for v in variants]))
