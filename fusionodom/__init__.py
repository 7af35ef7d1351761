"""fusionodom: Doppler-aware odometry from FMCW scanning radar.

Importing the package registers the built-in estimators and fusers and the
``fusionodom/RadarReplay-v0`` Gymnasium environment.
"""

import fusionodom.envs  # noqa: F401  (registers fusionodom/RadarReplay-v0)
import fusionodom.estimators  # noqa: F401  (registration)
import fusionodom.fusers  # noqa: F401  (registration)
from fusionodom.core import Estimate, RadarScan, ScoreGrid1D, ScoreGrid2D
from fusionodom.errors import (
    ConfigError,
    EstimateError,
    EstimatorError,
    FusionOdomError,
    LogFormatError,
    MissingDependencyError,
    OutputExistsError,
    RegistryError,
    ScanOrderError,
    SimulationError,
)
from fusionodom.io import LogWriter, RadarConfig, RadarLog
from fusionodom.pipeline import Pipeline, PipelineConfig, PipelineStep, Trajectory  # noqa: E402
from fusionodom.registry import (
    create_estimator,
    create_fuser,
    list_estimators,
    list_fusers,
    register_estimator,
    register_fuser,
)

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "Estimate",
    "EstimateError",
    "EstimatorError",
    "FusionOdomError",
    "LogFormatError",
    "LogWriter",
    "MissingDependencyError",
    "OutputExistsError",
    "Pipeline",
    "PipelineConfig",
    "PipelineStep",
    "RadarConfig",
    "RadarLog",
    "RadarScan",
    "RegistryError",
    "ScoreGrid1D",
    "ScoreGrid2D",
    "ScanOrderError",
    "SimulationError",
    "Trajectory",
    "create_estimator",
    "create_fuser",
    "list_estimators",
    "list_fusers",
    "register_estimator",
    "register_fuser",
]
