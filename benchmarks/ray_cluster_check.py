"""The benchmark's ``--address`` path against a real, separately started Ray cluster.

Starts nothing itself: start a cluster first (here, one node on this machine), then
compare a tiny benchmark sent to it with the same benchmark run in-process::

    ray start --head --num-cpus 2 --include-dashboard=false --disable-usage-stats
    python benchmarks/ray_cluster_check.py --address auto            # the Ray driver API
    python benchmarks/ray_cluster_check.py --address ray://127.0.0.1:10001   # Ray Client
    ray stop

Prints whether the rows are equal (they must be: the tasks are deterministic and keyed
by their configuration) and exits 1 when they are not. The tiny configuration is the
one of ``tests/test_benchmark.py`` (training-free rows, one seed, 3 s logs).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_benchmark import tiny_config  # noqa: E402

from fusionodom.benchmark import run_benchmark  # noqa: E402
from fusionodom.benchmark.executor import Executor  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--address", required=True, help="auto or ray://HOST:PORT")
    args = ap.parse_args()
    cfg = tiny_config(learned=False, seeds=1)
    with tempfile.TemporaryDirectory() as tmp:
        local = run_benchmark(cfg, Path(tmp) / "in-process",
                              executor=Executor(threads=1, progress=False))
        remote = run_benchmark(cfg, Path(tmp) / "cluster",
                               executor=Executor(address=args.address, progress=False))
    a = [r.to_dict() for r in local.table]
    b = [r.to_dict() for r in remote.table]
    print(f"{len(b)} rows from the cluster at {args.address}; equal to in-process: {a == b}")
    return 0 if a == b else 1


if __name__ == "__main__":
    raise SystemExit(main())
