"""Training of the learned estimators (``fusionodom train mask|dave``).

- :mod:`.config`: typed configs and the ``paper`` / ``cpu`` profiles;
- :mod:`.datasets`: torch ``Dataset``s over radar logs, physics-true augmentation;
- :mod:`.tasks`: DAVE-NN and the mask G (trained through the matcher);
- :mod:`.loop`: one loop for CPU, GPU (AMP) and ``torchrun`` (DDP);
- :mod:`.calibrate`: DAVE-NN's distributions calibrated on the validation logs;
- :mod:`.simdata`: randomised simulated training logs.
"""

from fusionodom.train.calibrate import calibrate_checkpoint
from fusionodom.train.config import (
    PROFILES,
    TASKS,
    DaveTrainConfig,
    MaskTrainConfig,
    OptimConfig,
    profile,
)
from fusionodom.train.datasets import DaveScanDataset, MaskPairDataset
from fusionodom.train.loop import FitResult, fit, last_path

__all__ = [
    "PROFILES",
    "TASKS",
    "calibrate_checkpoint",
    "DaveScanDataset",
    "DaveTrainConfig",
    "FitResult",
    "MaskPairDataset",
    "MaskTrainConfig",
    "OptimConfig",
    "fit",
    "last_path",
    "profile",
]
