"""Fit the correlative estimator's ``covariance_temperature`` τ_p on a training log.

The translation covariance of the scan matcher is ``τ_p (1 − C*) H⁻¹`` plus the spread of
the volume's local maxima (``fusionodom/estimators/correlative/covariance.py``); τ_p is
the one calibrated constant. This script simulates the training log (never a reporting
or test log), runs the estimator as ``Pipeline.run`` does (with the next scan, so the
default lookahead de-skew applies) once, recomputes the translation covariance from each
estimate's correlation volume (``grids["txy"]``) for every candidate τ_p (the mean does
not depend on it) and prints, per section of the
route (campus, car park, link, tunnel), the t_x NEES ``mean((err/σ)²)`` and the fraction
inside 2σ. Pick the τ_p that puts the feature-rich sections (campus, wall / car park)
inside [0.5, 2]; the tunnel and the open link are not matcher territory.

    python benchmarks/fit_covariance_temperature.py --route mixed --duration 90 --seed 11 \
        --taus 0.001 0.0015 0.002 0.003

``--correlative KEY=VALUE`` fits another matcher (``--correlative cart_pixels=512``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from calibration_nees import add_correlative_option, simulated  # noqa: E402
from fusion_by_section import section_kinds  # noqa: E402

from fusionodom import create_estimator  # noqa: E402
from fusionodom.estimators.base import estimate_pair  # noqa: E402
from fusionodom.estimators.correlative.covariance import translation_covariance  # noqa: E402
from fusionodom.metrics import calibration  # noqa: E402


def section_of_pairs(items: list, route: str, duration: float, seed: int) -> np.ndarray:
    """The section kind of each pair (scan k−1 → k), by the distance travelled at scan k."""
    steps = [float(np.hypot(*t.relative[:2])) for _, t in items[1:]]
    return section_kinds(np.cumsum(steps), route, duration, seed)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--route", default="mixed", help="training route (default mixed)")
    ap.add_argument("--duration", type=float, default=90.0, help="seconds (default 90)")
    ap.add_argument("--seed", type=int, default=11, help="training seed (default 11)")
    ap.add_argument(
        "--taus", type=float, nargs="+", default=[0.001, 0.0015, 0.002, 0.003],
        help="candidate τ_p values (default 0.001 0.0015 0.002 0.003)",
    )  # fmt: skip
    ap.add_argument("--cache", type=Path, default=None, help="keep simulated scans here")
    add_correlative_option(ap)
    args = ap.parse_args()
    items = simulated(args.route, args.duration, args.seed, args.cache)
    kind = section_of_pairs(items, args.route, args.duration, args.seed)
    gt = np.array([t.relative for _, t in items[1:]])
    print("| τ_p | section | frames | t_x NEES | t_x in 2σ | t_x RMS (m) | median σ_x (m) |")
    print("|---:|---|---:|---:|---:|---:|---:|")
    est = create_estimator("correlative", **dict(args.correlative))
    temperature = est.config.matcher.temperature
    mu = np.full((len(items) - 1, 3), np.nan)
    grids: list = [None] * (len(items) - 1)
    for k in tqdm(range(1, len(items)), desc="correlative", leave=False):
        nxt = items[k + 1][0] if k + 1 < len(items) else None
        e = estimate_pair(est, items[k - 1][0], items[k][0], nxt)
        if e.valid:
            mu[k - 1], grids[k - 1] = e.mean, e.grids["txy"]
            g = e.grids["txy"]
            again = translation_covariance(
                g.scores, g.support_x, temperature, est.config.covariance_temperature
            )
            if not np.allclose(again, e.cov[:2, :2], rtol=1e-9, atol=1e-15):
                raise SystemExit("the volume's covariance is not the estimate's: script stale")
    for tau in args.taus:
        sd = np.full_like(mu, np.nan)
        for i, g in enumerate(grids):
            if g is not None:
                cov = translation_covariance(g.scores, g.support_x, temperature, tau)
                sd[i, :2] = np.sqrt(np.diag(cov))
        for sec in dict.fromkeys(kind):
            m = kind == sec
            c = calibration(gt[m], mu[m], sd[m])["tx"]
            print(
                f"| {tau:g} | {sec} | {c.frames} | {c.nees:.2f} | {c.within_2sigma:.2f} | "
                f"{c.rms_error:.4f} | {c.median_sigma:.4f} |"
            )


if __name__ == "__main__":
    main()
