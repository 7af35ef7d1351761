"""Entry point of the ``fusionodom`` command.

Subcommands are a table of ``name -> module`` entries (:data:`SUBCOMMANDS`); the
table makes each subcommand's parser (name and ``--help`` line, written only there)
and the module's ``add_arguments(parser)`` fills it: description, options and
``func``, a callable ``(args) -> int``. Only the module of the subcommand being run
is imported, so ``fusionodom --help`` and ``fusionodom info LOG`` start without
loading torch, GTSAM or matplotlib. To add a subcommand, write a module with
``add_arguments`` and add one :class:`Subcommand` row.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import logging
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass

from fusionodom.errors import FusionOdomError

__all__ = ["Subcommand", "SUBCOMMANDS", "add_subcommand", "build_parser", "main"]


@dataclass(frozen=True)
class Subcommand:
    """One row of the subcommand table.

    Attributes:
        name: what the user types (``fusionodom NAME``).
        module: the module whose ``add_arguments(parser)`` fills the parser.
        help: the one-line summary ``fusionodom --help`` lists (and the
            subcommand's own ``--help`` starts with, when it has no description).
    """

    name: str
    module: str
    help: str


#: Subcommands, in the order ``--help`` lists them. A module that is missing (a
#: feature not built yet) is simply not offered.
SUBCOMMANDS: tuple[Subcommand, ...] = (
    Subcommand("info", "fusionodom.cli.info", "print what a radar log holds"),
    Subcommand(
        "simulate",
        "fusionodom.cli.simulate",
        "write a simulated Doppler radar log (wall, tunnel, campus, mixed)",
    ),
    Subcommand(
        "make-splits",
        "fusionodom.cli.splits",
        "simulate train/val/test logs from disjoint seeds and route mixes",
    ),
    Subcommand("run", "fusionodom.cli.run", "estimate odometry for one radar log"),
    Subcommand("train", "fusionodom.cli.train", "train DAVE-NN or the masking network G"),
    Subcommand(
        "evaluate",
        "fusionodom.cli.evaluate",
        "KITTI metrics of an odometry file against ground truth",
    ),
    Subcommand(
        "calibrate",
        "fusionodom.cli.calibrate",
        "fit the Doppler constant beta (and a linear velocity correction) from a log with "
        "ground truth",
    ),
    Subcommand(
        "export",
        "fusionodom.cli.export",
        "write an odometry CSV as a TUM, KITTI or Oxford trajectory file",
    ),
    Subcommand(
        "benchmark",
        "fusionodom.cli.benchmark",
        "the paper's Table II over seeds: splits, training, evaluation, table, figures",
    ),
    Subcommand(
        "demo",
        "fusionodom.cli.demo",
        "simulate an RDD-like log and compare scan matching, Doppler and the fusers",
    ),
)


def _available(entry: Subcommand) -> bool:
    try:
        return importlib.util.find_spec(entry.module) is not None
    except ModuleNotFoundError:
        return False


def add_subcommand(
    sub: argparse._SubParsersAction, entry: Subcommand, *, full: bool = True
) -> argparse.ArgumentParser:
    """Add ``entry``'s parser to ``sub``; ``full`` imports its module to fill it.

    Without ``full`` the parser has only the name and help line (``fusionodom --help``
    lists every subcommand without importing any of them).
    """
    p = sub.add_parser(entry.name, help=entry.help, description=entry.help)
    if full:
        importlib.import_module(entry.module).add_arguments(p)
    return p


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The top-level parser.

    Args:
        command: build only this subcommand's full parser (importing its module) and
            list the others by name and help line; ``None`` builds every subcommand
            fully.
    """
    parser = argparse.ArgumentParser(
        prog="fusionodom",
        description=(
            "Doppler-aware radar odometry from FMCW scanning radar: read Navtech logs, "
            "simulate RDD-like logs, estimate and fuse motion, and score trajectories. "
            "'fusionodom COMMAND --help' explains each command's options."
        ),
    )
    parser.add_argument(
        "-v", "--verbose", action="count", default=0, help="more log output (-v: info, -vv: debug)"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for entry in SUBCOMMANDS:
        if not _available(entry):
            continue
        add_subcommand(sub, entry, full=command is None or entry.name == command)
    return parser


def _command_of(argv: Sequence[str]) -> str:
    """The subcommand named in ``argv`` (the first non-option word), or ``""``."""
    for word in argv:
        if word == "--":
            break
        if not word.startswith("-"):
            return word
    return ""


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the process exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(_command_of(argv))
    args = parser.parse_args(argv)
    level = logging.WARNING - 10 * min(args.verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except FusionOdomError as exc:
        print(f"fusionodom {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (e.g. `| head`): stop quietly, as Unix tools do.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except OSError as exc:
        # A file system refusal (disk full, permissions) is the user's to fix, not a bug.
        where = f" {exc.filename}" if exc.filename else ""
        print(f"fusionodom {args.command}: error:{where} {exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
