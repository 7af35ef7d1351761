"""Command-line options generated from config dataclasses: each setting described once.

An option's type and default come from the dataclass field, its help text from the
field's entry in the class docstring (Google style, ``name: description`` under
``Attributes:`` or any other heading), so the CLI cannot drift from the library:
changing a default or a description in the dataclass changes ``--help`` too.
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import re
import typing
from collections.abc import Sequence
from typing import Any

__all__ = ["FieldOption", "add_field_options", "field_docs", "field_help", "field_values"]

_ENTRY = re.compile(r"^(\s+)(\w+): (.*)$")


def field_docs(cls: type) -> dict[str, str]:
    """The docstring description of each field of dataclass ``cls`` (one line each).

    Continuation lines (indented deeper than the entry) are joined to it.
    """
    names = {f.name for f in dataclasses.fields(cls)}
    out: dict[str, str] = {}
    current: str | None = None
    indent = 0
    for line in inspect.cleandoc(cls.__doc__ or "").splitlines():
        m = _ENTRY.match(line)
        if m and m.group(2) in names:
            current, indent = m.group(2), len(m.group(1))
            out[current] = m.group(3).strip()
        elif current and line.strip() and len(line) - len(line.lstrip()) > indent:
            out[current] += " " + line.strip()
        else:
            current = None
    return out


@dataclasses.dataclass(frozen=True, kw_only=True)
class FieldOption:
    """How one dataclass field appears on the command line.

    Attributes:
        field: the dataclass field's name (also the ``argparse`` destination).
        flag: the option, e.g. ``"--bin-size"``.
        metavar: the value's placeholder in ``--help``.
        choices: the allowed values, when there are few.
        dest: the ``argparse`` destination, when several options set fields of the
            same name (default: ``field``).
        help_prefix: put before the field's description (e.g. which split it sets).
    """

    field: str
    flag: str
    metavar: str
    choices: Sequence[str] | None = None
    dest: str | None = None
    help_prefix: str = ""


def add_field_options(
    group: argparse.ArgumentParser | argparse._ArgumentGroup,
    cls: type,
    options: Sequence[FieldOption],
    *,
    defaults: object | None = None,
) -> None:
    """Add one option per entry of ``options``, typed and documented by ``cls``.

    Args:
        group: the parser or argument group to add them to.
        cls: the dataclass whose fields the options set.
        options: which fields, under which flags.
        defaults: an instance whose values are the defaults (``cls()`` when ``None``).
    """
    docs = field_docs(cls)
    hints = typing.get_type_hints(cls)
    allowed = {f.name: f.metadata["allowed"] for f in dataclasses.fields(cls)
               if "allowed" in f.metadata}
    base = cls() if defaults is None else defaults
    for opt in options:
        default = getattr(base, opt.field)
        kind = hints[opt.field]
        shown = f"{default:g}" if isinstance(default, float) else str(default)
        if opt.field in allowed and allowed[opt.field].choices is None:
            # The range the class checks (errors.setting), said where it is declared.
            shown = f"{shown}; {allowed[opt.field].describe()}"
        group.add_argument(
            opt.flag,
            dest=opt.dest or opt.field,
            type=kind if kind in (int, float) else str,
            default=default,
            metavar=opt.metavar,
            choices=opt.choices,
            help=f"{opt.help_prefix}{field_help(cls, opt.field, docs)} (default {shown})",
        )


def field_values(args: argparse.Namespace, options: Sequence[FieldOption]) -> dict[str, Any]:
    """The parsed values of ``options``, by field name (keyword arguments for the class)."""
    return {opt.field: getattr(args, opt.dest or opt.field) for opt in options}


def field_help(cls: type, name: str, docs: dict[str, str] | None = None) -> str:
    """The docstring description of field ``name`` of ``cls`` as plain help text."""
    text = (docs if docs is not None else field_docs(cls))[name]
    return text.rstrip(".").replace("``", "")
