"""Train DAVE-NN for a few minutes on simulated logs and use it in a pipeline.

Simulates small training and validation logs (disjoint seeds; the training sensor is
randomised), trains with the ``cpu`` profile for ``--minutes``, then runs ``dave``
alone on a held-out tunnel log and prints its per-frame t_x error.

    PYTHONPATH=. .venv/bin/python examples/train_dave_quick.py --out /tmp/dave_quick \\
        [--seconds 30] [--minutes 3]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import fusionodom
from fusionodom.train import fit, profile
from fusionodom.train.simdata import write_randomised_logs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="folder for the logs and the checkpoint")
    ap.add_argument("--seconds", type=float, default=30.0, help="length of each log (s)")
    ap.add_argument("--minutes", type=float, default=3.0, help="training budget (min)")
    args = ap.parse_args()
    root = Path(args.out)
    train = write_randomised_logs(root / "train", routes=["tunnel", "campus", "mixed"],
                                  seeds=[1001, 1002, 1003], duration_s=args.seconds, force=True)
    val = write_randomised_logs(root / "val", routes=["tunnel"], seeds=[2001],
                                duration_s=args.seconds, randomise=False, force=True)
    test = write_randomised_logs(root / "test", routes=["tunnel"], seeds=[3001],
                                 duration_s=args.seconds, randomise=False, force=True)[0]
    result = fit(profile("dave", "cpu"), train, val, root / "dave.pt", max_minutes=args.minutes)
    print(f"trained {result.epochs} epoch(s); loss curve: {root / 'dave.loss.png'}")

    pipe = fusionodom.Pipeline(
        estimators={"dave": fusionodom.create_estimator("dave", checkpoint=str(result.best))},
        fuser=fusionodom.create_fuser("none", source="dave"),
    )
    log = fusionodom.RadarLog(test)
    traj = pipe.run(log, progress=False)
    gt = np.array([log.gt_relative(i) for i in range(1, len(log))])
    err = traj.relative[:, 0] - gt[:, 0]  # relative[k - 1]: scan k in scan k − 1's frame
    print(f"dave on held-out {test.name}: t_x RMS {np.sqrt(np.mean(err**2)):.3f} m, "
          f"{int(np.sum(np.abs(err) > 1.0))} of {err.size} frames off by more than 1 m")


if __name__ == "__main__":
    main()
