"""Training-free Doppler velocity: radial velocities, robust body-velocity fit, interval."""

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
    "RadialMeasurements",
    "RadialSettings",
    "VelocityFit",
    "fit_body_velocity",
    "integrate_interval",
    "neighbour_pairs",
    "radial_velocities",
]
