"""Are the estimators' covariances calibrated? NEES and 2σ coverage per route and axis.

Simulates each route, runs ``correlative`` and ``doppler`` on every consecutive pair and
scores their (mean, σ) against the true relative pose with
:func:`fusionodom.metrics.calibration` (NEES 1 = calibrated, > 1 over-confident).

    python benchmarks/calibration_nees.py --routes tunnel campus mixed wall --duration 20

``--correlative KEY=VALUE`` (repeatable) scores a non-default matcher, e.g.
``--correlative cart_pixels=512``.
"""

from __future__ import annotations

import argparse
import pickle
import sys
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fusionodom import create_estimator  # noqa: E402
from fusionodom.core.estimate import UNOBSERVED_THRESHOLD  # noqa: E402
from fusionodom.core.options import parse_assignment  # noqa: E402
from fusionodom.estimators.base import estimate_pair  # noqa: E402
from fusionodom.geometry import log as se2_log  # noqa: E402
from fusionodom.metrics import calibration  # noqa: E402
from fusionodom.sim import simulate_route  # noqa: E402


def simulated(route: str, duration: float, seed: int, cache: Path | None) -> list:
    """``(scan, truth)`` per scan of a simulated route, simulated once (cached when asked)."""
    f = None if cache is None else cache / f"sim_{route}_{duration:g}_{seed}.pkl"
    if f is not None and f.exists():
        return pickle.loads(f.read_bytes())
    items = [
        (it.scan, it.truth)
        for it in tqdm(
            simulate_route(route, duration_s=duration, seed=seed), desc=route, leave=False
        )
    ]
    if f is not None:
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_bytes(pickle.dumps(items))
    return items


def route_arguments(description: str, extra=None) -> argparse.Namespace:
    """The routes, duration, seed and cache options these benchmarks share, parsed.

    ``extra(parser)``, when given, adds a benchmark's own options.
    """
    ap = argparse.ArgumentParser(description=description)
    if extra is not None:
        extra(ap)
    ap.add_argument("--routes", nargs="+", default=["tunnel", "campus", "mixed", "wall"])
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--cache", type=Path, default=None, help="keep simulated scans here")
    add_correlative_option(ap)
    return ap.parse_args()


def add_correlative_option(ap: argparse.ArgumentParser) -> None:
    """``--correlative KEY=VALUE``, repeatable: an option of the correlative estimator."""
    ap.add_argument(
        "--correlative", action="append", default=[], type=parse_assignment,
        metavar="KEY=VALUE",
        help="an option of the correlative estimator, repeatable, dotted for nested "
        "settings: cart_pixels=512, covariance_temperature=0.003 (default: none)",
    )  # fmt: skip


def main() -> None:
    args = route_arguments(__doc__.splitlines()[0])
    print("| route | estimator | axis | NEES | inside 2σ | RMS error | median σ | frames |")
    print("|---|---|---|---:|---:|---:|---:|---:|")
    for route in args.routes:
        items = simulated(route, args.duration, args.seed, args.cache)
        for name in ("correlative", "doppler"):
            options = dict(args.correlative) if name == "correlative" else {}
            est = create_estimator(name, **options)
            mu, sd, gt = [], [], []
            for k in range(1, len(items)):
                nxt = items[k + 1][0] if k + 1 < len(items) else None
                e = estimate_pair(est, items[k - 1][0], items[k][0], nxt)
                if e.valid:
                    mu.append(e.mean)
                    sd.append(e.std)
                    rel = items[k][1].relative
                    # θ-blind estimators report the twist v·dt: score them against log(T).
                    gt.append(se2_log(rel) if e.cov[2, 2] >= UNOBSERVED_THRESHOLD else rel)
            cal = calibration(np.array(gt), np.array(mu), np.array(sd))
            for axis, c in cal.items():
                if c.frames:
                    print(
                        f"| {route} | {name} | {axis} | {c.nees:.2f} | {c.within_2sigma:.2f} | "
                        f"{c.rms_error:.4f} | {c.median_sigma:.4f} | {c.frames} |"
                    )


if __name__ == "__main__":
    main()
