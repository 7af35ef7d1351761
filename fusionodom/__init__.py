"""fusionodom: Doppler-aware odometry from FMCW scanning radar.

Importing the package registers the built-in estimators and fusers by name, lazily:
``import fusionodom`` loads neither torch, GTSAM, filterpy, Gymnasium, timm, OpenCV nor
even numpy; each is imported when a component that needs it is first created (or its
name first accessed). The ``fusionodom/RadarReplay-v0`` Gymnasium environment is registered by
``import fusionodom.envs`` — here too when Gymnasium is already imported.
"""

import sys as _sys

import fusionodom.estimators  # noqa: F401  (lazy registration)
import fusionodom.fusers  # noqa: F401  (lazy registration)
from fusionodom.registry import lazy_exports

if "gymnasium" in _sys.modules:  # registering costs nothing once Gymnasium is loaded
    import fusionodom.envs  # noqa: F401

__version__ = "0.1.0"

_LAZY = {
    ".core": ("Estimate", "RadarScan", "ScoreGrid1D", "ScoreGrid2D"),
    ".errors": (
        "ConfigError",
        "EstimateError",
        "EstimatorError",
        "FusionOdomError",
        "LogFormatError",
        "MissingDependencyError",
        "OutputExistsError",
        "RegistryError",
        "ScanOrderError",
        "SimulationError",
    ),
    ".io": ("LogWriter", "RadarConfig", "RadarLog"),
    ".pipeline": ("Pipeline", "PipelineConfig", "PipelineStep", "Trajectory"),
    ".registry": (
        "create_estimator",
        "create_fuser",
        "list_estimators",
        "list_fusers",
        "register_estimator",
        "register_fuser",
    ),
}
__getattr__, __dir__, __all__ = lazy_exports(__name__, _LAZY)
del lazy_exports
