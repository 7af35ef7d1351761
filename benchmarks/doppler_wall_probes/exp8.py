# ruff: noqa: E501, F403, F405, B007  (diagnostic probes of session 6, kept as they were run)
import pickle
import sys

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
sys.path.insert(0, str(__import__("pathlib").Path(__file__).parents[1]))
import numpy as np
from decomp import decompose

from fusionodom.estimators.doppler import DopplerConfig

d = pickle.load(open("/tmp/hwall_exp5.pkl", "rb"))
which = sys.argv[1]
if which == "sec":
    items = [
        it
        for s in (21, 22, 23)
        for it in pickle.load(open(f"/tmp/hwall_wall_{s}_60_noghost.pkl", "rb"))["items"]
        if abs(it[1].velocity[2]) < 1e-6 and it[1].velocity[0] > 4.4
    ]
else:
    items = [it for s, (ks, asis, st) in d.items() for it in (st if which == "straight" else asis)]
recs = decompose(items, DopplerConfig())
n = len(recs)
edges = np.arange(0, 361, 15)
print(
    f"{which}: {n} scans; per 15° azimuth bin: contribution to v_x err (mm/s), mean u−u_true of inliers (mm/s), count/scan, mean weight"
)
for lo, hi in zip(edges[:-1], edges[1:], strict=False):
    c = np.array(
        [
            r["c"][(np.degrees(r["az"]) % 360 >= lo) & (np.degrees(r["az"]) % 360 < hi)].sum()
            for r in recs
        ]
    )
    du = np.concatenate(
        [
            (r["u"] - r["ut"])[
                (np.degrees(r["az"]) % 360 >= lo)
                & (np.degrees(r["az"]) % 360 < hi)
                & (r["w"] > 0.5)
            ]
            for r in recs
        ]
    )
    cnt = np.mean(
        [
            (
                (np.degrees(r["az"]) % 360 >= lo) & (np.degrees(r["az"]) % 360 < hi) & (r["w"] > 0)
            ).sum()
            for r in recs
        ]
    )
    print(
        f"  {lo:3d}-{hi:3d}°: {c.mean():+6.2f} ± {c.std(ddof=1) / np.sqrt(n):.2f}   du {1e3 * du.mean():+7.1f} ± {1e3 * du.std() / np.sqrt(max(du.size, 1)):.1f}   n {cnt:5.1f}"
    )
