"""Options shared by several subcommands, defined once so they read the same everywhere."""

from __future__ import annotations

import argparse

__all__ = ["add_step_option", "add_progress_option"]


def _positive_int(text: str) -> int:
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
        type=_positive_int,
        default=1,
        metavar="K",
        help="KITTI metric: start a segment every K frames (default 1, as Masking-by-Moving; "
        "the KITTI devkit uses 10, pyboreas 4 for radar)",
    )


def add_progress_option(p: argparse.ArgumentParser) -> None:
    """``--no-progress``: hide progress bars."""
    p.add_argument("--no-progress", action="store_true", help="hide progress bars")
