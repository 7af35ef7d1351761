"""Building an estimator's typed config from keyword arguments.

Estimators are created by name with keyword options
(``create_estimator("correlative", cart_pixels=128)``); each option is a field of the
estimator's frozen config dataclass. This turns ``config`` and/or keyword overrides into
one validated config, naming unknown options and listing the valid ones.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

from fusionodom.errors import ConfigError

__all__ = ["resolve_config"]

C = TypeVar("C")


def resolve_config(cls: type[C], config: C | None, overrides: dict[str, Any], owner: str) -> C:
    """``config`` (or the defaults of ``cls``) with ``overrides`` applied.

    Raises:
        ConfigError: ``config`` is not a ``cls``, an override is not a field of ``cls``,
            or an override's value has the wrong type.
    """
    if config is not None and not isinstance(config, cls):
        raise ConfigError(f"{owner}: config must be a {cls.__name__}, got {type(config).__name__}")
    names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise ConfigError(
            f"{owner}: unknown option(s) {', '.join(unknown)}; valid options are "
            f"{', '.join(sorted(names))}"
        )
    try:
        if config is None:
            return cls(**overrides)
        return dataclasses.replace(config, **overrides) if overrides else config  # type: ignore[type-var]
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        # A value of the wrong type (e.g. a number where a pair is expected) from a JSON
        # config: validation code unpacking it fails before it can name the option.
        raise ConfigError(
            f"{owner}: an option has a value of the wrong type ({exc}); "
            f"options given: {dict(overrides)}"
        ) from exc
