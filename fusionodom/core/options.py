"""Typed configs from keyword options, for every component built by name.

Estimators and fusers take their config fields as keyword arguments
(``create_estimator("correlative", cart_pixels=128)``, ``fuser_options`` in a pipeline
config) or a whole config object (``config=KalmanConfig(...)``); both may be combined,
options winning. This turns either into one validated config, with errors that name
the component and list the valid options.

Configs nest (``DopplerConfig.fit`` is a ``FitSettings``). A nested field is overridden
by a mapping of its own fields (``{"fit": {"seed": 1}}``, as a JSON config writes it),
by a dotted key (``{"fit.seed": 1}``), or by a whole settings object; only the named
sub-fields change. :func:`parse_assignment` reads the command-line form
``"fit.seed=1"``.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from typing import Any, TypeVar

from fusionodom.errors import ConfigError

__all__ = ["parse_assignment", "resolve_config"]

C = TypeVar("C")


def parse_assignment(text: str) -> tuple[str, Any]:
    """``"fit.seed=1"`` → ``("fit.seed", 1)``; the value is JSON when it parses, else text.

    Raises:
        ConfigError: no ``=`` or an empty key.
    """
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError(f"option {text!r} must look like KEY=VALUE (e.g. fit.seed=1)")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value.strip()


def _nest(options: Mapping[str, Any], owner: str) -> dict[str, Any]:
    """Dotted keys ``"a.b": v`` → ``{"a": {"b": v}}``, merged with mappings given as ``a``."""
    out: dict[str, Any] = {}
    for key, value in options.items():
        head, dot, rest = str(key).partition(".")
        if not dot:
            if head in out and isinstance(out[head], dict) and isinstance(value, Mapping):
                out[head].update(value)
            else:
                out[head] = dict(value) if isinstance(value, Mapping) else value
            continue
        sub = out.setdefault(head, {})
        if not isinstance(sub, dict):
            raise ConfigError(f"{owner}: option {head!r} given both as a whole and as {key!r}")
        sub[rest] = value
    return out


def resolve_config(cls: type[C], config: C | None, options: Mapping[str, Any], owner: str) -> C:
    """``config`` (or the defaults of ``cls``) with ``options`` applied.

    Args:
        cls: the component's frozen config dataclass.
        config: a whole config object, or ``None`` for the defaults.
        options: keyword overrides, each a field of ``cls``; a field holding a nested
            config dataclass takes a mapping of its fields or dotted keys (module
            docstring).
        owner: the component, for messages (e.g. ``"fuser 'kalman'"``).

    Raises:
        ConfigError: ``config`` is not a ``cls``, an option is not a field of ``cls``
            (the message lists the valid ones), or an option's value has the wrong type.
    """
    if config is not None and not isinstance(config, cls):
        raise ConfigError(f"{owner} needs a {cls.__name__} as config, got {type(config).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    opts = _nest(options, owner)
    unknown = sorted(set(opts) - set(fields))
    if unknown:
        raise ConfigError(
            f"unknown option(s) {unknown} for {owner}; valid options: {', '.join(fields)}"
        )
    for name, value in list(opts.items()):
        current = getattr(config, name) if config is not None else _default(fields[name])
        if isinstance(value, Mapping) and dataclasses.is_dataclass(current):
            opts[name] = resolve_config(type(current), current, value, f"{owner} option {name!r}")
    try:
        if config is None:
            return cls(**opts)
        return dataclasses.replace(config, **opts) if opts else config  # type: ignore[type-var]
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        # A value of the wrong type or shape (e.g. -1 where three numbers are expected)
        # from a JSON config: validation code unpacking it fails before it can name the
        # option, so find the option that fails on its own and say what it should be.
        fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        for name, value in options.items():
            try:
                cls(**{name: value})
            except (TypeError, ValueError):
                f = fields[name]
                default = "" if f.default is dataclasses.MISSING else f", default {f.default!r}"
                raise ConfigError(
                    f"{owner}: option {name} = {value!r} is not a valid {f.type} "
                    f"({exc}{default})"
                ) from exc
            except ConfigError:
                continue
        raise ConfigError(
            f"{owner}: an option has a value of the wrong type ({exc}); "
            f"options given: {dict(options)}"
        ) from exc


def _default(f: dataclasses.Field) -> Any:
    """A field's default value (``None`` when it has none)."""
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None
