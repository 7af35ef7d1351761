"""The fusionodom error hierarchy.

Every error a user can cause (a malformed log, a bad option, a missing optional
package) is raised as a subclass of :class:`FusionOdomError`, with a message that
names the file or option involved and says how to fix it. Library code never uses
``assert`` for input checks.

The checks of settings live here too, at the bottom of the layers: a settings field
declares what it accepts with :func:`setting` (``n: int = setting(20, at_least=3,
integer=True)``), and :class:`CheckedSettings` checks every such field with one
message format, so each setting's allowed range is written once, next to its default.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
from collections.abc import Iterable
from typing import Any, ClassVar

__all__ = [
    "FusionOdomError",
    "LogFormatError",
    "ConfigError",
    "MissingDependencyError",
    "RegistryError",
    "OutputExistsError",
    "EstimatorError",
    "SimulationError",
    "ScanOrderError",
    "EstimateError",
    "check_choice",
    "check_positive",
    "Allowed",
    "setting",
    "CheckedSettings",
]


class FusionOdomError(Exception):
    """Base class of every error fusionodom raises on purpose."""


class LogFormatError(FusionOdomError, ValueError):
    """A radar log, scan file or ground-truth file does not have the expected format."""


class ConfigError(FusionOdomError, ValueError):
    """A configuration value or option is invalid."""


class MissingDependencyError(FusionOdomError, ImportError):
    """An optional dependency needed for the requested feature is not installed."""


class RegistryError(FusionOdomError, KeyError):
    """An estimator or fuser name is unknown, or registered twice."""

    def __str__(self) -> str:  # KeyError quotes its message; keep it readable.
        return str(self.args[0]) if self.args else ""


class OutputExistsError(FusionOdomError, FileExistsError):
    """An output path already holds data that would be overwritten."""


class EstimatorError(FusionOdomError, RuntimeError):
    """An estimator was given input it cannot process."""


class SimulationError(FusionOdomError, ValueError):
    """The simulator was asked for something it cannot produce."""


class ScanOrderError(ConfigError, EstimatorError):
    """Scans (or a step's ``dt``) are not in strictly increasing time order.

    One rule for every consumer of a scan stream (pipeline, estimators, fusers): a scan
    whose timestamp is not later than the previous one's is a caller error, raised
    through :func:`fusionodom.core.order.check_scan_order` / ``check_dt``. It is both a
    :class:`ConfigError` and an :class:`EstimatorError` because the pipeline raised the
    first and the fusers the second before the rule was unified; either ``except``
    clause still catches it.
    """


class EstimateError(EstimatorError, ValueError):
    """An :class:`~fusionodom.core.Estimate` was built with a malformed mean or covariance.

    That is a bug in the estimator or fuser that built it (wrong shape, NaN, a
    covariance that is not positive definite), not a user setting.
    """


def check_positive(what: str, value: object, *, integer: bool = False) -> None:
    """Raise :class:`ConfigError` unless ``value`` is a finite number above zero.

    The rule of a settings field declared ``setting(x, above=0)`` (:class:`Allowed`),
    for a bare value (a function argument): a ``bool`` is not a number here, and
    ``integer=True`` asks for an integer (``int`` or a numpy integer).

    Args:
        what: the option as the message names it, e.g. ``"sensor option num_bins"``.
        value: the value to check.
        integer: require an integer type (not a float that happens to be whole).

    Raises:
        ConfigError: naming ``what``, the kind of number it must be and ``value``.
    """
    Allowed(above=0, integer=integer).check(what, value)


def check_choice(what: str, value: object, choices: Iterable[object]) -> None:
    """Raise :class:`ConfigError` unless ``value`` is one of ``choices``.

    The one check behind the many options that take a name from a fixed list (a
    fuser's ``profile``, a sensor's ``chirp``, a training ``task``, …), so that every
    such refusal reads the same and lists what is allowed.

    Args:
        what: the option as the message names it, e.g. ``"softmax fuser option
            resample"``.
        value: the value to check; anything that is not equal to a choice (an
            unhashable value or an array included) is refused.
        choices: the allowed values, in the order the message lists them.

    Raises:
        ConfigError: ``"<what> must be one of: a, b, c (got 'x')"``.
    """
    allowed = tuple(choices)
    try:
        ok = value in allowed
    except (TypeError, ValueError):  # e.g. an array compared with a string: no truth value
        ok = False
    if not ok:
        listed = ", ".join(str(c) for c in allowed) or "(none)"
        raise ConfigError(f"{what} must be one of: {listed} (got {value!r})")


def _number(x: float) -> str:
    """``x`` as a bound in a message: ``3`` rather than ``3.0``."""
    return str(int(x)) if float(x).is_integer() else str(x)


@dataclasses.dataclass(frozen=True)
class Allowed:
    """What one setting accepts: a range of finite numbers, or one of a few choices.

    Attributes:
        at_least, above: lower bound, included or excluded (at most one of the two).
        at_most, below: upper bound, included or excluded (at most one of the two).
        integer: an integer type is required (``int`` or a numpy integer; never a
            ``bool``, nor a float that happens to be whole).
        optional: ``None`` is accepted too (the setting is then derived or off).
        choices: the allowed values (instead of a range), checked by
            :func:`check_choice`.
        note: said after a range in the message and the help, e.g. ``"0: off"``.
    """

    at_least: float | None = None
    above: float | None = None
    at_most: float | None = None
    below: float | None = None
    integer: bool = False
    optional: bool = False
    choices: tuple[object, ...] | None = None
    note: str = ""

    def __post_init__(self) -> None:
        if self.choices is not None:  # any iterable (a mapping's keys): kept as a tuple
            object.__setattr__(self, "choices", tuple(self.choices))
        if self.at_least is not None and self.above is not None:
            raise TypeError("give at_least or above, not both")
        if self.at_most is not None and self.below is not None:
            raise TypeError("give at_most or below, not both")

    def describe(self) -> str:
        """The accepted values in words, e.g. ``"a finite number in [0, 1)"``."""
        low = self.at_least if self.above is None else self.above
        high = self.at_most if self.below is None else self.below
        kind = "an integer" if self.integer else "a finite number"
        if self.above == 0 and high is None:
            text = "a positive integer" if self.integer else "a positive finite number"
        elif low is not None and high is not None:
            opening = "[" if self.above is None else "("
            closing = "]" if self.below is None else ")"
            text = f"{kind} in {opening}{_number(low)}, {_number(high)}{closing}"
        elif low is not None:
            text = f"{kind} {'>=' if self.above is None else '>'} {_number(low)}"
        elif high is not None:
            text = f"{kind} {'<=' if self.below is None else '<'} {_number(high)}"
        else:
            text = kind
        if self.optional:
            text += " or None"
        return f"{text} ({self.note})" if self.note else text

    def accepts(self, value: object) -> bool:
        """Whether ``value`` is in the range (for a range; see :meth:`check`)."""
        if value is None:
            return self.optional
        kind_of = numbers.Integral if self.integer else numbers.Real  # numpy scalars too
        if isinstance(value, bool) or not isinstance(value, kind_of):
            return False
        v = float(value)  # type: ignore[arg-type]
        return (
            math.isfinite(v)
            and (self.at_least is None or v >= self.at_least)
            and (self.above is None or v > self.above)
            and (self.at_most is None or v <= self.at_most)
            and (self.below is None or v < self.below)
        )

    def check(self, what: str, value: object) -> None:
        """Raise :class:`ConfigError` naming ``what``, the allowed values and ``value``."""
        if self.choices is not None:
            if not (value is None and self.optional):
                check_choice(what, value, self.choices)
        elif not self.accepts(value):
            raise ConfigError(f"{what} must be {self.describe()}, got {value!r}")


def setting(default: Any, **allowed: Any) -> Any:
    """A dataclass field with a default and the values it accepts (see :class:`Allowed`).

    ``ransac_iterations: int = setting(100, above=0, integer=True)`` reads "100, a
    positive integer"; :class:`CheckedSettings` checks it when an instance is made.
    """
    return dataclasses.field(default=default, metadata={"allowed": Allowed(**allowed)})


@functools.cache
def _allowed_fields(cls: type) -> tuple[tuple[str, Allowed], ...]:
    return tuple(
        (f.name, f.metadata["allowed"])
        for f in dataclasses.fields(cls)
        if "allowed" in f.metadata
    )


class CheckedSettings:
    """Base of settings dataclasses whose fields say what they accept with :func:`setting`.

    Its ``__post_init__`` checks every such field, so a refusal always reads
    ``"<Class>.<field> must be <allowed values>, got <value>"``. A class with checks
    that relate fields (``min_range_m < max_range_m``) or convert values overrides
    ``__post_init__`` and calls ``super().__post_init__()`` first.

    Attributes:
        option_label: how messages name the settings instead of the class, e.g.
            ``"sensor option"`` (``"sensor option num_bins must be …"``).
    """

    option_label: ClassVar[str] = ""

    def __post_init__(self) -> None:
        cls = type(self)
        for name, allowed in _allowed_fields(cls):
            what = f"{cls.option_label} {name}" if cls.option_label else f"{cls.__name__}.{name}"
            allowed.check(what, getattr(self, name))
