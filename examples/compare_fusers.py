"""Compare the softmax, kalman and pose-graph fusers by stepping RadarReplayEnv.

    python examples/compare_fusers.py                        # simulate a 30 s 'mixed' route
    python examples/compare_fusers.py --log PATH/TO/LOG      # or replay logs of your own

Each fuser runs inside a ``PipelineAgent`` (correlative scan matching + Doppler
velocity, fused) that answers the environment scan by scan. The script prints a KITTI
table per log (translational error %, rotational error °/km, catastrophic frames) with
the environment's own running drift and summed reward beside it, and saves a
trajectory plot and a forward-motion plot (paper Figs. 4/5) for the first log.
"""

from __future__ import annotations

import argparse
import math
import tempfile
from pathlib import Path

import gymnasium
import numpy as np

import fusionodom
from fusionodom.envs import PipelineAgent
from fusionodom.metrics import evaluate_relative
from fusionodom.viz import plot_forward_signal, plot_trajectories


def simulate(args: argparse.Namespace, where: Path) -> Path:
    """A simulated log (the default data source)."""
    from fusionodom.sim import SensorConfig, write_log

    sensor = SensorConfig(num_azimuths=args.azimuths, num_bins=args.bins, bin_size_m=args.bin_size)
    summary = write_log(where / "log", route=args.route, duration_s=args.duration, seed=args.seed,
                        sensor=sensor)
    print(f"simulated {summary.route!r} (seed {summary.seed}): {summary.scans} scans, "
          f"{summary.distance_m:.0f} m, {args.azimuths} azimuths × {args.bins} bins")
    return where / "log"


def replay(env: gymnasium.Env, agent: PipelineAgent, log_index: int, max_steps: int | None):
    """One episode from the log's first scan; returns what is needed for the table."""
    obs, info = env.reset(options={"log": log_index, "start": 0})
    ts, est, gt, total = [info["timestamp"]], [], [], 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(agent.act(obs, info))
        total += reward
        if info["episode_step"] > 1:  # the first step scores nothing
            est.append(info["agent_relative"])
            gt.append(info.get("gt_relative", np.full(3, np.nan)))
        if terminated or truncated or (max_steps is not None and info["episode_step"] >= max_steps):
            break
        ts.append(info["timestamp"])
    est, gt = np.array(est).reshape(-1, 3), np.array(gt).reshape(-1, 3)
    return np.array(ts[: len(est) + 1]), est, gt, total, info


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--log", action="append", default=None, help="log directory (repeatable)")
    ap.add_argument("--route", default="mixed", help="simulated route: wall, tunnel, campus, mixed")
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds")
    ap.add_argument("--seed", type=int, default=0, help="simulation seed")
    ap.add_argument("--azimuths", type=int, default=400, help="simulated azimuths per scan")
    ap.add_argument("--bins", type=int, default=3600, help="simulated range bins")
    ap.add_argument("--bin-size", type=float, default=0.0438, help="simulated bin size (m)")
    ap.add_argument("--fusers", default="softmax,kalman,pose-graph", help="comma-separated")
    ap.add_argument("--cart-pixels", type=int, default=256, help="correlative matcher image size")
    ap.add_argument("--max-steps", type=int, default=None, help="stop each episode early")
    ap.add_argument("--out", default="compare_out", help="directory for the plots and table")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    with tempfile.TemporaryDirectory() as tmp:
        logs = args.log or [simulate(args, Path(tmp))]
        names = args.log or [f"simulated {args.route!r}, {args.duration:g} s, seed {args.seed}"]
        # One environment per fuser, all on the same logs; each agent owns its pipeline.
        results: dict[str, list] = {}
        for fuser in args.fusers.split(","):
            config = fusionodom.PipelineConfig(
                estimators=("correlative", "doppler"), fuser=fuser,
                estimator_options={"correlative": {"cart_pixels": args.cart_pixels}},
            )
            agent = PipelineAgent(fusionodom.Pipeline.from_config(config))
            env = gymnasium.make("fusionodom/RadarReplay-v0", logs=[str(p) for p in logs],
                                 observation="polar", scan_in_info=True)
            results[fuser] = [replay(env, agent, i, args.max_steps) for i in range(len(logs))]
            env.close()

    head = (f"{'fuser':12s} {'trans. err %':>12s} {'rot. err deg/km':>16s} {'catastrophic':>12s} "
            f"{'frames':>7s} {'env drift %':>11s} {'reward':>9s}")
    lines = []
    for i, name in enumerate(names):
        lines += [f"log: {name}", head, "-" * len(head)]
        for fuser, per_log in results.items():
            ts, est, gt, total, info = per_log[i]
            ok = np.all(np.isfinite(gt), axis=1)
            if not ok.any():
                lines.append(f"{fuser:12s} {'(no ground truth: nothing to score)':>50s}")
                continue
            m = evaluate_relative(gt[ok], est[ok])
            drift = info.get("drift_pct", math.nan)
            lines.append(f"{fuser:12s} {m.translation_error_pct:12.2f} "
                         f"{m.rotation_error_deg_per_km:16.2f} {m.catastrophic_frames:12d} "
                         f"{m.frames:7d} {drift:11.2f} {total:9.2f}")
    table = "\n".join(lines)
    print(table)
    (out / "table.txt").write_text(table + "\n")

    ts, _, gt, _, _ = next(iter(results.values()))[0]
    if np.all(np.isfinite(gt)) and gt.size:
        truth = fusionodom.Trajectory(timestamps=ts, relative=gt, name="ground truth")
        trajs = [fusionodom.Trajectory(timestamps=r[0][0], relative=r[0][1], name=f)
                 for f, r in results.items()]
        p1 = plot_trajectories(out / "compare_fusers_trajectories.png", trajs, truth,
                               title=f"Fusers stepped through RadarReplayEnv: {names[0]}")
        p2 = plot_forward_signal(out / "compare_fusers_forward.png", truth.times_s[1:],
                                 {t.name: t.relative[:, 0] for t in trajs}, gt[:, 0])
        print(f"saved {p1} and {p2}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
