"""Settings of the ``correlative`` estimator and their reconciliation with a mask checkpoint.

:class:`CorrelativeConfig` (image geometry, matcher, conditioning, de-skew), the flat →
nested matcher options, and :func:`adopt_mask_geometry`, which takes a trained mask's
image settings and refuses options that contradict them.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import torch

from fusionodom.errors import CheckedSettings, ConfigError, setting
from fusionodom.estimators.correlative.matcher import MatcherSettings
from fusionodom.estimators.correlative.subpixel import SubpixelSettings
from fusionodom.estimators.learned import resolve_device
from fusionodom.radar.cartesian import CartesianGeometry
from fusionodom.radar.conditioning import ConditioningSettings
from fusionodom.radar.deskew import DeskewSettings

__all__ = [
    "CORRELATIVE_MODES",
    "CorrelativeConfig",
    "MaskHook",
    "adopt_mask_geometry",
    "nest_matcher_options",
]

log = logging.getLogger(__name__)

CORRELATIVE_MODES = ("no-doppler-400", "no-doppler-200", "full-scan", "2-channel-doppler")

#: A mask hook: ``(B, C, H, W)`` image tensor → mask in [0, 1] of the same size.
MaskHook = Callable[[torch.Tensor], torch.Tensor]


#: Fields of :class:`MatcherSettings` also accepted flat (``max_translation_m=4``).
_MATCHER_FIELDS = tuple(
    f.name
    for f in dataclasses.fields(MatcherSettings)
    if f.name not in ("resolution_m", "subpixel")
)


@dataclass(frozen=True, kw_only=True)
class CorrelativeConfig(CheckedSettings):
    """Configuration of the ``correlative`` estimator.

    Attributes:
        mode: input mode, one of :data:`CORRELATIVE_MODES`.
        cart_pixels: Cartesian image size (pixels, square).
        max_range_m: usable range (m); with ``cart_resolution_m`` unset, the resolution
            is chosen so that this range fits the image: ``2·max_range_m / cart_pixels``
            (64 m: 0.333 m/px at the default 384 px; on simulated RDD-like logs this
            range matched better than 32 m at 0.25 m/px, which sees less structure). The
            default grid was 256 px (0.5 m/px) until the eighth session; 384 px is the
            coarsest of 256, 384 and 512 px that met issue 12's per-frame targets on the
            development logs (``docs/estimators.md``, "Eighth session"), at about 1.7×
            the matcher's CPU time.
        cart_resolution_m: Cartesian resolution (m/pixel); overrides ``max_range_m``.
        antialias_range: average range bins over one Cartesian pixel before the
            polar → Cartesian conversion (a 4 cm bin is much finer than a pixel; without
            it, point returns alias onto the pixel grid).
        matcher: the Fourier matcher's settings (search window, rotation grid, spectral
            band, temperatures; see :class:`MatcherSettings`). Its ``resolution_m`` is
            the image geometry's and is filled in here; leave it unset. Its fields are
            also accepted flat as estimator options (``max_translation_m=4``).
        device: torch device (``"cpu"``, ``"cuda"``, ``"auto"``).
        cache_size: number of scans whose image and spectrum are kept.
        subpixel: sub-pixel peak location (``SubpixelSettings(upsample=1)``: the
            quadratic fit on the integer grid).
        conditioning: cleaning of the polar scan before the projection (near-range
            blanking, per-range background, speckle detector; ``enabled=False``: raw).
        deskew: motion-distortion and ±βu compensation of the scan image from the body
            velocity (:mod:`fusionodom.radar.deskew`).
        covariance_temperature: calibrated ``τ_p`` of the translation covariance's
            peak precision ``τ_p (1 − C*) H⁻¹``
            (:mod:`fusionodom.estimators.correlative.covariance`; the ambiguity between
            peaks uses the matcher's ``temperature``); fitted to t_x NEES in [0.5, 2]
            on the campus and car-park sections of a simulated training log (mixed
            route, seed 11; ``benchmarks/fit_covariance_temperature.py``,
            ``docs/results.md``): 0.0015 for the default matcher (384 px, one-scan
            lookahead de-skew, median background); 0.002 for the same matcher at
            0.5 m/px (the benchmark's grids pin it).
    """

    option_label: ClassVar[str] = "correlative option"

    mode: str = setting("full-scan", choices=CORRELATIVE_MODES)
    cart_pixels: int = setting(384, at_least=16, integer=True)
    max_range_m: float = setting(64.0, above=0)
    cart_resolution_m: float | None = setting(None, above=0, optional=True)
    antialias_range: bool = True
    matcher: MatcherSettings = dataclasses.field(default_factory=MatcherSettings)
    device: str = "cpu"
    cache_size: int = 4
    subpixel: SubpixelSettings = SubpixelSettings()
    conditioning: ConditioningSettings = ConditioningSettings()
    deskew: DeskewSettings = DeskewSettings()
    covariance_temperature: float = setting(0.0015, above=0)

    def __post_init__(self) -> None:
        super().__post_init__()
        # Nested settings given as mappings (a JSON config) become their dataclasses.
        for name, cls in (
            ("subpixel", SubpixelSettings),
            ("conditioning", ConditioningSettings),
            ("deskew", DeskewSettings),
        ):
            value = getattr(self, name)
            if isinstance(value, Mapping):
                object.__setattr__(self, name, cls(**value))
            elif not isinstance(value, cls):
                raise ConfigError(
                    f"correlative option {name} must be a {cls.__name__} or a mapping of its fields"
                )
        m = self.matcher
        if isinstance(m, Mapping):  # a nested JSON object: {"matcher": {"n_angles": 360}}
            m = MatcherSettings(**m)
        if not isinstance(m, MatcherSettings):
            raise ConfigError(f"matcher must be a MatcherSettings, got {type(m).__name__}")
        if m.resolution_m is not None and abs(m.resolution_m - self.resolution_m) > 1e-12:
            raise ConfigError(
                f"matcher.resolution_m = {m.resolution_m} disagrees with the image geometry "
                f"({self.resolution_m} m/px); set cart_resolution_m instead"
            )
        # subpixel stays a top-level option (as before the nesting) and is the matcher's.
        m = dataclasses.replace(m, resolution_m=self.resolution_m, subpixel=self.subpixel)
        m.max_shift_px(self.cart_pixels)  # validates the window against the image size
        object.__setattr__(self, "matcher", m)
        resolve_device(self.device)

    @property
    def resolution_m(self) -> float:
        """Cartesian resolution (m/pixel)."""
        if self.cart_resolution_m is not None:
            return float(self.cart_resolution_m)
        return 2.0 * self.max_range_m / self.cart_pixels

    @property
    def geometry(self) -> CartesianGeometry:
        """The Cartesian image geometry."""
        return CartesianGeometry(size=self.cart_pixels, resolution=self.resolution_m)

    def matcher_settings(self) -> MatcherSettings:
        """The matcher's settings (``matcher`` with the resolution of the images)."""
        return self.matcher


def nest_matcher_options(options: Mapping[str, Any]) -> dict[str, Any]:
    """Flat matcher options (``max_translation_m=4``) moved into ``matcher={...}``."""
    out = {k: v for k, v in options.items() if k not in _MATCHER_FIELDS}
    flat = {k: v for k, v in options.items() if k in _MATCHER_FIELDS}
    if flat:
        nested = options.get("matcher", {})
        if isinstance(nested, MatcherSettings):
            nested = {f: getattr(nested, f) for f in _MATCHER_FIELDS}
        out["matcher"] = {**dict(nested), **flat}
    return out


def adopt_mask_geometry(
    config: CorrelativeConfig | None,
    overrides: dict[str, Any],
    image: Mapping[str, Any],
    source: str,
) -> dict[str, Any]:
    """Options with the mask checkpoint's image settings, refusing contradictions.

    The settings are the mode and geometry and (checkpoints since issue 12) the
    ``conditioning`` and ``deskew`` the mask was trained with; a checkpoint without the
    latter keeps the estimator's own, with a warning.
    """
    wanted = {
        "mode": image["mode"],
        "cart_pixels": int(image["cart_pixels"]),
        "cart_resolution_m": float(image["resolution_m"]),
        "antialias_range": bool(image["antialias_range"]),
    }
    given = dict(overrides)
    clash = []
    for key, value in wanted.items():
        if key in given and given[key] != value:
            clash.append(f"{key}={given[key]!r} (checkpoint: {value!r})")
    if "max_range_m" in given and "cart_resolution_m" not in given:
        res = 2.0 * float(given["max_range_m"]) / wanted["cart_pixels"]
        if abs(res - wanted["cart_resolution_m"]) > 1e-9:
            clash.append(f"max_range_m={given['max_range_m']!r} (checkpoint resolution "
                         f"{wanted['cart_resolution_m']} m/px)")
    default = CorrelativeConfig()
    if config is not None:  # fields the given config sets away from the defaults
        for key, value in wanted.items():
            have = getattr(config, key)
            if key not in given and have != getattr(default, key) and have != value:
                clash.append(f"config.{key}={have!r} (checkpoint: {value!r})")
    # Conditioning and de-skew (recorded since issue 12): a nested option may set some
    # fields; each one given must agree with the checkpoint's.
    for key, cls in (("conditioning", ConditioningSettings), ("deskew", DeskewSettings)):
        if key not in image:
            log.warning(
                "WARNING: mask %s records no %s settings (an older checkpoint); the "
                "estimator's are used and may differ from its training images", source, key
            )
            continue
        recorded = dict(image[key])
        if key == "deskew":
            # Checkpoints before the lookahead option were trained on the causal twist.
            recorded.setdefault("lookahead", 0)
        else:
            # Checkpoints before the background quantile option: the per-range median.
            recorded.setdefault("background_quantile", 0.5)
            # ... and before the range-local background: off.
            recorded.setdefault("background_range_window_m", 0.0)
            # ... and before its cap: none.
            recorded.setdefault("background_range_cap_quantile", 1.0)
        stored = cls(**recorded)
        wanted[key] = stored
        if key in given:
            value = given[key]
            fields = dict(value) if isinstance(value, Mapping) else dataclasses.asdict(value)
            clash += [
                f"{key}.{f}={v!r} (checkpoint: {getattr(stored, f)!r})"
                for f, v in fields.items()
                if getattr(stored, f, object()) != v
            ]
        elif config is not None and getattr(config, key) not in (stored, getattr(default, key)):
            clash.append(f"config.{key}={getattr(config, key)!r} (checkpoint: {stored!r})")
    if clash:
        raise ConfigError(
            f"the mask {source} was trained on other images: {', '.join(clash)}; drop these "
            "options (the checkpoint sets them) or train a mask for them"
        )
    return {**given, **wanted}
