# ruff: noqa: E501, F403, F405, B007  (diagnostic probes of session 6, kept as they were run)
"""Render chosen scans of a wall route (seeded), no 2r ghosts; keep scans + truth."""

import pickle
import sys
import time

import numpy as np

from fusionodom.sim import SensorConfig, build_route
from fusionodom.sim.scan_renderer import ScanRenderer, receiver_back_end
from fusionodom.sim.sensor import SensorModel
from fusionodom.sim.simulate import DEFAULT_START_US, _front, _make_scan


def render(scene, sensor, seed, ks):
    model = SensorModel(sensor)
    rend = ScanRenderer(scene, model)
    buf = np.empty((sensor.num_azimuths, model.nfft), np.complex64)
    out = []
    for k in ks:
        field, ts, truth = _front(rend, int(k), seed, DEFAULT_START_US, None, buf)
        out.append((_make_scan(receiver_back_end(field, model), ts, model), truth))
    return out


if __name__ == "__main__":
    seed = int(sys.argv[1])
    dur = float(sys.argv[2])
    every = int(sys.argv[3])
    ghost = len(sys.argv) > 4 and sys.argv[4] == "ghost"
    scene = build_route("wall", duration_s=dur, seed=seed)
    sensor = SensorConfig() if ghost else SensorConfig(ghost_2r_max_range_m=0.01)
    n = int(dur * sensor.rotation_hz)
    tmid = (np.arange(n) + 0.5) / sensor.rotation_hz
    bv = scene.ego.body_velocity(tmid)
    turn = np.abs(bv[:, 2]) > 0.05
    ks = [k for k in range(n) if bv[k, 0] > 1.0 and (turn[k] or k % every == 0)]
    t0 = time.process_time()
    items = render(scene, sensor, seed, ks)
    print(len(ks), "scans", time.process_time() - t0, "s CPU", file=sys.stderr)
    tag = "ghost" if ghost else "noghost"
    with open(f"/tmp/hwall_wall_{seed}_{dur:g}_{tag}.pkl", "wb") as f:
        pickle.dump({"ks": ks, "items": items}, f)


def vx_errors_mm_s(items, cfg):
    """Each ``(scan, truth)``'s fitted v_x minus the truth (mm/s); NaN where the fit is invalid."""
    from fusionodom.estimators.doppler import scan_velocity

    e = []
    for scan, truth in items:
        f = scan_velocity(scan, cfg)
        e.append(1e3 * (f.v[0] - truth.velocity[0]) if f.valid else np.nan)
    return np.array(e)


def nan_se(x):
    """Standard error of the mean of the finite values of ``x``."""
    return np.nanstd(x, ddof=1) / np.sqrt(np.sum(np.isfinite(x)))
