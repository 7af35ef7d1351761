"""The fuser contract."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol, runtime_checkable

from fusionodom.core import Estimate

__all__ = ["Fuser"]


@runtime_checkable
class Fuser(Protocol):
    """Combines the estimators' estimates of one step into one estimate.

    ``update(estimates, dt)`` takes the estimates of the current step keyed by
    estimator name and the time since the previous scan (s). Missing or invalid
    estimates are skipped; with nothing valid the fuser returns an invalid estimate
    (the pipeline then coasts on its motion prior). Stateful fusers (Kalman, pose
    graph) keep their state between calls until :meth:`reset`. A ``dt`` that is not
    positive breaks the one time-order rule: raise ``ScanOrderError`` through
    :func:`fusionodom.core.order.check_dt`.
    """

    name: str

    @property
    def inputs(self) -> tuple[str, ...]:
        """Names of the estimators whose estimates this fuser reads (empty: any)."""
        ...

    def reset(self) -> None:
        """Forget all state (start of a new sequence)."""
        ...

    def update(self, estimates: Mapping[str, Estimate], dt: float) -> Estimate:
        """Fuse one step's estimates."""
        ...
