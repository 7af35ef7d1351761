"""Which estimates a fuser may use, and which of their components are observed."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.core import Estimate
from fusionodom.core.estimate import UNOBSERVED_THRESHOLD

__all__ = ["UNOBSERVED_THRESHOLD", "observed_mask", "usable_estimates"]


def observed_mask(cov: ArrayLike) -> NDArray[np.bool_]:
    """``(3,)`` mask of the components of a ``(3, 3)`` covariance that are observed."""
    return np.diag(np.asarray(cov, dtype=np.float64)) < UNOBSERVED_THRESHOLD


def usable_estimates(
    estimates: Mapping[str, Estimate], names: Iterable[str] | None = None
) -> dict[str, Estimate]:
    """The valid estimates among ``names`` (all given ones when ``None``), sorted by name.

    Missing names and invalid estimates are skipped; sorting makes the result
    independent of the mapping's insertion order.
    """
    keys = sorted(estimates) if names is None else sorted(set(names))
    return {k: estimates[k] for k in keys if k in estimates and estimates[k].valid}
