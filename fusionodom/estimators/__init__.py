"""Motion estimators: the contract and the built-in implementations.

Importing this package registers ``correlative`` (Fourier correlative scan matching)
and ``doppler`` (training-free Doppler velocity).
"""

from fusionodom.estimators.base import Estimator
from fusionodom.estimators.correlative import CorrelativeConfig, CorrelativeEstimator
from fusionodom.estimators.doppler import DopplerConfig, DopplerEstimator

__all__ = [
    "CorrelativeConfig",
    "CorrelativeEstimator",
    "DopplerConfig",
    "DopplerEstimator",
    "Estimator",
]
