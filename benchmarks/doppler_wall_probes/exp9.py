# ruff: noqa: E501, F403, F405, B007  (diagnostic probes of session 6, kept as they were run)
import pickle

import numpy as np

from fusionodom.estimators.doppler import DopplerConfig, radial_velocities
from fusionodom.estimators.doppler.fit import fit_body_velocity
from fusionodom.estimators.doppler.radial import neighbour_pairs

cfg = DopplerConfig()
items = []
for s in (21, 22, 23):
    d = pickle.load(open(f"/tmp/hwall_wall_{s}_60_noghost.pkl", "rb"))
    items += [(sc, tr) for sc, tr in d["items"] if abs(tr.velocity[2]) > 0.45]
res = {"all": [], "dense": [], "isolated-only-removed": []}
for sc, tr in items:
    m = radial_velocities(sc, cfg.radial)
    up, dn = neighbour_pairs(sc)
    t_all = 0.5 * (sc.timestamps[up].astype(float) + sc.timestamps[dn])
    acc = np.isin(t_all, m.time_us)
    # accepted-pair density in a ±8-pair window around each accepted pair
    dens = np.convolve(acc.astype(float), np.ones(17), "same")[np.flatnonzero(acc)]
    for nm, keep in (
        ("all", np.ones(m.count, bool)),
        ("dense", dens >= 10),
        ("isolated-only-removed", dens >= 5),
    ):
        f = fit_body_velocity(m.azimuth[keep], m.u[keep], m.time_us[keep], cfg.fit)
        res[nm].append(1e3 * (f.v[0] - tr.velocity[0]) if f.valid else np.nan)
b = np.array(res["all"])
for nm, e in res.items():
    e = np.array(e)
    d = e - b
    ok = np.isfinite(d)
    print(
        f"{nm:22s}: {np.nanmean(e):+.2f} ± {np.nanstd(e) / np.sqrt(ok.sum()):.2f}  minus all {np.nanmean(d):+.2f} ± {np.nanstd(d) / np.sqrt(ok.sum()):.2f} ({ok.sum()})"
    )
