"""``fusionodom make-splits``: simulated train / validation / test logs."""

from __future__ import annotations

import argparse
from pathlib import Path

from tqdm import tqdm

from fusionodom.cli.fields import FieldOption, add_field_options, field_help, field_values
from fusionodom.cli.options import add_executor_options, add_progress_option, executor_from_args
from fusionodom.cli.simulate import add_sensor_arguments, sensor_from_args
from fusionodom.errors import ConfigError
from fusionodom.sim import num_scans
from fusionodom.sim.splits import MANIFEST, SplitRecipe, SplitSpec, make_splits, plan_splits

__all__ = ["recipe_from_args", "add_arguments"]


_SEED_OPTIONS = (FieldOption(field="seed_base", flag="--seed-base", metavar="N"),)


def _minutes_option(split: str) -> FieldOption:
    """``--<split>-minutes``: :attr:`SplitSpec.minutes` of one split."""
    return FieldOption(
        field="minutes",
        flag=f"--{split}-minutes",
        metavar="MIN",
        dest=f"{split}_minutes",
        help_prefix=f"{split} split: ",
    )


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Fill the ``make-splits`` subcommand's parser: description, options, ``func``."""
    d = SplitRecipe()
    p.description = (
        "Write a simulated data set for the learned estimators: OUT/train, OUT/val and "
        "OUT/test hold one log per (route, seed), seeds disjoint across splits "
        "(seed base + 1000/2000/3000 + i), routes cycled from each split's mix "
        f"(train: {', '.join(d.train.routes)}; val: {', '.join(d.val.routes)}; "
        f"test: {', '.join(d.test.routes)}), and OUT/{MANIFEST} lists them."
    )
    p.add_argument("--out", required=True, metavar="DIR", help="root directory of the data set")
    for spec in d.splits:
        add_field_options(p, SplitSpec, [_minutes_option(spec.name)], defaults=spec)
    log_defaults = ", ".join(f"{s.name} {s.log_seconds:g} s" for s in d.splits)
    p.add_argument(
        "--log-seconds",
        type=float,
        default=None,
        metavar="S",
        help=f"{field_help(SplitSpec, 'log_seconds')}, for every split "
        f"(default: each split's own, {log_defaults})",
    )
    add_field_options(p, SplitRecipe, _SEED_OPTIONS)
    p.add_argument("--force", action="store_true", help="replace logs that already exist")
    p.add_argument("--resume", action="store_true", help="keep logs that are already complete")
    p.add_argument("--dry-run", action="store_true", help="print the plan, write nothing")
    add_progress_option(p, quiet_alias=True)
    add_sensor_arguments(p)
    add_executor_options(p)
    p.set_defaults(func=_run)


def recipe_from_args(args: argparse.Namespace) -> SplitRecipe:
    """The :class:`SplitRecipe` that ``make-splits``' parsed options describe."""
    d = SplitRecipe()

    def spec(base: SplitSpec) -> SplitSpec:
        secs = base.log_seconds if args.log_seconds is None else args.log_seconds
        (minutes,) = field_values(args, [_minutes_option(base.name)]).values()
        return SplitSpec(name=base.name, routes=base.routes, minutes=minutes, log_seconds=secs)

    return SplitRecipe(
        train=spec(d.train),
        val=spec(d.val),
        test=spec(d.test),
        **field_values(args, _SEED_OPTIONS),
    )


def _run(args: argparse.Namespace) -> int:
    recipe = recipe_from_args(args)
    sensor = sensor_from_args(args)
    plan = plan_splits(recipe)
    total = sum(num_scans(p.duration_s, sensor) for p in plan)
    out = Path(args.out)
    blocker = next((q for q in (out, *out.parents) if q.exists()), None)
    if blocker is not None and not blocker.is_dir():
        # Checked before the first log is simulated, not when the first PNG is written.
        raise ConfigError(f"--out {out}: {blocker} is a file, not a directory; choose another")
    if args.dry_run:
        for p in plan:
            print(f"{p.path:28s} route {p.route:7s} seed {p.seed:5d} {p.duration_s:7.1f} s")
        print(f"{len(plan)} logs, {total} scans of {sensor.num_azimuths} x {sensor.num_bins}")
        return 0
    done_before = {}
    executor = executor_from_args(args, progress=not args.no_progress)
    parallel = executor.uses_ray and (
        lambda todo: _write_many(executor, todo, sensor, force=args.force or args.resume)
    )
    with tqdm(
        total=total, unit="scan", desc="make-splits", disable=args.no_progress or bool(parallel)
    ) as bar:

        def progress(item, done: int, _n: int) -> None:
            bar.update(done - done_before.get(item.path, 0))
            done_before[item.path] = done
            bar.set_postfix_str(item.path, refresh=False)

        entries = make_splits(
            args.out,
            recipe=recipe,
            sensor=sensor,
            force=args.force,
            resume=args.resume,
            progress=progress,
            write_many=parallel or None,
        )
    by_split = {s.name: sum(1 for e in entries if e["split"] == s.name) for s in recipe.splits}
    print(
        f"wrote {len(entries)} logs ({', '.join(f'{k} {v}' for k, v in by_split.items())}) "
        f"under {args.out}; manifest {args.out}/{MANIFEST}"
    )
    return 0


def _write_many(executor, todo, sensor, *, force: bool) -> None:
    """Simulate the logs ``[(PlannedLog, path), ...]`` as parallel tasks."""
    from fusionodom.benchmark.plan import simulate_calls

    logs = [(p.route, p.seed, p.duration_s, path) for p, path in todo]
    executor.map(simulate_calls(logs, sensor, force=force), desc="make-splits")
