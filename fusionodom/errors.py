"""The fusionodom error hierarchy.

Every error a user can cause (a malformed log, a bad option, a missing optional
package) is raised as a subclass of :class:`FusionOdomError`, with a message that
names the file or option involved and says how to fix it. Library code never uses
``assert`` for input checks.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable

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

    The one check behind the many "must be positive" options (sensor, fusers,
    environment): a ``bool`` is not a number here, and ``integer=True`` asks for an
    integer (``int`` or a numpy integer).

    Args:
        what: the option as the message names it, e.g. ``"sensor option num_bins"``.
        value: the value to check.
        integer: require an integer type (not a float that happens to be whole).

    Raises:
        ConfigError: naming ``what``, the kind of number it must be and ``value``.
    """
    kind_of = numbers.Integral if integer else numbers.Real  # numpy scalars included
    ok = isinstance(value, kind_of) and not isinstance(value, bool)
    if not (ok and math.isfinite(value) and value > 0):  # type: ignore[arg-type]
        kind = "a positive integer" if integer else "a positive finite number"
        raise ConfigError(f"{what} must be {kind}, got {value!r}")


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
