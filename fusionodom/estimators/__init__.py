"""Motion estimators: the contract and the built-in implementations.

Importing this package registers ``correlative`` (Fourier correlative scan matching,
optionally with a learned mask), ``doppler`` (training-free Doppler velocity) and
``dave`` (DAVE-NN, learned motion from one Doppler scan; needs a checkpoint) as lazy
registry entries: their
modules (and torch) are imported when an estimator is first created or one of the
names below is first accessed.
"""

from fusionodom.registry import ESTIMATORS, lazy_exports

#: Built-in estimators: registry name -> "module:class".
BUILTIN_ESTIMATORS = {
    "correlative": "fusionodom.estimators.correlative.estimator:CorrelativeEstimator",
    "doppler": "fusionodom.estimators.doppler.estimator:DopplerEstimator",
    "dave": "fusionodom.estimators.dave:DaveEstimator",
}
ESTIMATORS.register_lazy_table(BUILTIN_ESTIMATORS)

_LAZY = {
    ".base": ("Estimator",),
    ".correlative": ("CorrelativeConfig", "CorrelativeEstimator"),
    ".dave": ("DaveConfig", "DaveEstimator"),
    ".doppler": ("DopplerConfig", "DopplerEstimator"),
}
__getattr__, __dir__, __all__ = lazy_exports(__name__, _LAZY, eager=("BUILTIN_ESTIMATORS",))
