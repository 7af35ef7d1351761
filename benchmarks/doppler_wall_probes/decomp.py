# ruff: noqa: E501, F403, F405, B007  (diagnostic probes of session 6, kept as they were run)
import pickle
import sys

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parents[1]))
sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
from dataclasses import replace

import numpy as np
from doppler_scale_bias import contributions

from fusionodom.estimators.doppler import DopplerConfig


def decompose(items, cfg):
    """Per scan: v_x error and each measurement's share (mm/s), from the benchmark's split."""
    return [
        dict(
            err=1e3 * (r["fit"] - r["true"]),
            yaw=r["yaw_rate"],
            vx=r["true"],
            c=1e3 * r["h_du"],
            az=np.radians(r["deg"]),
            rng=r["range_m"],
            peak=r["peak_m"],
            w=r["w"],
            u=r["du"],  # u − u_true
            ut=np.zeros_like(r["du"]),
        )
        for r in contributions(items, cfg)
    ]


def summarize(recs, label):
    err = np.array([r["err"] for r in recs])
    n = err.size
    print(
        f"{label}: {n} scans, v_x err {err.mean():+.2f} ± {err.std(ddof=1) / np.sqrt(n):.2f} mm/s"
    )

    def deg(r):
        return np.degrees(np.mod(r["az"], 2 * np.pi))

    groups = {
        "sector": lambda r: np.select(
            [(deg(r) < 30) | (deg(r) >= 330), (deg(r) >= 150) & (deg(r) < 210), deg(r) < 180],
            ["fwd", "back", "right"],
            "left",
        ),
        "range": lambda r: np.array(["<8", "8-15", "15-30", "30-60", ">60"])[
            np.digitize(r["rng"], [8, 15, 30, 60])
        ],
        "peak": lambda r: np.array(["<.5", ".5-.7", ".7-.9", ">.9"])[
            np.digitize(r["peak"], [0.5, 0.7, 0.9])
        ],
    }
    for g, fn in groups.items():
        labs = sorted({l for r in recs for l in np.unique(fn(r))})
        cells = []
        for l in labs:
            x = np.array([r["c"][fn(r) == l].sum() for r in recs])
            cells.append(f"{l} {x.mean():+.2f}±{x.std(ddof=1) / np.sqrt(n):.2f}")
        print("   ", g, "; ".join(cells))


if __name__ == "__main__":
    cfg = DopplerConfig()
    if "nobc" in sys.argv:
        cfg = DopplerConfig(radial=replace(cfg.radial, beam_width_deg=0.0))
    allt, alls = [], []
    for s in (21, 22, 23):
        d = pickle.load(open(f"/tmp/hwall_wall_{s}_60_noghost.pkl", "rb"))
        recs = decompose(d["items"], cfg)
        t = [r for r in recs if abs(r["yaw"]) > 0.45]
        st = [r for r in recs if abs(r["yaw"]) < 1e-6 and r["vx"] > 4.4]
        summarize(t, f"seed {s} turning")
        summarize(st, f"seed {s} straight")
        allt += t
        alls += st
    summarize(allt, "ALL turning")
    summarize(alls, "ALL straight")
    pickle.dump((allt, alls), open("/tmp/hwall_decomp.pkl", "wb"))
