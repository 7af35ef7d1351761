"""Observation forms of the replay environment: how a scan becomes arrays.

Forms (``docs/environment.md``), each a ``Box`` keyed by its name in the observation
``Dict``:

- ``polar``: ``(A, B)``, the scan as stored (one row per azimuth, one column per bin).
- ``doppler``: ``(2, A/2, B)``, channel 0 the up-chirp rows, channel 1 the down-chirp
  rows (:func:`fusionodom.radar.doppler_channels`).
- ``cartesian``: ``(S, S)``, forward up the page, right to the right
  (:func:`fusionodom.radar.polar_to_cartesian`).
- ``doppler_cartesian``: ``(2, S, S)``, the Cartesian forms of the two channels.

Values are float32 in ``[0, 1]`` (stored power / 255) or, with ``dtype="uint8"``, the
stored 0–255 power (Cartesian forms rounded after bilinear interpolation). Beside the
scan, ``dt`` is a ``(1,)`` float32 Box: seconds since the previous scan of the episode
(0 for the first), clipped to :data:`DT_MAX_S`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import gymnasium
import numpy as np
from numpy.typing import NDArray

from fusionodom.core import RadarScan
from fusionodom.errors import CheckedSettings, ConfigError, LogFormatError, setting
from fusionodom.radar import (
    CartesianGeometry,
    doppler_channels,
    doppler_channels_cartesian,
    polar_to_cartesian,
)

__all__ = [
    "FORMS",
    "DTYPES",
    "DT_MAX_S",
    "ObservationConfig",
    "ScanShape",
    "observation_space",
    "observe",
]

FORMS = ("polar", "doppler", "cartesian", "doppler_cartesian")
DTYPES = ("float32", "uint8")
#: Upper bound of the ``dt`` observation (s); longer gaps are clipped (``info["dt"]`` is exact).
DT_MAX_S = 3600.0


@dataclass(frozen=True, kw_only=True)
class ObservationConfig(CheckedSettings):
    """Which arrays the environment shows the agent.

    Attributes:
        forms: one or more of :data:`FORMS` (a single name is accepted too).
        dtype: ``"float32"`` (values in [0, 1]) or ``"uint8"`` (stored 0–255).
        cartesian_size: side of the Cartesian images (pixels).
        cartesian_resolution: metres per Cartesian pixel; ``None`` fits the scans' maximum
            range to the image (``CartesianGeometry.fit_range``).
    """

    option_label: ClassVar[str] = "observation"

    forms: tuple[str, ...] = ("polar",)
    dtype: str = setting("float32", choices=DTYPES)
    cartesian_size: int = setting(256, at_least=2, integer=True)
    cartesian_resolution: float | None = setting(None, above=0, optional=True, note="m/pixel")

    def __post_init__(self) -> None:
        super().__post_init__()
        forms = (self.forms,) if isinstance(self.forms, str) else tuple(self.forms)
        if not forms:
            raise ConfigError(f"observation: give at least one form of {FORMS}")
        bad = [f for f in forms if f not in FORMS]
        if bad:
            raise ConfigError(f"observation: unknown form(s) {bad}; choose from {FORMS}")
        if len(set(forms)) != len(forms):
            raise ConfigError(f"observation: forms repeat: {list(forms)}")
        object.__setattr__(self, "forms", forms)

    def geometry(self, max_range_m: float) -> CartesianGeometry:
        """The Cartesian geometry for scans reaching ``max_range_m``."""
        if self.cartesian_resolution is None:
            return CartesianGeometry.fit_range(self.cartesian_size, max_range_m)
        return CartesianGeometry(
            size=self.cartesian_size, resolution=float(self.cartesian_resolution)
        )

    @property
    def needs_doppler(self) -> bool:
        """Whether a form needs the up/down modulation."""
        return any(f.startswith("doppler") for f in self.forms)


@dataclass(frozen=True)
class ScanShape:
    """The fixed shape of an environment's scans.

    Attributes:
        azimuths: rows per scan ``A``.
        bins: range bins per row ``B``.
        doppler_rows: rows per Doppler channel (``min(#up, #down)``), 0 without modulation.
    """

    azimuths: int
    bins: int
    doppler_rows: int

    @classmethod
    def of(cls, scan: RadarScan) -> ScanShape:
        """The shape of one scan."""
        rows = int(min(np.sum(scan.chirp > 0), np.sum(scan.chirp < 0))) if scan.has_doppler else 0
        return cls(scan.num_azimuths, scan.num_bins, rows)


def _box(shape: Sequence[int], dtype: str) -> gymnasium.spaces.Box:
    if dtype == "uint8":
        return gymnasium.spaces.Box(low=0, high=255, shape=tuple(shape), dtype=np.uint8)
    return gymnasium.spaces.Box(low=0.0, high=1.0, shape=tuple(shape), dtype=np.float32)


def observation_space(
    config: ObservationConfig, shape: ScanShape, geometry: CartesianGeometry
) -> gymnasium.spaces.Dict:
    """The ``Dict`` space: one Box per form, and ``dt``."""
    s = geometry.size
    shapes = {
        "polar": (shape.azimuths, shape.bins),
        "doppler": (2, shape.doppler_rows, shape.bins),
        "cartesian": (s, s),
        "doppler_cartesian": (2, s, s),
    }
    spaces = {f: _box(shapes[f], config.dtype) for f in config.forms}
    spaces["dt"] = gymnasium.spaces.Box(low=0.0, high=DT_MAX_S, shape=(1,), dtype=np.float32)
    return gymnasium.spaces.Dict(spaces)


def _cast(img: NDArray, dtype: str) -> NDArray:
    """Float image in [0, 1] → the observation dtype (a new array)."""
    img = np.clip(img, 0.0, 1.0)  # bilinear sums can overshoot 1 by a rounding step
    if dtype == "uint8":
        return np.rint(img * 255.0).astype(np.uint8)
    return img.astype(np.float32, copy=True)


def observe(
    scan: RadarScan,
    dt_s: float,
    config: ObservationConfig,
    shape: ScanShape,
    geometry: CartesianGeometry,
) -> dict[str, NDArray]:
    """The observation of ``scan`` (fresh arrays: nothing is shared between calls).

    Raises:
        LogFormatError: the scan's Doppler rows differ from the environment's shape.
    """
    out: dict[str, NDArray] = {}
    for form in config.forms:
        if form == "polar":
            out[form] = scan.power.copy() if config.dtype == "uint8" else scan.power_float.copy()
        elif form == "doppler":
            img, _ = doppler_channels(scan)
            if img.shape[1] != shape.doppler_rows:
                raise LogFormatError(
                    f"{scan.source or scan.timestamp}: {img.shape[1]} rows per Doppler channel, "
                    f"but this environment's scans have {shape.doppler_rows}; the chirp pattern "
                    "changed within the log"
                )
            out[form] = _cast(img, config.dtype)
        elif form == "cartesian":
            out[form] = _cast(polar_to_cartesian(scan.power_float, scan, geometry), config.dtype)
        else:  # doppler_cartesian
            out[form] = _cast(doppler_channels_cartesian(scan, geometry), config.dtype)
    out["dt"] = np.array([min(max(dt_s, 0.0), DT_MAX_S)], dtype=np.float32)
    return out
