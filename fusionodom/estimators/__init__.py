"""Motion estimators: the contract and the built-in implementations.

Importing this package registers ``correlative`` (Fourier correlative scan matching).
"""

from fusionodom.estimators.base import Estimator
from fusionodom.estimators.correlative import CorrelativeConfig, CorrelativeEstimator

__all__ = ["CorrelativeConfig", "CorrelativeEstimator", "Estimator"]
