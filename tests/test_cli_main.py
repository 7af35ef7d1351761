"""The subcommand table: only the chosen subcommand's module is imported."""

import argparse

from fusionodom.cli.main import SUBCOMMANDS, build_parser


def _choices(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def _help_lines(parser: argparse.ArgumentParser) -> dict[str, str]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {c.dest: c.help for c in action._choices_actions}


def _funcs(parser: argparse.ArgumentParser) -> list[object]:
    """``func`` of ``parser``, else of each of its own subcommands (``train dave``)."""
    if parser.get_default("func") is not None or not any(
        isinstance(a, argparse._SubParsersAction) for a in parser._actions
    ):
        return [parser.get_default("func")]
    return [c.get_default("func") for c in _choices(parser).values()]


def test_each_module_fills_the_parser_the_table_makes():
    parsers = _choices(build_parser())
    assert set(parsers) >= {"info", "run", "simulate", "demo", "export"}
    assert _help_lines(build_parser()) == {e.name: e.help for e in SUBCOMMANDS if e.name in parsers}
    for e in SUBCOMMANDS:
        if e.name in parsers:
            p = parsers[e.name]
            assert p.prog == f"fusionodom {e.name}"
            # The module's own description replaces the table's one-line default.
            assert len(p.description) > len(e.help), e.name
            assert all(callable(f) for f in _funcs(p)), e.name


def test_one_command_parser_is_full_and_the_rest_are_listed():
    parser = build_parser("info")
    choices = _choices(parser)
    assert set(choices) == set(_choices(build_parser()))
    args = parser.parse_args(["info", "some/log", "--json"])
    assert args.json is True and callable(args.func)
    assert _help_lines(parser) == _help_lines(build_parser())


def test_every_command_with_progress_bars_takes_no_progress():
    # One name for one option: --no-progress everywhere; simulate and make-splits
    # still take their first name, --quiet.
    base = {
        "simulate": ["simulate", "--route", "wall", "--duration", "1", "--out", "x"],
        "make-splits": ["make-splits", "--out", "x"],
        "run": ["run", "log", "--out", "x"],
        "calibrate": ["calibrate", "log", "--out", "x.json"],
        "demo": ["demo"],
    }
    for name, argv in base.items():
        parser = build_parser(name)
        assert parser.parse_args(argv).no_progress is False, name
        assert parser.parse_args([*argv, "--no-progress"]).no_progress is True, name
    for name in ("simulate", "make-splits"):
        assert build_parser(name).parse_args([*base[name], "--quiet"]).no_progress is True
