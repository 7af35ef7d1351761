"""Replay a real Navtech log in RadarReplayEnv with the default pipeline.

    python examples/replay_real_log.py                      # the Boreas fixture
    python examples/replay_real_log.py PATH/TO/LOG --out replay_out --max-steps 50

Any Oxford Radar RobotCar, Boreas or RDD-layout log works (radar.timestamps,
radar/<ts>.png, optional radar_config.json and gt/radar_odometry.csv). The script
prints what the environment shows the agent at each step, the reward (or why there is
none) and the running drift, and saves the last rendered frame as a PNG. The fixture
is a single stationary scan: the episode is one unscored step, and the render shows
the scan.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import gymnasium
import numpy as np
from tqdm.auto import tqdm

import fusionodom
from fusionodom.envs import PipelineAgent

FIXTURE = Path(__file__).resolve().parent.parent / "tests" / "data" / "boreas_log"


def describe_log(env) -> None:
    raw = env.unwrapped
    for log in raw.logs:
        print(f"log {log.path}: {len(log)} scans, chirp {log.chirp.resolved!r} ({log.chirp.how}), "
              f"ground truth for {log.gt_count} of {max(len(log) - 1, 0)} scan pairs")
    sh = raw.scan_shape
    print(f"scans: {sh.azimuths} azimuths × {sh.bins} bins, {sh.doppler_rows} rows per Doppler "
          f"channel; Cartesian observations {raw.geometry.size} px at "
          f"{raw.geometry.resolution:.3f} m/px")
    for key, space in env.observation_space.spaces.items():
        print(f"  observation[{key!r}]: {space}")
    print(f"  action: {env.action_space} × scale {raw.action_scale.tolist()} (m, m, rad)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", nargs="?", default=str(FIXTURE), help="log directory (default: fixture)")
    ap.add_argument("--out", default="replay_out", help="directory for the rendered PNG")
    ap.add_argument("--max-steps", type=int, default=None, help="stop after this many steps")
    ap.add_argument("--estimators", default="correlative,doppler", help="comma-separated names")
    ap.add_argument("--fuser", default="softmax", help="softmax, kalman, pose-graph or none")
    ap.add_argument("--cartesian-size", type=int, default=256, help="Cartesian observation pixels")
    ap.add_argument("--render-size", type=int, default=512, help="rendered frame pixels")
    args = ap.parse_args(argv)

    forms = ["polar", "cartesian"]
    if fusionodom.RadarLog(args.log).chirp.resolved != "none":
        forms.append("doppler")
    env = gymnasium.make("fusionodom/RadarReplay-v0", logs=[args.log], observation=forms,
                         cartesian_size=args.cartesian_size, render_mode="rgb_array",
                         render_size=args.render_size, random_start=False)
    describe_log(env)
    pipeline = fusionodom.Pipeline.from_config(estimators=args.estimators, fuser=args.fuser)
    agent = PipelineAgent(pipeline)

    obs, info = env.reset(seed=0)
    scan = info["scan"]
    print(f"reset: scan {info['scan_index']} at {info['timestamp']} µs, "
          f"{scan.duration_us / 1e3:.1f} ms sweep, mean power {obs['polar'].mean():.3f}, "
          f"Doppler modulation: {scan.has_doppler}")
    frame, total, steps = env.render(), 0.0, 0
    n = len(env.unwrapped.logs[0]) if args.max_steps is None else args.max_steps
    bar = tqdm(total=n, unit="scan", desc="replaying", leave=False)
    while True:
        obs, reward, terminated, truncated, info = env.step(agent.act(obs, info))
        frame = env.render()
        steps += 1
        bar.update(1)
        total += reward
        pose = np.round(info["agent_relative"], 3).tolist()
        line = f"step {steps}: scored scan {info['scored_index']} answer {pose} reward {reward:.3f}"
        if "reward_reason" in info:
            line += f" ({info['reward_reason']})"
        if "drift_pct" in info:
            line += f", drift {info['drift_pct']:.2f} % over {info['gt_path_length_m']:.1f} m"
        tqdm.write(line)
        if terminated or truncated or (args.max_steps is not None and steps >= args.max_steps):
            break
    bar.close()
    print(f"{steps} steps, total reward {total:.3f}, ended by "
          f"{'end of log' if terminated else 'truncation' if truncated else '--max-steps'}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    png = out / "replay_render.png"
    cv2.imwrite(str(png), cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    print(f"render ({frame.shape[1]}×{frame.shape[0]}) saved to {png}")
    env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
