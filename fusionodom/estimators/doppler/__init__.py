"""The training-free ``doppler`` estimator: radial velocities, robust body-velocity fit, interval.

:mod:`.estimator` is the registered ``doppler`` estimator over the pure functions of
the other modules.
"""

from fusionodom.estimators.doppler.calibration import (
    LinearFit,
    linear_correction,
    speed_scale,
)
from fusionodom.estimators.doppler.estimator import (
    DopplerConfig,
    DopplerEstimator,
    scan_velocity,
)
from fusionodom.estimators.doppler.fit import FitSettings, VelocityFit, fit_body_velocity
from fusionodom.estimators.doppler.interval import IntervalMotion, integrate_interval
from fusionodom.estimators.doppler.radial import (
    RadialMeasurements,
    RadialSettings,
    neighbour_pairs,
    radial_velocities,
)

__all__ = [
    "DopplerConfig",
    "DopplerEstimator",
    "scan_velocity",
    "FitSettings",
    "IntervalMotion",
    "LinearFit",
    "RadialMeasurements",
    "RadialSettings",
    "VelocityFit",
    "fit_body_velocity",
    "integrate_interval",
    "linear_correction",
    "neighbour_pairs",
    "radial_velocities",
    "speed_scale",
]
