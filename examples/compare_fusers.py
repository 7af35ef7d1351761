"""Compare the softmax, kalman and pose-graph fusers by stepping RadarReplayEnv.

    python examples/compare_fusers.py                        # simulate a 30 s 'mixed' route
    python examples/compare_fusers.py --log PATH/TO/LOG      # or replay logs of your own

Each fuser runs inside a ``PipelineAgent`` (correlative scan matching + Doppler
velocity, fused) that answers its own environment scan by scan; the agents step in
lockstep and share the estimators, so each estimate is computed once. The script prints a KITTI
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
from tqdm.auto import tqdm

import fusionodom
from fusionodom.envs import PipelineAgent
from fusionodom.metrics import evaluate_relative
from fusionodom.registry import create_estimator, create_fuser
from fusionodom.viz import plot_forward_signal, plot_trajectories


class SharedEstimate:
    """Wraps an estimator so that pipelines stepping the same scans compute it once.

    The fusers then see identical estimates, so differences between rows come from the
    fusers alone. Only the latest scan pair is kept: the pipelines move in lockstep.
    """

    def __init__(self, inner) -> None:
        self.inner, self.name = inner, inner.name
        self._key, self._value = None, None

    def estimate(self, previous, current):
        key = (None if previous is None else previous.timestamp, current.timestamp)
        if key != self._key:
            self._key, self._value = key, self.inner.estimate(previous, current)
        return self._value


def simulate(args: argparse.Namespace, where: Path) -> Path:
    """A simulated log (the default data source), with a progress bar."""
    from fusionodom.sim import SensorConfig, num_scans, write_log

    sensor = SensorConfig(num_azimuths=args.azimuths, num_bins=args.bins, bin_size_m=args.bin_size)
    with tqdm(total=num_scans(args.duration, sensor), unit="scan", desc="simulating",
              leave=False) as bar:
        summary = write_log(where / "log", route=args.route, duration_s=args.duration,
                            seed=args.seed, sensor=sensor,
                            progress=lambda done, _total: bar.update(done - bar.n))
    print(f"simulated {summary.route!r} (seed {summary.seed}): {summary.scans} scans, "
          f"{summary.distance_m:.0f} m, {args.azimuths} azimuths × {args.bins} bins")
    return where / "log"


def replay(envs: dict, agents: dict, log_index: int, max_steps: int | None) -> dict:
    """One episode per fuser from the log's first scan, all stepped in lockstep."""
    state = {f: env.reset(options={"log": log_index, "start": 0}) for f, env in envs.items()}
    first = next(iter(state.values()))[1]
    ts = [first["timestamp"]]
    rec = {f: {"est": [], "gt": [], "reward": 0.0, "info": None} for f in envs}
    total = len(envs[next(iter(envs))].unwrapped.logs[log_index])
    done = False
    with tqdm(total=total, unit="scan", desc="replaying", leave=False) as bar:
        while not done:
            for f, env in envs.items():
                obs, info = state[f]
                obs, reward, terminated, truncated, info = env.step(agents[f].act(obs, info))
                state[f] = (obs, info)
                r = rec[f]
                r["reward"] += reward
                r["info"] = info
                if info["episode_step"] > 1:  # the first step scores nothing
                    r["est"].append(info["agent_relative"])
                    r["gt"].append(info.get("gt_relative", np.full(3, np.nan)))
                done = terminated or truncated or (
                    max_steps is not None and info["episode_step"] >= max_steps)
            bar.update(1)
            if not done:
                ts.append(info["timestamp"])
    for r in rec.values():
        r["est"], r["gt"] = np.array(r["est"]).reshape(-1, 3), np.array(r["gt"]).reshape(-1, 3)
        r["timestamps"] = np.array(ts[: len(r["est"]) + 1])
    return rec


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
    fusers = args.fusers.split(",")

    with tempfile.TemporaryDirectory() as tmp:
        logs = args.log or [simulate(args, Path(tmp))]
        names = args.log or [f"simulated {args.route!r}, {args.duration:g} s, seed {args.seed}"]
        shared = {
            # The agents stream (each acts on its scan as it comes): the causal matcher,
            # without the one-scan lookahead that Pipeline.run gives by default.
            "correlative": SharedEstimate(create_estimator(
                "correlative", cart_pixels=args.cart_pixels, deskew={"lookahead": 0})),
            "doppler": SharedEstimate(create_estimator("doppler")),
        }
        # One environment and one agent per fuser; the agents share the estimators.
        agents = {f: PipelineAgent(fusionodom.Pipeline(estimators=shared, fuser=create_fuser(f),
                                                       name=f)) for f in fusers}
        envs = {f: gymnasium.make("fusionodom/RadarReplay-v0", logs=[str(p) for p in logs],
                                  observation="polar") for f in fusers}
        results = [replay(envs, agents, i, args.max_steps) for i in range(len(logs))]
        for env in envs.values():
            env.close()

    head = (f"{'fuser':12s} {'trans. err %':>12s} {'rot. err deg/km':>16s} {'catastrophic':>12s} "
            f"{'frames':>7s} {'env drift %':>11s} {'reward':>9s}")
    lines = []
    for name, per_fuser in zip(names, results, strict=True):
        lines += [f"log: {name}", head, "-" * len(head)]
        for fuser, r in per_fuser.items():
            ok = np.all(np.isfinite(r["gt"]), axis=1)
            if not ok.any():
                lines.append(f"{fuser:12s} {'(no ground truth: nothing to score)':>50s}")
                continue
            m = evaluate_relative(r["gt"][ok], r["est"][ok])
            drift = r["info"].get("drift_pct", math.nan)
            lines.append(f"{fuser:12s} {m.translation_error_pct:12.2f} "
                         f"{m.rotation_error_deg_per_km:16.2f} {m.catastrophic_frames:12d} "
                         f"{m.frames:7d} {drift:11.2f} {r['reward']:9.2f}")
    table = "\n".join(lines)
    print(table)
    (out / "table.txt").write_text(table + "\n")

    first = results[0][fusers[0]]
    if first["gt"].size and np.all(np.isfinite(first["gt"])):
        ts, gt = first["timestamps"], first["gt"]
        truth = fusionodom.Trajectory(timestamps=ts, relative=gt, name="ground truth")
        trajs = [fusionodom.Trajectory(timestamps=ts, relative=r["est"], name=f)
                 for f, r in results[0].items()]
        p1 = plot_trajectories(out / "compare_fusers_trajectories.png", trajs, truth,
                               title=f"Fusers stepped through RadarReplayEnv: {names[0]}")
        p2 = plot_forward_signal(out / "compare_fusers_forward.png", truth.times_s[1:],
                                 {t.name: t.relative[:, 0] for t in trajs}, gt[:, 0])
        print(f"saved {p1} and {p2}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
