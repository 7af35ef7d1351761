"""Write a new estimator, register it, and fuse it with the built-ins.

    python examples/custom_estimator.py                      # simulate a 20 s 'campus' route
    python examples/custom_estimator.py --log PATH/TO/LOG

The estimator below (under 40 lines) measures translation by OpenCV's phase
correlation of two Cartesian scans. Registered as ``phase-correlation``, it is usable
by name everywhere a built-in is: here it runs alone (``none`` fuser) and beside the
built-in ``correlative`` and ``doppler`` estimators under the built-in ``kalman``
fuser, each pipeline stepped through ``RadarReplayEnv`` by a ``PipelineAgent``.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import cv2
import gymnasium
import numpy as np
from tqdm.auto import tqdm

import fusionodom
from fusionodom.core import Estimate, invalid_estimate
from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.envs import PipelineAgent
from fusionodom.metrics import evaluate_relative
from fusionodom.radar import CartesianGeometry, polar_to_cartesian


# --- the new estimator ---------------------------------------------------------------
@fusionodom.register_estimator("phase-correlation")
class PhaseCorrelation:
    """Translation from the phase correlation of two Cartesian scans; θ unobserved.

    A static scene moves by −t in the current scan's frame: down the page by t_x/res
    rows and left by t_y/res columns (forward is up). The peak's response r ∈ (0, 1]
    sets the spread, σ = res / r (a heuristic: a sharp, dominant peak is trusted).
    """

    name = "phase-correlation"

    def __init__(self, *, size: int = 256, resolution: float = 0.5) -> None:
        self.geometry = CartesianGeometry(size=size, resolution=resolution)
        self.window = cv2.createHanningWindow((size, size), cv2.CV_32F)
        self._last: tuple[object, np.ndarray] | None = None  # reuse when it is `previous`

    def _image(self, scan) -> np.ndarray:
        if self._last is None or self._last[0] is not scan:
            self._last = (scan, polar_to_cartesian(scan.power_float, scan, self.geometry))
        return self._last[1]

    def estimate(self, previous, current) -> Estimate:
        if previous is None:
            return invalid_estimate(self.name, "needs a previous scan")
        before = self._image(previous)
        (dcol, drow), response = cv2.phaseCorrelate(before, self._image(current), self.window)
        res = self.geometry.resolution
        sigma = res / max(response, 1e-3)
        return Estimate(mean=[drow * res, -dcol * res, 0.0], name=self.name,
                        cov=np.diag([sigma**2, sigma**2, UNOBSERVED_VARIANCE]),
                        info={"response": float(response)})
# --- end of the new estimator ----------------------------------------------------------


METHODS = {
    "phase-correlation alone": dict(estimators=("phase-correlation",), fuser="none",
                                    fuser_options={"source": "phase-correlation"}),
    "built-ins (kalman)": dict(estimators=("correlative", "doppler"), fuser="kalman"),
    "built-ins + phase-correlation (kalman)": dict(
        estimators=("correlative", "doppler", "phase-correlation"), fuser="kalman"),
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--log", default=None, help="log directory (default: simulate one)")
    ap.add_argument("--route", default="campus", help="simulated route")
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds")
    ap.add_argument("--seed", type=int, default=0, help="simulation seed")
    ap.add_argument("--azimuths", type=int, default=400, help="simulated azimuths per scan")
    ap.add_argument("--bins", type=int, default=3600, help="simulated range bins")
    ap.add_argument("--bin-size", type=float, default=0.0438, help="simulated bin size (m)")
    ap.add_argument("--size", type=int, default=256, help="Cartesian pixels of both matchers")
    args = ap.parse_args(argv)
    print(f"registered estimators: {fusionodom.list_estimators()}")

    with tempfile.TemporaryDirectory() as tmp:
        log = args.log
        if log is None:
            from fusionodom.sim import SensorConfig, num_scans, write_log

            sensor = SensorConfig(num_azimuths=args.azimuths, num_bins=args.bins,
                                  bin_size_m=args.bin_size)
            with tqdm(total=num_scans(args.duration, sensor), desc="simulating", leave=False) as b:
                s = write_log(Path(tmp) / "log", route=args.route, duration_s=args.duration,
                              seed=args.seed, sensor=sensor,
                              progress=lambda done, _total: b.update(done - b.n))
            log = s.path
            print(f"simulated {args.route!r}: {s.scans} scans, {s.distance_m:.0f} m")
        print(f"{'method':40s} {'trans. err %':>12s} {'rot. err deg/km':>16s} {'catastr.':>8s}")
        for label, spec in METHODS.items():
            options = {"phase-correlation": {"size": args.size},
                       "correlative": {"cart_pixels": args.size}}
            config = fusionodom.PipelineConfig(**spec, estimator_options={
                k: v for k, v in options.items() if k in spec["estimators"]})
            agent = PipelineAgent(fusionodom.Pipeline.from_config(config))
            env = gymnasium.make("fusionodom/RadarReplay-v0", logs=[str(log)])
            obs, info = env.reset(options={"start": 0})
            est, gt = [], []
            bar = tqdm(total=len(env.unwrapped.logs[0]), unit="scan", desc=label, leave=False)
            while True:
                obs, reward, terminated, truncated, info = env.step(agent.act(obs, info))
                bar.update(1)
                if "gt_relative" in info:
                    est.append(info["agent_relative"])
                    gt.append(info["gt_relative"])
                if terminated or truncated:
                    break
            bar.close()
            env.close()
            if not gt:
                print(f"{label:40s} (the log has no ground truth)")
                continue
            m = evaluate_relative(np.array(gt), np.array(est))
            print(f"{label:40s} {m.translation_error_pct:12.2f} "
                  f"{m.rotation_error_deg_per_km:16.2f} {m.catastrophic_frames:8d}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
