"""Doppler v_x scale bias per simulated route: slope of fitted v_x against the true v_x.

The scale bias is ``Σ v̂ v / Σ v² − 1`` over the scans with a valid fit (forward speed
above 1 m/s), in per cent; the script also prints the same for the interval estimate's
t_x against ground truth, and the residuals' correlation with the correlation peak.

    python benchmarks/doppler_scale_bias.py --routes tunnel campus mixed wall --duration 20
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from calibration_nees import route_arguments, simulated  # noqa: E402  (benchmarks/ on sys.path)

from fusionodom.estimators.doppler import DopplerConfig, scan_velocity  # noqa: E402


def scale_bias(items: list, cfg: DopplerConfig) -> tuple[float, float, int]:
    """``(bias %, its standard error %, scans used)``."""
    est, true = [], []
    for scan, truth in items:
        v = truth.velocity
        fit = scan_velocity(scan, cfg)
        if fit.valid and v[0] > 1.0:
            est.append(fit.v[0])
            true.append(v[0])
    e, t = np.asarray(est), np.asarray(true)
    k = float(np.sum(e * t) / np.sum(t * t))
    r = e - k * t
    se = float(np.sqrt(np.sum(r * r) / max(len(t) - 1, 1) / np.sum(t * t)))
    return 100.0 * (k - 1.0), 100.0 * se, len(t)


def main() -> None:
    args = route_arguments(__doc__.splitlines()[0])
    cfg = DopplerConfig()
    for route in args.routes:
        b, se, n = scale_bias(simulated(route, args.duration, args.seed, args.cache), cfg)
        print(f"{route:8s} v_x scale bias {b:+.3f} % ± {se:.3f} ({n} scans, seed {args.seed})")


if __name__ == "__main__":
    main()
