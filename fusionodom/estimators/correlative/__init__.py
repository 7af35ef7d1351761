"""The ``correlative`` estimator and its pure-torch Fourier scan matcher.

The matcher (rotation by spectrum, then translation) lives in the modules of this
package; :mod:`.estimator` wraps it as the registered ``correlative`` estimator.
"""

from fusionodom.estimators.correlative.config import (
    CORRELATIVE_MODES,
    CorrelativeConfig,
    MaskHook,
)
from fusionodom.estimators.correlative.estimator import CorrelativeEstimator
from fusionodom.estimators.correlative.fourier_rotation import (
    PolarSpectrumSpec,
    RotationResult,
    estimate_rotation,
    polar_log_spectrum,
    rotation_scores,
)
from fusionodom.estimators.correlative.image import scan_image
from fusionodom.estimators.correlative.masked import MaskedMatcher, apply_mask
from fusionodom.estimators.correlative.matcher import (
    MatcherSettings,
    MatchResult,
    ScanFeatures,
    match_features,
    match_images,
    scan_features,
)
from fusionodom.estimators.correlative.subpixel import SubpixelSettings
from fusionodom.estimators.correlative.translation import (
    TranslationResult,
    estimate_translation,
    translation_volume,
)
from fusionodom.estimators.correlative.warp import rotate_images
from fusionodom.estimators.correlative.window import prepare_images, radial_taper

__all__ = [
    "CORRELATIVE_MODES",
    "CorrelativeConfig",
    "CorrelativeEstimator",
    "MaskHook",
    "scan_image",
    "MaskedMatcher",
    "MatchResult",
    "MatcherSettings",
    "PolarSpectrumSpec",
    "RotationResult",
    "ScanFeatures",
    "SubpixelSettings",
    "TranslationResult",
    "apply_mask",
    "estimate_rotation",
    "estimate_translation",
    "match_features",
    "match_images",
    "polar_log_spectrum",
    "prepare_images",
    "radial_taper",
    "rotate_images",
    "rotation_scores",
    "scan_features",
    "translation_volume",
]
