"""Options shared by several subcommands, defined once so they read the same everywhere."""

from __future__ import annotations

import argparse

__all__ = [
    "add_step_option",
    "add_max_scans_option",
    "add_progress_option",
    "add_dataset_option",
    "add_strict_option",
    "add_executor_options",
    "executor_from_args",
    "positive_int",
]


def positive_int(text: str) -> int:
    """An argparse type: a positive integer, checked before any work is done."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return value


def add_step_option(p: argparse.ArgumentParser) -> None:
    """``--step K``: a KITTI segment starts every K frames."""
    p.add_argument(
        "--step",
        # Checked here: MetricsConfig would only refuse it after the whole log has run.
        type=positive_int,
        default=1,
        metavar="K",
        help="KITTI metric: start a segment every K frames (default 1, as Masking-by-Moving; "
        "the KITTI devkit uses 10, pyboreas 4 for radar)",
    )


def add_max_scans_option(p: argparse.ArgumentParser) -> None:
    """``--max-scans N``: only the first N scans of the log (checked before any work)."""
    p.add_argument(
        "--max-scans",
        type=positive_int,
        default=None,
        metavar="N",
        help="process only the first N scans (default: all)",
    )


def add_progress_option(p: argparse.ArgumentParser, *, quiet_alias: bool = False) -> None:
    """``--no-progress``: hide progress bars (``args.no_progress``).

    Args:
        p: the subcommand's parser.
        quiet_alias: also accept ``--quiet``, the name ``simulate`` and ``make-splits``
            gave it first.
    """
    names = ("--no-progress", "--quiet") if quiet_alias else ("--no-progress",)
    p.add_argument(*names, dest="no_progress", action="store_true", help="hide progress bars")


def add_dataset_option(p: argparse.ArgumentParser) -> None:
    """``--dataset NAME``: a dataset preset for logs without radar_config.json."""
    from fusionodom.io.datasets import preset_names

    p.add_argument(
        "--dataset",
        choices=preset_names(),
        default=None,
        help="sensor facts of a public dataset (bin size, encoder size, range offset, beta, "
        "byte 10; docs/datasets.md); keys in the log's radar_config.json still win "
        "(default: the log's radar_config.json, else CTS350-X defaults with a WARNING)",
    )


def add_strict_option(p: argparse.ArgumentParser) -> None:
    """``--strict``: a degraded result is a failure (exit status 3)."""
    p.add_argument(
        "--strict",
        action="store_true",
        help="exit with status 3 when the run is degraded (see the WARNING lines), and refuse "
        "a chirp parity the data contradicts before the run (default: warn, exit 0)",
    )


def add_executor_options(p: argparse.ArgumentParser) -> None:
    """``--workers`` and ``--address``: where independent tasks run (local Ray or a cluster)."""
    p.add_argument(
        "--workers", type=positive_int, default=1, metavar="N",
        help="parallel tasks on a local Ray instance with N CPUs; 1 runs everything "
        "in-process without Ray (default 1)",
    )
    p.add_argument(
        "--address", default=None, metavar="ray://HOST:PORT|auto",
        help="send the tasks to an existing Ray cluster instead (its workers must see the "
        "output directory on a shared file system); default: none (local)",
    )


def executor_from_args(args: argparse.Namespace, progress: bool = True):
    """The :class:`fusionodom.benchmark.Executor` that ``--workers`` / ``--address`` describe."""
    from fusionodom.benchmark.executor import Executor

    return Executor(workers=args.workers, address=args.address, progress=progress)
