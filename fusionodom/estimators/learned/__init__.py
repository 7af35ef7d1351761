"""Building blocks of the learned estimators: timm backbones, G, DAVE-NN, checkpoints.

The estimators themselves are :mod:`fusionodom.estimators.dave` (``dave``) and the mask
option of :mod:`fusionodom.estimators.correlative`; their training lives in
:mod:`fusionodom.train`.
"""

from fusionodom.estimators.learned.calibration import (
    AxisCalibration,
    DaveCalibration,
    fit_dave_calibration,
)
from fusionodom.estimators.learned.checkpoint import (
    load_checkpoint,
    load_weights,
    save_checkpoint,
)
from fusionodom.estimators.learned.dave_input import DAVE_INPUTS, DaveInputConfig, dave_input
from fusionodom.estimators.learned.dave_net import (
    AXES,
    DaveNet,
    DaveNetConfig,
    dave_from_checkpoint,
    load_dave,
)
from fusionodom.estimators.learned.device import DEVICES, resolve_device
from fusionodom.estimators.learned.mask_net import MaskNet, MaskNetConfig, mask_from_checkpoint

__all__ = [
    "AXES",
    "AxisCalibration",
    "DaveCalibration",
    "DAVE_INPUTS",
    "DEVICES",
    "DaveInputConfig",
    "DaveNet",
    "DaveNetConfig",
    "MaskNet",
    "MaskNetConfig",
    "dave_from_checkpoint",
    "dave_input",
    "fit_dave_calibration",
    "load_dave",
    "load_checkpoint",
    "mask_from_checkpoint",
    "load_weights",
    "resolve_device",
    "save_checkpoint",
]
