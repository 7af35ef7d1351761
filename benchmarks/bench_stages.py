"""Per-stage speed of the classical pipeline at the sensor's size, side by side in one run.

Stages: PNG decoding; polar → Cartesian with the cached remap table against
recomputing the table for every scan (as a direct port of the Oxford SDK does); the
Fourier matcher (features of the new scan + matching against the previous one's); the
correlative and Doppler estimators in a stream (each scan processed once); the Doppler
stage alone (radial velocities + fit) at 400 × 2000 and 400 × 3600; every registered
fuser (ms per update); every other registered estimator (e.g. learned ones) in a
stream; and the fixed reference workload (``measure.reference_workload``).

    python benchmarks/bench_stages.py --log LOG_3600 [--log-2000 LOG_2000] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_fusers import make_steps  # noqa: E402
from measure import machine, reference_workload, time_calls, time_side_by_side  # noqa: E402

from fusionodom import create_estimator, create_fuser, list_estimators, list_fusers  # noqa: E402
from fusionodom.estimators.base import estimate_pair  # noqa: E402
from fusionodom.estimators.correlative import (  # noqa: E402  # noqa: E402
    CorrelativeConfig,
    match_features,
    scan_features,
    scan_image,
)
from fusionodom.estimators.doppler import DopplerConfig, scan_velocity  # noqa: E402
from fusionodom.io import RadarLog  # noqa: E402
from fusionodom.io.polar_png import decode_polar_png  # noqa: E402
from fusionodom.radar import cartesian  # noqa: E402
from fusionodom.radar.cartesian import CartesianGeometry, polar_rows_to_cartesian  # noqa: E402

CLASSICAL = ("correlative", "doppler")


def _scans(log_dir: str, n: int):
    log = RadarLog(log_dir)
    return log, [log[i] for i in range(min(n, len(log)))]


def stream(estimator_name: str, scans, rounds: int):
    """Per-step time of ``estimator.estimate(prev, cur)`` over a stream (fresh estimator;
    with ``upcoming`` for an estimator with lookahead, as ``Pipeline.run`` calls it).

    Each round gets fresh scan objects: per-scan results are cached by scan identity,
    in the estimator and in the process-wide store the estimators share (the Doppler
    fit), so reusing the objects would time cache hits instead of the work.
    """
    state = {}
    copies = iter([[replace(s) for s in scans] for _ in range(rounds + 1)])

    def run():
        est = create_estimator(estimator_name)
        fresh = next(copies)
        for k, (a, b) in enumerate(zip(fresh[:-1], fresh[1:], strict=True)):
            # The next scan, as log replay gives it to an estimator with lookahead.
            estimate_pair(est, a, b, fresh[k + 2] if k + 2 < len(fresh) else None)
        state["n"] = len(scans) - 1

    t = time_calls(run, rounds, warmup=1)
    return _per_item(t, len(scans) - 1)


def _per_item(t, n):
    from measure import Timing

    return Timing(t.median_s / n, t.q1_s / n, t.q3_s / n, t.cpu_median_s / n, t.repeats)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--log", required=True, help="a 400 × 3600 log (the sensor's size)")
    ap.add_argument("--log-2000", default=None, help="a 400 × 2000 log (the peer's size)")
    ap.add_argument("--scans", type=int, default=16, help="scans per stream")
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    ap.add_argument("--json", default=None, help="write the figures here")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    out: dict[str, object] = {"machine": machine(), "stages": {}, "ratios": {}, "notes": {}}
    stages: dict[str, dict] = out["stages"]  # type: ignore[assignment]

    def put(name, timing, note=""):
        stages[name] = timing.to_dict()
        if note:
            out["notes"][name] = note  # type: ignore[index]
        print(f"{name:52s} {timing.ms():>26s} ms  cpu {timing.cpu_median_s * 1e3:8.2f} ms  "
              f"({timing.per_s:7.1f}/s) {note}", flush=True)

    put("reference workload", time_calls(reference_workload, args.repeats * 2))

    log, scans = _scans(args.log, args.scans)
    shape = f"{scans[0].num_azimuths}×{scans[0].num_bins}"
    data = log.scan_path(1).read_bytes()
    put(f"PNG decode {shape}", time_calls(lambda: decode_polar_png(data), args.repeats * 2))

    # Polar → Cartesian of a whole scan at the correlative estimator's geometry.
    cfg = CorrelativeConfig()
    geo: CartesianGeometry = cfg.geometry
    s = scans[1]
    polar = s.power_float

    def cached():
        return polar_rows_to_cartesian(polar, s.azimuths, s.bin_size_m, s.range_offset_m, geo)

    def recomputed():
        cartesian._REMAP_TABLES.clear()  # every scan computes its table, as the Oxford SDK port
        return cached()

    same = np.array_equal(cached(), recomputed())
    t = time_side_by_side({"cached": cached, "recomputed": recomputed}, args.repeats * 2)
    put(f"polar→Cartesian {shape}→{geo.size}², cached table", t["cached"])
    put(f"polar→Cartesian {shape}→{geo.size}², table per scan", t["recomputed"],
        "" if same else "(images differ!)")
    out["ratios"]["cartesian recomputed / cached"] = (  # type: ignore[index]
        t["recomputed"].median_s / t["cached"].median_s
    )
    put(f"scan image {shape} (anti-alias, conditioning, remap)",
        time_calls(lambda: scan_image(s, cfg), args.repeats * 2))

    # The matcher alone: features of the new scan, then matching with the previous; at
    # the default grid and at the two others measured for issue 12 (same 64 m range).
    for px in sorted({256, 384, 512, geo.size}):
        est = create_estimator("correlative", cart_pixels=px)
        imgs = [torch.from_numpy(scan_image(x, est.config))[None, 0] for x in scans[:2]]
        with torch.no_grad():
            f0 = scan_features(imgs[0], est.settings)
            put(f"matcher {px}² (features + match)",
                time_calls(lambda est=est, f0=f0, imgs=imgs: match_features(
                    f0, scan_features(imgs[1], est.settings), est.settings),
                    args.repeats * 2),
                "default grid" if px == geo.size else f"cart_pixels={px}")

    # The learned estimators need a checkpoint: benchmarks/bench_learned.py times them
    # with models of the profile's architecture (weights do not change the speed).
    for name in CLASSICAL:
        put(f"estimator '{name}' {shape} stream, per scan", stream(name, scans, 3), "classical")
    others = sorted(set(list_estimators()) - set(CLASSICAL) - {"dave"})
    if others:
        print(f"not timed here (need options of their own): {', '.join(others)}")

    dcfg = DopplerConfig()
    doppler_sizes = [(args.log, scans)]
    if args.log_2000:
        doppler_sizes.insert(0, (args.log_2000, _scans(args.log_2000, args.scans)[1]))
    for _, sc in doppler_sizes:
        i = iter(range(10**9))
        sh = f"{sc[0].num_azimuths}×{sc[0].num_bins}"
        put(f"Doppler stage alone {sh} (radial + fit)",
            time_calls(lambda sc=sc, i=i: scan_velocity(sc[next(i) % len(sc)], dcfg),
                       args.repeats * 2))

    steps = make_steps(200)
    for name in list_fusers():
        def run(name=name):
            f = create_fuser(name)
            for st in steps:
                f.update(st, 0.25)
        put(f"fuser '{name}', per update", _per_item(time_calls(run, 5), len(steps)))

    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
