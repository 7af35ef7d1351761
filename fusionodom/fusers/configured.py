"""The skeleton every built-in fuser shares: a typed config, its inputs, reset.

A fuser subclasses :class:`ConfiguredFuser`, sets ``name`` and ``config_class`` and
writes ``update`` (and ``reset`` when it keeps state). The option checks several
configs share (estimator lists, white-acceleration noise) are written here once.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any, ClassVar, Generic, TypeVar

import numpy as np

from fusionodom.core import Estimate
from fusionodom.core.options import resolve_config
from fusionodom.errors import ConfigError

__all__ = ["ConfiguredFuser", "accel_noise_option", "estimator_names_option"]

C = TypeVar("C")


def estimator_names_option(value: str | Iterable[str] | None) -> tuple[str, ...] | None:
    """An ``estimators`` option as a tuple of names (one name may be given as a string)."""
    if value is None:
        return None
    return (value,) if isinstance(value, str) else tuple(value)


def accel_noise_option(value: Iterable[float], owner: str) -> tuple[float, float, float]:
    """``(σ_ax, σ_ay, σ_α)``, the white-acceleration spectral densities' square roots.

    Raises:
        ConfigError: not three positive finite numbers (the message names ``owner``).
    """
    # A non-iterable (accel_noise: 5 in a JSON config) raises TypeError here, which
    # resolve_config turns into a ConfigError naming the option and its value.
    acc = tuple(float(v) for v in value)
    if len(acc) != 3 or not all(np.isfinite(v) and v > 0 for v in acc):
        raise ConfigError(
            f"{owner} option accel_noise must be three positive numbers "
            f"(sigma_ax, sigma_ay, sigma_alpha), got {value!r}"
        )
    return acc  # type: ignore[return-value]


class ConfiguredFuser(Generic[C]):
    """A fuser built from a frozen config dataclass (see :class:`~.base.Fuser`).

    Subclasses set ``name`` (the registry name) and ``config_class``; the constructor
    takes a whole config, its fields as keywords, or both (keywords win).

    Args:
        config: a ``config_class`` instance; ``None`` for the defaults.
        **options: fields of ``config_class``.

    """

    name: ClassVar[str]
    config_class: ClassVar[type]

    def __init__(self, *, config: C | None = None, **options: Any) -> None:
        self.config: C = resolve_config(self.config_class, config, options, f"fuser {self.name!r}")
        self.reset()

    @property
    def inputs(self) -> tuple[str, ...]:
        """Estimator names this fuser needs; empty: it uses whatever valid estimates come."""
        return tuple(getattr(self.config, "estimators", None) or ())

    def reset(self) -> None:
        """Forget all state; nothing to forget for a stateless fuser."""

    def update(self, estimates: Mapping[str, Estimate], dt: float) -> Estimate:
        """Fuse one step's estimates (subclasses implement this)."""
        raise NotImplementedError
