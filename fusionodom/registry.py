"""Name registries for estimators and fusers (after timm's model registry).

Estimators and fusers register themselves with a decorator::

    @register_estimator("correlative")
    class CorrelativeEstimator: ...

and are built by name: ``create_estimator("correlative", cart_pixels=128)``. Keyword
arguments go to the class constructor, which takes its typed config fields
keyword-only. Registration happens when :mod:`fusionodom` is imported.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from typing import Any, TypeVar

from fusionodom.errors import RegistryError

__all__ = [
    "Registry",
    "register_estimator",
    "register_fuser",
    "create_estimator",
    "create_fuser",
    "list_estimators",
    "list_fusers",
    "ESTIMATORS",
    "FUSERS",
]

T = TypeVar("T")


class Registry:
    """A mapping from names to factories (usually classes) of one kind of component."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._entries: dict[str, Callable[..., Any]] = {}

    def register(self, name: str) -> Callable[[T], T]:
        """Decorator registering ``factory`` under ``name``; a name may be used once."""

        def deco(factory: T) -> T:
            if not isinstance(name, str) or not name:
                raise RegistryError(f"{self.kind} names must be non-empty strings, got {name!r}")
            if name in self._entries:
                raise RegistryError(
                    f"{self.kind} {name!r} is already registered (by "
                    f"{getattr(self._entries[name], '__qualname__', self._entries[name])}); "
                    "choose another name"
                )
            self._entries[name] = factory  # type: ignore[assignment]
            if isinstance(factory, type):
                try:
                    factory.registered_name = name  # type: ignore[attr-defined]
                except (AttributeError, TypeError):  # built-in or slotted types
                    pass
            return factory

        return deco

    def unregister(self, name: str) -> None:
        """Remove ``name`` (for tests and plug-in reloading)."""
        self._entries.pop(name, None)

    def get(self, name: str) -> Callable[..., Any]:
        """The factory registered as ``name``; unknown names list the close matches."""
        try:
            return self._entries[name]
        except KeyError:
            close = difflib.get_close_matches(str(name), self._entries, n=3, cutoff=0.4)
            hint = f" Did you mean {', '.join(map(repr, close))}?" if close else ""
            raise RegistryError(
                f"unknown {self.kind} {name!r}.{hint} Registered: {', '.join(self.names())}"
            ) from None

    def create(self, name: str, /, **config: Any) -> Any:
        """Build the component registered as ``name`` with keyword configuration."""
        return self.get(name)(**config)

    def names(self) -> list[str]:
        """Registered names, sorted."""
        return sorted(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries


ESTIMATORS = Registry("estimator")
FUSERS = Registry("fuser")


def register_estimator(name: str) -> Callable[[T], T]:
    """Register an estimator class under ``name``."""
    return ESTIMATORS.register(name)


def register_fuser(name: str) -> Callable[[T], T]:
    """Register a fuser class under ``name``."""
    return FUSERS.register(name)


def create_estimator(name: str, /, **config: Any) -> Any:
    """Build the estimator registered as ``name``."""
    return ESTIMATORS.create(name, **config)


def create_fuser(name: str, /, **config: Any) -> Any:
    """Build the fuser registered as ``name``."""
    return FUSERS.create(name, **config)


def list_estimators() -> list[str]:
    """Names of the registered estimators."""
    return ESTIMATORS.names()


def list_fusers() -> list[str]:
    """Names of the registered fusers."""
    return FUSERS.names()
