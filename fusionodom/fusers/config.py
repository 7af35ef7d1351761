"""Building a fuser's typed config from keyword options, with errors that say what to fix."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, TypeVar

from fusionodom.errors import ConfigError

__all__ = ["build_config"]

C = TypeVar("C")


def build_config(cls: type[C], config: C | None, options: Mapping[str, Any], fuser: str) -> C:
    """Return ``config`` with ``options`` applied, or ``cls(**options)`` without a config.

    Fusers take their config fields as keyword arguments (``create_fuser("kalman",
    gate_probability=0.999)``, ``fuser_options`` in a pipeline config) or a whole config
    object (``config=KalmanConfig(...)``); both may be combined, options winning.

    Raises:
        ConfigError: an option that is not a field of ``cls`` (the message lists the
            valid ones), an option value of the wrong type, or a config object of the
            wrong type.

    """
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    unknown = sorted(set(options) - set(names))
    if unknown:
        raise ConfigError(
            f"unknown option(s) {unknown} for fuser {fuser!r}; valid options: {', '.join(names)}"
        )
    if config is not None and not isinstance(config, cls):
        raise ConfigError(
            f"fuser {fuser!r} needs a {cls.__name__} as config, got {type(config).__name__}"
        )
    try:
        if config is None:
            return cls(**options)
        return dataclasses.replace(config, **options)  # type: ignore[type-var]
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        # A value of the wrong type (e.g. a number where a tuple is expected) from a
        # JSON config: validation code unpacking it fails before it can name the option.
        raise ConfigError(
            f"fuser {fuser!r}: an option has a value of the wrong type ({exc}); "
            f"options given: {dict(options)}"
        ) from exc
