"""The subcommand table: only the chosen subcommand's module is imported."""

import argparse

from fusionodom.cli.main import SUBCOMMANDS, build_parser


def _choices(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def _help_lines(parser: argparse.ArgumentParser) -> dict[str, str]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {c.dest: c.help for c in action._choices_actions}


def test_table_help_matches_each_modules_own_help():
    full = _help_lines(build_parser())
    assert full == {e.name: e.help for e in SUBCOMMANDS if e.name in full}
    assert set(full) >= {"info", "run", "simulate"}


def test_one_command_parser_is_full_and_the_rest_are_listed():
    parser = build_parser("info")
    choices = _choices(parser)
    assert set(choices) == set(_choices(build_parser()))
    args = parser.parse_args(["info", "some/log", "--json"])
    assert args.json is True and callable(args.func)
    assert _help_lines(parser) == _help_lines(build_parser())
