# ruff: noqa: E501, F403, F405, B007  (diagnostic probes of session 6, kept as they were run)
"""Estimator variants on saved wall scans (no re-render): which setting moves the U-turns."""

import pickle
import sys
from dataclasses import replace

import numpy as np

from fusionodom.estimators.doppler import DopplerConfig, scan_velocity

base = DopplerConfig()
R = base.radial
variants = {
    "base": base,
    "min6": replace(base, radial=replace(R, min_range_m=6.0)),
    "min10": replace(base, radial=replace(R, min_range_m=10.0)),
    "peak.5": replace(base, radial=replace(R, min_peak=0.5)),
    "max60": replace(base, radial=replace(R, max_range_m=60.0)),
}
names = sys.argv[2].split(",")
src = sys.argv[1]
items = []
if src == "asis":
    for s in (21, 22, 23):
        d = pickle.load(open(f"/tmp/hwall_wall_{s}_60_noghost.pkl", "rb"))
        items += [(sc, tr) for sc, tr in d["items"] if abs(tr.velocity[2]) > 0.45]
else:
    d = pickle.load(open("/tmp/hwall_exp5.pkl", "rb"))
    for s, (_ks, asis, st) in d.items():
        items += st if src == "straight" else asis
res = {}
for nm in names:
    e = []
    for sc, tr in items:
        f = scan_velocity(sc, variants[nm])
        e.append(1e3 * (f.v[0] - tr.velocity[0]) if f.valid else np.nan)
    res[nm] = np.array(e)


def se(x):
    return np.nanstd(x, ddof=1) / np.sqrt(np.sum(np.isfinite(x)))


for nm, e in res.items():
    d = e - res[names[0]]
    print(
        f"{src} {nm:8s}: {np.nanmean(e):+6.2f} ± {se(e):.2f} mm/s; minus {names[0]} {np.nanmean(d):+6.2f} ± {se(d):.2f} ({len(items)} scans)"
    )
