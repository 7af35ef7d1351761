"""``fusionodom benchmark``: the paper's comparison over seeds, resumable, on Ray."""

from __future__ import annotations

import argparse
import shlex
import sys

from fusionodom.benchmark import PROFILES, benchmark_profile, run_benchmark
from fusionodom.benchmark.aggregate import METRICS
from fusionodom.benchmark.report import markdown_table
from fusionodom.cli.options import (
    add_executor_options,
    add_progress_option,
    add_step_option,
    executor_from_args,
    positive_int,
)
from fusionodom.cli.simulate import add_sensor_arguments, sensor_from_args

__all__ = ["add_arguments"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Fill the ``benchmark`` subcommand's parser: description, options, ``func``."""
    p.description = (
        "Make train/val/test splits per seed (or take --logs-*), train the four masks "
        "and DAVE-NN per seed, score every row on the test logs, and write "
        "OUT/results.md, OUT/results.json and OUT/figures/ with mean ± std over "
        "seeds. Every task (a log, a training, a scored log) is stored under "
        "OUT/tasks/ keyed by a hash of its full configuration: --resume reuses "
        "finished tasks and never mixes two configurations."
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--profile", choices=PROFILES, default="cpu",
                   help="sizes: cpu (2 CPU cores, about an hour for 3 seeds) or paper (the "
                   "paper's networks and splits, for GPUs); default cpu")
    p.add_argument("--seeds", type=positive_int, default=3, metavar="N",
                   help="replicates, each with its own data and training seed (default 3)")
    add_executor_options(p)
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted benchmark in DIR (finished tasks are kept)")
    p.add_argument("--train-minutes", type=float, default=None, metavar="M",
                   help="wall-clock budget of each training, on top of the profile's epochs "
                   "(cpu: 3 per mask, 16 for DAVE-NN; paper: 50); default: none")
    p.add_argument("--train-steps", type=positive_int, default=None, metavar="N",
                   help="optimiser-step budget of each training (default: none)")
    p.add_argument("--no-learned", action="store_true",
                   help="score the training-free rows only (raw, doppler, their fusions)")
    p.add_argument("--logs-train", nargs="+", default=(), metavar="DIR",
                   help="your own training logs instead of simulated ones (with gt/); "
                   "default: none, simulated")
    p.add_argument("--logs-val", nargs="+", default=(), metavar="DIR",
                   help="your own validation logs (other drives than the test logs); default: none")
    p.add_argument("--logs-test", nargs="+", default=(), metavar="DIR",
                   help="your own test logs (never trained or tuned on); default: none, simulated")
    _add_split_options(p)
    p.add_argument("--dry-run", action="store_true",
                   help="print the tasks (and which are done in DIR already), run nothing")
    add_sensor_arguments(p)
    add_step_option(p)
    add_progress_option(p)
    p.set_defaults(func=_run)


#: The simulated splits, with the word their option's help uses.
_SPLIT_WORDS = {"train": "training", "val": "validation", "test": "test"}


def _add_split_options(p: argparse.ArgumentParser) -> None:
    """``--<split>-log-minutes`` and ``--log-seconds``, the defaults read from each profile."""
    recipes = {name: benchmark_profile(name).recipe for name in PROFILES}
    s = p.add_argument_group("simulated splits (per seed; default: the profile's)")
    for split, word in _SPLIT_WORDS.items():
        defaults = ", ".join(f"{n} {getattr(r, split).minutes:g}" for n, r in recipes.items())
        s.add_argument(f"--{split}-log-minutes", type=float, default=None, metavar="MIN",
                       help=f"minutes of {word} logs (default: {defaults})")
    seconds = [
        f"{n} " + "/".join(f"{getattr(r, split).log_seconds:g}" for split in _SPLIT_WORDS) + " s"
        for n, r in recipes.items()
    ]
    seconds[0] += " for " + "/".join(_SPLIT_WORDS)
    s.add_argument("--log-seconds", type=float, default=None, metavar="S",
                   help=f"length of every simulated log (default: {', '.join(seconds)})")


def _config(args: argparse.Namespace):
    import dataclasses

    from fusionodom.benchmark.config import BenchmarkConfig

    changes = {}
    base = benchmark_profile(args.profile)
    recipe = base.recipe
    split_changes = {name: getattr(args, f"{name}_log_minutes") for name in _SPLIT_WORDS}
    new = {}
    for name, minutes in split_changes.items():
        spec = getattr(recipe, name)
        kw = {}
        if minutes is not None:
            kw["minutes"] = minutes
        if args.log_seconds is not None:
            kw["log_seconds"] = args.log_seconds
        new[name] = dataclasses.replace(spec, **kw) if kw else spec
    changes["recipe"] = dataclasses.replace(recipe, **new)
    changes["sensor"] = sensor_from_args(args)
    if args.train_minutes is not None:
        changes["train_minutes"] = args.train_minutes
    if args.train_steps is not None:
        changes["train_steps"] = args.train_steps
    return BenchmarkConfig(**{
        **{f.name: getattr(base, f.name) for f in dataclasses.fields(base)},
        **changes,
        "seeds": args.seeds,
        "learned": not args.no_learned,
        "train_logs": tuple(args.logs_train),
        "val_logs": tuple(args.logs_val),
        "test_logs": tuple(args.logs_test),
        "step": args.step,
    })


def _dry_run(config, out: str) -> int:
    from collections import Counter

    from fusionodom.benchmark import TaskGraph, TaskStore, plan_benchmark
    from fusionodom.benchmark.adopt import find_donors

    plan = plan_benchmark(config)
    graph, store = TaskGraph(plan.roots), TaskStore(out)
    donors = find_donors(graph, store)  # "from": answered by a finished task's rows
    for t in graph:
        state = "done" if store.done(t.key) else "from" if t.key in donors else "todo"
        extra = f"  (rows of {donors[t.key]})" if t.key in donors else ""
        print(f"{state}  {t.key}  {t.label}{extra}")
    kinds = Counter(t.kind for t in graph)
    done = sum(store.done(t.key) for t in graph)
    print(f"{len(graph)} tasks ({', '.join(f'{k} {v}' for k, v in kinds.items())}), "
          f"{done} done in {out}, {len(donors)} from finished tasks' rows; "
          f"{len(plan.rows)} rows")
    return 0


def _run(args: argparse.Namespace) -> int:
    config = _config(args)
    if args.dry_run:
        return _dry_run(config, args.out)
    outcome = run_benchmark(
        config,
        args.out,
        executor=executor_from_args(args, progress=not args.no_progress),
        resume=args.resume,
        command="fusionodom " + shlex.join(sys.argv[1:]),
    )
    s = outcome.summary
    print(markdown_table(outcome.table))
    print(
        f"{len(s.executed)} tasks run, {len(s.reused)} reused, {s.wall_s / 60:.1f} min "
        f"({s.backend}); {outcome.results_md}, {outcome.results_json}"
    )
    for w in outcome.warnings:
        print(w, file=sys.stderr)
    missing = [r.name for r in outcome.table if r.stats[METRICS[0]].mean is None]
    if missing:
        print(f"WARNING: no translational error for {', '.join(missing)}", file=sys.stderr)
    return 0
