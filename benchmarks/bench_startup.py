"""Start-up time of the command line: ``fusionodom --help``, ``fusionodom info LOG``.

Each command runs in a fresh interpreter (``python -m fusionodom``, the same code as
the ``fusionodom`` script); the figure is the median wall time over repeats, process
start included. Also reports which heavy modules each command imported.

    python benchmarks/bench_startup.py --log LOG [--repeats 7] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from measure import summarise  # noqa: E402

HEAVY = ("numpy", "torch", "gtsam", "filterpy", "gymnasium", "timm", "cv2", "matplotlib", "scipy")
PROBE = (
    "import runpy, sys, json, contextlib, io\n"
    "sys.argv = ['fusionodom'] + json.loads(sys.argv[1])\n"
    "buf = io.StringIO()\n"
    "with contextlib.redirect_stdout(buf):\n"
    "    try:\n"
    "        runpy.run_module('fusionodom', run_name='__main__')\n"
    "    except SystemExit:\n"
    "        pass\n"
    f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))\n"
)


def time_command(argv: list[str], repeats: int):
    walls, cpus = [], []
    for _ in range(repeats + 1):  # the first run warms the file cache
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "fusionodom", *argv],
                           capture_output=True, text=True)
        walls.append(time.perf_counter() - t0)
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime)
        if r.returncode:
            raise SystemExit(f"fusionodom {' '.join(argv)} failed: {r.stderr}")
    probe = subprocess.run([sys.executable, "-c", PROBE, json.dumps(argv)],
                           capture_output=True, text=True, check=True)
    loaded = json.loads(probe.stdout.strip().splitlines()[-1])
    return summarise(walls[1:], cpus[1:]), loaded


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--log", required=True, help="a log directory for 'fusionodom info'")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    out = {}
    t0 = time.perf_counter()
    for _ in range(3):
        subprocess.run([sys.executable, "-c", "pass"], check=True)
    bare = (time.perf_counter() - t0) / 3
    out["python -c pass"] = {"median_s": bare}
    for label, argv in (("fusionodom --help", ["--help"]),
                        ("fusionodom info LOG", ["info", args.log]),
                        ("fusionodom run --help", ["run", "--help"])):
        t, loaded = time_command(argv, args.repeats)
        out[label] = {**t.to_dict(), "heavy_modules": loaded}
        print(f"{label:24s} median {t.median_s:.3f} s [{t.q1_s:.3f}–{t.q3_s:.3f}], "
              f"cpu {t.cpu_median_s:.3f} s; "
              f"imports {', '.join(loaded) or 'none of ' + '/'.join(HEAVY)}", flush=True)
    print(f"(a bare 'python -c pass' takes {bare:.3f} s here)")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
