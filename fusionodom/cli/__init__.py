"""The ``fusionodom`` command line: one entry point with subcommands.

Each subcommand lives in its own module exposing ``register(subparsers)``, which adds
its parser and sets ``func`` to a callable ``(args) -> int``.
"""

from fusionodom.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
