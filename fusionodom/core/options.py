"""Typed configs from keyword options, for every component built by name.

Estimators and fusers take their config fields as keyword arguments
(``create_estimator("correlative", cart_pixels=128)``, ``fuser_options`` in a pipeline
config) or a whole config object (``config=KalmanConfig(...)``); both may be combined,
options winning. This turns either into one validated config, with errors that name
the component and list the valid options.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, TypeVar

from fusionodom.errors import ConfigError

__all__ = ["resolve_config"]

C = TypeVar("C")


def resolve_config(cls: type[C], config: C | None, options: Mapping[str, Any], owner: str) -> C:
    """``config`` (or the defaults of ``cls``) with ``options`` applied.

    Args:
        cls: the component's frozen config dataclass.
        config: a whole config object, or ``None`` for the defaults.
        options: keyword overrides, each a field of ``cls``.
        owner: the component, for messages (e.g. ``"fuser 'kalman'"``).

    Raises:
        ConfigError: ``config`` is not a ``cls``, an option is not a field of ``cls``
            (the message lists the valid ones), or an option's value has the wrong type.
    """
    if config is not None and not isinstance(config, cls):
        raise ConfigError(f"{owner} needs a {cls.__name__} as config, got {type(config).__name__}")
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    unknown = sorted(set(options) - set(names))
    if unknown:
        raise ConfigError(
            f"unknown option(s) {unknown} for {owner}; valid options: {', '.join(names)}"
        )
    try:
        if config is None:
            return cls(**options)
        return dataclasses.replace(config, **options) if options else config  # type: ignore[type-var]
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
