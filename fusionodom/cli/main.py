"""Entry point of the ``fusionodom`` command."""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Sequence

from fusionodom.errors import FusionOdomError

__all__ = ["build_parser", "main", "SUBCOMMANDS"]

#: Subcommand modules, in the order ``--help`` lists them. A module that is missing
#: (a feature not built yet) is simply not offered.
SUBCOMMANDS = (
    "fusionodom.cli.info",
    "fusionodom.cli.simulate",
    "fusionodom.cli.splits",
    "fusionodom.cli.run",
    "fusionodom.cli.evaluate",
    "fusionodom.cli.export",
    "fusionodom.cli.demo",
)


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every available subcommand."""
    parser = argparse.ArgumentParser(
        prog="fusionodom",
        description=(
            "Doppler-aware radar odometry from FMCW scanning radar: read Navtech logs, "
            "simulate RDD-like logs, estimate and fuse motion, and score trajectories."
        ),
    )
    parser.add_argument(
        "-v", "--verbose", action="count", default=0, help="more log output (-v: info, -vv: debug)"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMANDS:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue
            raise
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the process exit status."""
    parser = build_parser()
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
