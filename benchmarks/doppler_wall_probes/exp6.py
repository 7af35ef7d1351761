# ruff: noqa: E501, F403, F405, B007  (diagnostic probes of session 6, kept as they were run)
"""Estimator variants on saved wall scans (no re-render): which setting moves the U-turns."""

import pickle
import sys
from dataclasses import replace

import numpy as np

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
from wallscans import nan_se, vx_errors_mm_s

from fusionodom.estimators.doppler import DopplerConfig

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
    res[nm] = vx_errors_mm_s(items, variants[nm])

se = nan_se


for nm, e in res.items():
    d = e - res[names[0]]
    print(
        f"{src} {nm:8s}: {np.nanmean(e):+6.2f} ± {se(e):.2f} mm/s; minus {names[0]} {np.nanmean(d):+6.2f} ± {se(d):.2f} ({len(items)} scans)"
    )
