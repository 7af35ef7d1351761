"""Which estimates a fuser may use, which components they observe, chord or twist.

A *chord* is the relative pose's translation, the straight segment from one scan to
the next (what a scan matcher measures). A *twist* translation is ``ρ = v · dt``, a
body velocity times the interval, integrated without turning (what a Doppler
velocity estimator measures): on an arc of angle θ the chord is ``V(θ) ρ``
(:func:`fusionodom.geometry.exp`), not ``ρ``. An estimator declares the latter with
``info["translation"] = "twist"``; fusers must then not treat it as a chord.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.core import Estimate
from fusionodom.core.estimate import UNOBSERVED_THRESHOLD

__all__ = ["TWIST", "UNOBSERVED_THRESHOLD", "is_twist", "observed_mask", "usable_estimates"]

#: ``info["translation"]`` of an estimate whose translation is a twist ``ρ = v · dt``.
TWIST = "twist"


def is_twist(estimate: Estimate) -> bool:
    """Whether ``estimate``'s translation is a twist (``v · dt``), not a chord (module doc)."""
    return estimate.info.get("translation") == TWIST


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
