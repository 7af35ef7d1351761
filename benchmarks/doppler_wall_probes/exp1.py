# ruff: noqa: E501, F403, F405, B007  (diagnostic probes of session 6, kept as they were run)
import sys

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
import numpy as np
from turn_exp import *

cfg = SensorConfig(artefacts=False, ghost_2r_max_range_m=0.01)
dcfg = DopplerConfig()
fit, truth, scan = one(0, 4.47, 1 / 8.0, cfg, dcfg)
print("pose", truth.pose, truth.velocity)
seeds = range(int(sys.argv[1]))
speed = float(sys.argv[2]) if len(sys.argv) > 2 else 4.47
res = {}
for kap in (0.0, 1 / 8.0, -1 / 8.0):
    res[kap] = run("", speed, kap, seeds, cfg, dcfg)
for kap, e in res.items():
    d = e - res[0.0]
    print(
        f"kappa {kap:+.3f} yaw {kap * speed:+.2f}: err {e.mean():+.2f} ± {e.std(ddof=1) / np.sqrt(e.size):.2f} mm/s  ({100 * e.mean() / 1e3 / speed:+.3f} %), paired diff {d.mean():+.2f} ± {d.std(ddof=1) / np.sqrt(d.size):.2f}  sd {e.std():.1f}"
    )
