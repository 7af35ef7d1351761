"""Pure-torch Fourier correlative scan matching (rotation by spectrum, then translation)."""

from fusionodom.estimators.correlation.fourier_rotation import (
    PolarSpectrumSpec,
    RotationResult,
    estimate_rotation,
    polar_log_spectrum,
    rotation_scores,
)
from fusionodom.estimators.correlation.masked import MaskedMatcher, apply_mask
from fusionodom.estimators.correlation.matcher import (
    MatcherSettings,
    MatchResult,
    ScanFeatures,
    match_features,
    match_images,
    scan_features,
)
from fusionodom.estimators.correlation.subpixel import SubpixelSettings
from fusionodom.estimators.correlation.translation import (
    TranslationResult,
    estimate_translation,
    translation_volume,
)
from fusionodom.estimators.correlation.warp import rotate_images
from fusionodom.estimators.correlation.window import prepare_images, radial_taper

__all__ = [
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
