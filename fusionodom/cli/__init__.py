"""The ``fusionodom`` command line: one entry point with subcommands.

Each subcommand lives in its own module exposing ``add_arguments(parser)``, which
fills the parser :data:`fusionodom.cli.main.SUBCOMMANDS` makes for it (description,
options) and sets ``func`` to a callable ``(args) -> int``.
"""

from fusionodom.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
