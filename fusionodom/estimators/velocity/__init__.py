"""Training-free Doppler velocity: radial velocities, robust body-velocity fit, interval."""

from fusionodom.estimators.velocity.calibration import (
    LinearFit,
    linear_correction,
    speed_scale,
)
from fusionodom.estimators.velocity.fit import FitSettings, VelocityFit, fit_body_velocity
from fusionodom.estimators.velocity.interval import IntervalMotion, integrate_interval
from fusionodom.estimators.velocity.radial import (
    RadialMeasurements,
    RadialSettings,
    neighbour_pairs,
    radial_velocities,
)

__all__ = [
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
