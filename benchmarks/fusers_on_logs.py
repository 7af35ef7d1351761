"""The fusers side by side on logs, each estimator computed once per log.

For every log: ``correlative`` + ``doppler`` (with the options of ``fusionodom
benchmark --profile cpu``'s scan-matching rows by default, ``--default-options`` for
the estimators' own defaults) under each fuser, KITTI error and catastrophic frames,
and for ``kalman`` in how many frames an estimate was set aside in a conflict
(``fuser_conflict_<name>``) and how often the filter re-initialised. The fusers see
the very same estimates (:func:`fusionodom.pipeline.comparison.compare`), so the rows
differ by the fuser alone. Use training or validation logs, never test logs, when the
numbers guide a change.

    python benchmarks/fusers_on_logs.py [LABEL=]LOG ... [--fusers softmax kalman pose-graph]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fusionodom.benchmark.config import benchmark_profile  # noqa: E402
from fusionodom.io import RadarLog  # noqa: E402
from fusionodom.pipeline.comparison import compare  # noqa: E402
from fusionodom.pipeline.config import PipelineConfig  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("logs", nargs="+",
                    help="log directories with ground truth, each optionally LABEL=DIR")
    ap.add_argument("--fusers", nargs="+", default=["softmax", "kalman", "pose-graph"],
                    help="fusers to compare (default: softmax kalman pose-graph)")
    ap.add_argument("--default-options", action="store_true",
                    help="the estimators' defaults instead of the benchmark's cpu "
                         "scan-matching options (128 px, de-skew with the previous estimate)")
    args = ap.parse_args()
    opts = {} if args.default_options else dict(benchmark_profile("cpu").estimator_options)
    print("| log | fuser | trans. err % | rot. err °/km | catastrophic | frames "
          "| kalman: frames with a conflict (estimator set aside) | re-initialisations |")
    print("|---|---|---:|---:|---:|---:|---|---:|")
    for item in args.logs:
        label, _, path = item.rpartition("=")
        label = label or Path(path).name
        methods = {
            f: PipelineConfig(estimators=("correlative", "doppler"), fuser=f,
                              estimator_options=opts)
            for f in args.fusers
        }
        for r in compare(RadarLog(path), methods, progress=False):
            m = r.metrics or {}
            conflicts = {
                k[len("conflict_"):]: sum(1 for i in r.fuser_info if i.get(k) == 1.0)
                for k in sorted({k for i in r.fuser_info for k in i})
                if k.startswith("conflict_")
            }
            reinit = sum(1 for i in r.fuser_info if i.get("reinitialised") == 1.0)
            kal = r.config.fuser == "kalman"
            conf = ", ".join(f"{k} {n}" for k, n in conflicts.items()) if kal else ""
            print(f"| {label} "
                  f"| {r.name} | {m.get('translation_error_pct', float('nan')):.2f} "
                  f"| {m.get('rotation_error_deg_per_km', float('nan')):.2f} "
                  f"| {m.get('catastrophic_frames', '')} | {m.get('frames', '')} "
                  f"| {conf} | {reinit if kal else ''} |", flush=True)


if __name__ == "__main__":
    main()
