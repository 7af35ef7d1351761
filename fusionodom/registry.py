"""Name registries for estimators and fusers (after timm's model registry).

Estimators and fusers register themselves with a decorator::

    @register_estimator("correlative")
    class CorrelativeEstimator: ...

and are built by name: ``create_estimator("correlative", cart_pixels=128)``. Keyword
arguments go to the class constructor, which takes its typed config fields
keyword-only.

Built-in components are registered *lazily*, as ``"module:attribute"`` strings
(``ESTIMATORS.register_lazy("dave", "fusionodom.estimators.dave:DaveEstimator")``),
so ``import fusionodom`` lists every name without importing torch, GTSAM or filterpy;
the module is imported the first time the name is looked up. When that module's
decorator then runs, it fills in the lazy entry instead of clashing with it.
:func:`lazy_exports` gives packages the same deferred loading for their public
names (PEP 562 module ``__getattr__``).
"""

from __future__ import annotations

import difflib
import importlib
from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypeVar

from fusionodom.errors import MissingDependencyError, RegistryError

__all__ = [
    "Registry",
    "register_estimator",
    "register_fuser",
    "create_estimator",
    "create_fuser",
    "list_estimators",
    "list_fusers",
    "load_entry",
    "lazy_exports",
    "ESTIMATORS",
    "FUSERS",
]

T = TypeVar("T")

#: The third-party imports whose absence means "install this", not "a bug in fusionodom".
_PIP_NAMES = {
    "cv2": "opencv-python-headless",
    "gtsam": "gtsam",
    "filterpy": "filterpy",
    "gymnasium": "gymnasium",
    "timm": "timm",
    "torch": "torch",
    "scipy": "scipy",
    "matplotlib": "matplotlib",
}


def load_entry(spec: str) -> Any:
    """Import ``"package.module:attribute"`` and return the attribute.

    Raises:
        MissingDependencyError: the module needs a third-party package that is not
            installed (the message names the ``pip install`` that fixes it).
        RegistryError: ``spec`` is malformed or the attribute does not exist.
    """
    module_name, sep, attr = spec.partition(":")
    if not sep or not module_name or not attr:
        raise RegistryError(f"lazy entry {spec!r} must have the form 'package.module:attribute'")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        top = (exc.name or "").split(".")[0]
        if top in _PIP_NAMES:
            raise MissingDependencyError(
                f"{spec} needs the {top!r} package, which is not installed; "
                f"fix: pip install {_PIP_NAMES[top]}"
            ) from exc
        raise
    obj: Any = module
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise RegistryError(
                f"lazy entry {spec!r}: module {module_name} has no attribute {attr!r}; "
                "fix the registration string"
            ) from None
    return obj


def _spec_of(factory: object) -> str:
    return f"{getattr(factory, '__module__', '?')}:{getattr(factory, '__qualname__', '?')}"


class Registry:
    """A mapping from names to factories (usually classes) of one kind of component.

    An entry is either the factory itself or a ``"module:attribute"`` string that is
    imported on first use (:meth:`register_lazy`).
    """

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._entries: dict[str, Callable[..., Any] | str] = {}

    def _check_name(self, name: object) -> None:
        if not isinstance(name, str) or not name:
            raise RegistryError(f"{self.kind} names must be non-empty strings, got {name!r}")

    def register(self, name: str) -> Callable[[T], T]:
        """Decorator registering ``factory`` under ``name``; a name may be used once.

        A lazy entry for ``name`` that points at this very factory is filled in rather
        than reported as a clash (that is how a lazily registered module's own
        decorator runs when it is finally imported).
        """

        def deco(factory: T) -> T:
            self._check_name(name)
            existing = self._entries.get(name)
            if existing is not None and not (
                isinstance(existing, str) and existing == _spec_of(factory)
            ):
                shown = existing if isinstance(existing, str) else _spec_of(existing)
                raise RegistryError(
                    f"{self.kind} {name!r} is already registered (by {shown}); choose another name"
                )
            self._entries[name] = factory  # type: ignore[assignment]
            _set_registered_name(factory, name)
            return factory

        return deco

    def register_lazy(self, name: str, spec: str) -> None:
        """Register ``name`` as ``"module:attribute"``, imported when first looked up."""
        self._check_name(name)
        if ":" not in spec:
            raise RegistryError(
                f"lazy {self.kind} {name!r}: {spec!r} must have the form 'package.module:attribute'"
            )
        existing = self._entries.get(name)
        if existing is not None and existing != spec and _spec_of(existing) != spec:
            shown = existing if isinstance(existing, str) else _spec_of(existing)
            raise RegistryError(
                f"{self.kind} {name!r} is already registered (by {shown}); choose another name"
            )
        if existing is None:
            self._entries[name] = spec

    def register_lazy_table(self, table: Mapping[str, str]) -> None:
        """:meth:`register_lazy` every ``name -> "module:attribute"`` of ``table``."""
        for name, spec in table.items():
            self.register_lazy(name, spec)

    def unregister(self, name: str) -> None:
        """Remove ``name`` (for tests and plug-in reloading)."""
        self._entries.pop(name, None)

    def get(self, name: str) -> Callable[..., Any]:
        """The factory registered as ``name``; unknown names list the close matches."""
        try:
            entry = self._entries[name]
        except (KeyError, TypeError):
            close = difflib.get_close_matches(str(name), self._entries, n=3, cutoff=0.4)
            hint = f" Did you mean {', '.join(map(repr, close))}?" if close else ""
            raise RegistryError(
                f"unknown {self.kind} {name!r}.{hint} Registered: {', '.join(self.names())}"
            ) from None
        if isinstance(entry, str):
            factory = load_entry(entry)
            # The module's own decorator may already have filled the entry in.
            self._entries[name] = factory
            _set_registered_name(factory, name)
            return factory
        return entry

    def create(self, name: str, /, **config: Any) -> Any:
        """Build the component registered as ``name`` with keyword configuration."""
        return self.get(name)(**config)

    def names(self) -> list[str]:
        """Registered names, sorted (lazy entries included, nothing is imported)."""
        return sorted(self._entries)

    def is_loaded(self, name: str) -> bool:
        """Whether ``name``'s factory has been imported (False for an unknown name)."""
        return name in self._entries and not isinstance(self._entries[name], str)

    def __contains__(self, name: object) -> bool:
        return name in self._entries


def _set_registered_name(factory: object, name: str) -> None:
    if isinstance(factory, type):
        try:
            factory.registered_name = name  # type: ignore[attr-defined]
        except (AttributeError, TypeError):  # built-in or slotted types
            pass


def lazy_exports(
    package: str, table: Mapping[str, Sequence[str]], *, eager: Sequence[str] = ()
) -> tuple[Callable[[str], Any], Callable[[], list[str]], list[str]]:
    """A PEP 562 ``(__getattr__, __dir__, __all__)`` triple loading names on first access.

    ``table`` maps a submodule (relative names such as ``".pipeline"`` are resolved
    against ``package``) to the public names it defines; each name is written once, and
    ``__all__`` is every name in ``table`` plus the ``eager`` ones the package defines
    itself. Use in a package's ``__init__``::

        __getattr__, __dir__, __all__ = lazy_exports(__name__, {".pipeline": ("Pipeline",)})
    """
    module = importlib.import_module(package)
    where = {name: sub for sub, names in table.items() for name in names}

    def __getattr__(name: str) -> Any:  # noqa: N807
        try:
            sub = where[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        value = getattr(importlib.import_module(sub, package), name)
        setattr(module, name, value)  # later look-ups skip __getattr__
        return value

    def __dir__() -> list[str]:  # noqa: N807
        return sorted(set(vars(module)) | set(where))

    return __getattr__, __dir__, sorted({*where, *eager})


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
