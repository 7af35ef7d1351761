"""``fusionodom demo``: the main job — simulate, run every method, print Table II."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from fusionodom.cli.options import add_progress_option, add_step_option
from fusionodom.errors import OutputExistsError
from fusionodom.io import RadarLog
from fusionodom.pipeline import PipelineConfig, ground_truth_trajectory
from fusionodom.pipeline.comparison import MethodResult, compare, format_table
from fusionodom.viz.plots import plot_forward_signal, plot_trajectories

__all__ = ["add_arguments", "DEMO_METHODS"]

_MARKER = ".fusionodom-demo"

#: The rows of the demo's table: the paper's baselines and the three fusers. The
#: paper's ``raw`` matcher is Doppler-free: it de-skews with the previous estimate. The
#: ``correlative`` default de-skews each scan with that scan's own Doppler velocity, so
#: its row is labelled as using Doppler.
DEMO_METHODS = {
    "raw scan matching (Doppler-free, paper)": PipelineConfig(
        estimators=("correlative",),
        fuser="none",
        fuser_options={"source": "correlative"},
        estimator_options={"correlative": {"deskew": {"velocity_source": "previous"}}},
    ),
    "raw scan matching (Doppler de-skew)": PipelineConfig(
        estimators=("correlative",), fuser="none", fuser_options={"source": "correlative"}
    ),
    "doppler alone": PipelineConfig(
        estimators=("doppler",), fuser="none", fuser_options={"source": "doppler"}
    ),
    "fused: softmax (paper)": PipelineConfig(
        estimators=("correlative", "doppler"), fuser="softmax"
    ),
    "fused: kalman": PipelineConfig(estimators=("correlative", "doppler"), fuser="kalman"),
    "fused: pose-graph": PipelineConfig(estimators=("correlative", "doppler"), fuser="pose-graph"),
}


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Fill the ``demo`` subcommand's parser: description, options, ``func``."""
    p.description = (
        "The main job: simulate a short 'mixed' route (a feature-rich campus, a "
        "tree tunnel where scan matching fails, a wall), run raw correlative scan "
        "matching, the Doppler velocity estimator alone and the softmax, kalman and "
        "pose-graph fusers, print a table of KITTI metrics (one row per method, as "
        "the paper's Table II) and write plots. No training, no download."
    )
    p.add_argument(
        "--out",
        default="demo_out",
        metavar="DIR",
        help="output directory (default demo_out); the simulated log goes to DIR/log",
    )
    p.add_argument(
        "--route",
        default="mixed",
        metavar="ROUTE",
        help="simulated route: wall, tunnel, campus or mixed (default mixed)",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=90.0,
        metavar="SECONDS",
        help="length of the simulated log (default 90 s = 360 scans: campus, tunnel, wall)",
    )
    p.add_argument("--seed", type=int, default=0, metavar="N", help="simulation seed (default 0)")
    p.add_argument(
        "--log",
        default=None,
        metavar="LOG_DIR",
        help="use this existing log instead of simulating one (default: simulate one)",
    )
    add_step_option(p)
    add_progress_option(p)
    p.add_argument(
        "--force", action="store_true", help="replace an earlier demo's output (default: refuse)"
    )
    p.set_defaults(func=_run)


def _prepare_out(out: Path, force: bool = False) -> None:
    # The demo only ever replaces what an earlier demo wrote, and only with --force.
    if out.exists() and any(out.iterdir()) and not (out / _MARKER).exists():
        raise OutputExistsError(
            f"{out} exists and was not written by `fusionodom demo`; choose another --out"
        )
    if (out / _MARKER).exists() and not force:
        raise OutputExistsError(f"{out} holds an earlier demo; pass --force to replace it")
    out.mkdir(parents=True, exist_ok=True)
    (out / _MARKER).write_text("written by fusionodom demo; safe to delete\n")


def _simulate(args: argparse.Namespace, out: Path) -> Path:
    from tqdm.auto import tqdm

    from fusionodom.sim.sensor import SensorConfig
    from fusionodom.sim.simulate import num_scans, write_log

    sensor = SensorConfig()
    total = num_scans(args.duration, sensor)
    bar = tqdm(
        total=total,
        unit="scan",
        desc=f"simulating {args.route}",
        disable=args.no_progress,
        leave=False,
    )

    def tick(done: int, _total: int) -> None:
        bar.update(done - bar.n)

    try:
        write_log(
            out / "log",
            route=args.route,
            duration_s=args.duration,
            seed=args.seed,
            sensor=sensor,
            force=True,
            progress=tick,
        )
    finally:
        bar.close()
    return out / "log"


def _plots(out: Path, log: RadarLog, results: list[MethodResult]) -> list[Path]:
    gt = ground_truth_trajectory(log)
    files = [
        plot_trajectories(
            out / "trajectory.png",
            [r.trajectory for r in results],
            gt,
            title="Trajectories: simulated log, seen from above",
        )
    ]
    by_name = {r.name: r.trajectory for r in results}
    t = results[0].trajectory.times_s[1:]
    sig = {}
    for name, label in (("raw scan matching (Doppler-free, paper)", "correlative, Doppler-free"),
                        ("raw scan matching (Doppler de-skew)", "correlative, Doppler de-skew")):
        if name in by_name:
            sig[label] = by_name[name].relative[:, 0]
    if "doppler alone" in by_name:
        sig["doppler (velocity)"] = by_name["doppler alone"].relative[:, 0]
    for r in results:
        if r.name.startswith("fused"):
            sig[r.name] = r.trajectory.relative[:, 0]
    files.append(
        plot_forward_signal(
            out / "forward_signal.png",
            t,
            sig,
            None if gt is None else gt.relative[:, 0],
            title="Forward motion per frame (paper Fig. 4/5)",
        )
    )
    return files


def _run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    _prepare_out(out, args.force)
    t0 = time.perf_counter()
    log_dir = Path(args.log) if args.log else _simulate(args, out)
    t_sim = time.perf_counter() - t0
    log = RadarLog(log_dir)
    results = compare(log, DEMO_METHODS, progress=not args.no_progress, step=args.step)
    t_all = time.perf_counter() - t0
    table = format_table(results)
    gt = ground_truth_trajectory(log)
    gt_len = gt.path_length_m if gt is not None else float("nan")
    header = (
        f"log {log_dir}: {len(log)} scans, {gt_len:.0f} m of ground truth "
        f"(simulated in {t_sim:.0f} s; total {t_all:.0f} s)"
    )
    print(header)
    print(table)
    (out / "table.txt").write_text(header + "\n" + table + "\n")
    record = {
        "log": str(log_dir),
        "scans": len(log),
        "command": _command(args),
        "methods": {r.name: {"config": r.config.to_dict(), "metrics": r.metrics} for r in results},
        "wall_s": round(t_all, 1),
    }
    (out / "results.json").write_text(json.dumps(record, indent=2, default=_json_default) + "\n")
    for r in results:
        r.trajectory.to_csv(out / f"odometry_{r.name.replace(':', '').replace(' ', '_')}.csv")
    for f in _plots(out, log, results):
        print(f"wrote {f}")
    return 0


def _command(args: argparse.Namespace) -> str:
    """The command line that reproduces this run."""
    if args.log:
        src = f"--log {args.log}"
    else:
        src = f"--route {args.route} --duration {args.duration:g} --seed {args.seed}"
    return f"fusionodom demo {src} --step {args.step}"


def _json_default(v: object) -> object:
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    raise TypeError(f"not JSON serialisable: {type(v)}")
