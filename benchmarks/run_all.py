"""``make bench``: every benchmark at its real size, one after the other.

Each benchmark reports medians (and, where it compares methods, ratios measured side
by side in the same run). Timings depend on the machine and on what else runs on it;
compare numbers only within one run.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent
BENCHMARKS = (
    ("simulator (scans/s at 400 x 3600, PNG writing included)", ["bench_sim.py"]),
    ("estimators (Fourier vs Masking-by-Moving, Doppler on 400 x 3600)", ["bench_estimators.py"]),
    ("fusers (ms per update) and KITTI evaluation", ["bench_fusers.py"]),
    ("estimator accuracy (synthetic and simulated routes)",
     ["accuracy_estimators.py", "--sim", "tunnel", "campus", "mixed", "wall"]),
)


def main() -> int:
    """Run every benchmark; returns non-zero if one failed."""
    failed = []
    for title, cmd in BENCHMARKS:
        print(f"\n=== {title}: python benchmarks/{' '.join(cmd)}", flush=True)
        rc = subprocess.call([sys.executable, str(HERE / cmd[0]), *cmd[1:]])
        if rc:
            failed.append(cmd[0])
    if failed:
        print(f"\nfailed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
