"""Polar → Cartesian conversion with a cached remap table (``cv2.remap``).

The Cartesian image is centred on the sensor; row index grows towards **+x
(forward) upwards**, i.e. image row 0 is the far-forward edge, and column index grows
towards **+y (right)**. So the image is the scene seen from above with the vehicle
facing up the page. Pixel ``(row, col)`` has its centre at::

    x = (centre - row) * resolution,   y = (col - centre) * resolution,
    centre = (size - 1) / 2

This is the Oxford SDK's geometry (symmetric pixel-centre grid, range = hypot,
azimuth = atan2(y, x) wrapped to [0, 2π), fractional bin and azimuth indices,
bilinear sampling), written afresh. Azimuth interpolation wraps around the seam.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import cv2
import numpy as np
from numpy.typing import NDArray

from fusionodom.core import RadarScan
from fusionodom.core.lru import LRUCache
from fusionodom.errors import CheckedSettings, ConfigError, setting

__all__ = [
    "CartesianGeometry",
    "cartesian_bins",
    "polar_to_cartesian",
    "polar_rows_to_cartesian",
    "remap_table",
]


@dataclass(frozen=True)
class CartesianGeometry(CheckedSettings):
    """Size and resolution of a square Cartesian image centred on the sensor.

    Attributes:
        size: image width and height (pixels).
        resolution: metres per pixel.

    """

    option_label: ClassVar[str] = "Cartesian"

    size: int = setting(256, at_least=2, integer=True)
    resolution: float = setting(0.25, above=0, note="m/pixel")

    @property
    def centre(self) -> float:
        """Pixel coordinate of the sensor (same on both axes)."""
        return (self.size - 1) / 2.0

    @property
    def half_extent_m(self) -> float:
        """Distance from the sensor to the image edge (m)."""
        return self.size * self.resolution / 2.0

    def coords(self) -> NDArray[np.float64]:
        """``(size,)`` metric coordinate of pixel centres along one axis (ascending)."""
        return (np.arange(self.size) - self.centre) * self.resolution

    def pixel_of(self, x: float, y: float) -> tuple[float, float]:
        """Fractional ``(row, col)`` of the body-frame point ``(x, y)`` (m)."""
        return self.centre - x / self.resolution, self.centre + y / self.resolution

    @classmethod
    def fit_range(cls, size: int, max_range_m: float) -> CartesianGeometry:
        """The geometry of ``size`` pixels whose half-width is ``max_range_m``."""
        return cls(size=size, resolution=2.0 * max_range_m / size)


#: ``(geometry, azimuths as bytes, bins, bin size, range offset)``: one remap table.
_RemapKey = tuple[CartesianGeometry, bytes, int, float, float]
#: The most recent remap tables, one per polar geometry and output geometry.
_REMAP_TABLES: LRUCache[_RemapKey, tuple[NDArray[np.float32], NDArray[np.float32]]] = LRUCache(32)


def remap_table(
    geometry: CartesianGeometry,
    azimuths_key: bytes,
    num_bins: int,
    bin_size_m: float,
    range_offset_m: float,
) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """``cv2.remap`` maps (column = bin, row = azimuth) for one polar geometry, cached.

    The polar image is padded with one wrapped row at each end, so row indices here are
    shifted by one. The same arguments return the same (read-only) arrays.
    """
    key: _RemapKey = (geometry, azimuths_key, num_bins, bin_size_m, range_offset_m)
    return _REMAP_TABLES.get(key, lambda: _remap_table(key))


def _remap_table(key: _RemapKey) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Compute the maps of :func:`remap_table` (``key``: its arguments, in order)."""
    geometry, azimuths_key, num_bins, bin_size_m, range_offset_m = key
    az = np.frombuffer(azimuths_key, dtype=np.float64)
    c = geometry.coords()
    x = -c[:, None] * np.ones((1, geometry.size))  # row → forward coordinate (up = +x)
    y = np.ones((geometry.size, 1)) * c[None, :]
    rng = np.hypot(x, y)
    ang = np.mod(np.arctan2(y, x), 2 * np.pi)
    # Fractional bin index: bin i has its centre at offset + (i + 0.5) * size.
    u = (rng - range_offset_m) / bin_size_m - 0.5
    # Fractional azimuth index from the (monotonic) per-row azimuths, wrapping the seam.
    step = np.mean(np.diff(np.unwrap(az)))
    v = (ang - az[0]) / step
    v = np.mod(v, az.size)
    # Pixels beyond the last bin map outside the image and are filled with 0.
    u = np.where(u > num_bins - 0.5, -10.0, u)
    mx, my = u.astype(np.float32), (v + 1.0).astype(np.float32)
    mx.flags.writeable = False  # shared by every caller with this geometry
    my.flags.writeable = False
    return mx, my


def cartesian_bins(
    geometry: CartesianGeometry, num_bins: int, bin_size_m: float, range_offset_m: float
) -> int:
    """How many leading range bins the Cartesian image reads (the rest lie outside it).

    A 256² image at 0.25 m/px reaches 45 m at its corners: about 1,000 of a 3,600-bin
    row. Converting, filtering or padding only these columns gives the same image:
    bilinear sampling reads bins ``floor(u)`` and ``floor(u) + 1`` of the farthest
    pixel (the corner, ``u`` as in :func:`remap_table`); one more bin covers OpenCV's
    1/32-pixel rounding of ``u`` and the float32 rounding of the table.
    """
    c = float(np.abs(geometry.coords()).max())
    u_max = (np.hypot(c, c) - range_offset_m) / bin_size_m - 0.5
    return int(min(num_bins, max(0, int(np.floor(u_max))) + 3))


def polar_to_cartesian(
    polar: NDArray, scan: RadarScan, geometry: CartesianGeometry
) -> NDArray[np.float32]:
    """Convert a polar image ``(A, B)`` with ``scan``'s geometry to Cartesian.

    Args:
        polar: ``(A, B)`` image in the scan's row order (uint8 or float); usually
            ``scan.power_float`` or a masked / split version with the same rows.
        scan: gives the azimuths, bin size and range offset of ``polar``'s rows.
        geometry: output size and resolution.

    Returns:
        ``(size, size)`` float32 image (forward up, right to the right).

    """
    if polar.shape[0] != scan.num_azimuths:
        raise ConfigError(
            f"polar image has {polar.shape[0]} rows but the scan has {scan.num_azimuths}; "
            "use polar_rows_to_cartesian with the rows' own azimuths"
        )
    return polar_rows_to_cartesian(
        polar, scan.azimuths, scan.bin_size_m, scan.range_offset_m, geometry
    )


def polar_rows_to_cartesian(
    polar: NDArray,
    azimuths: NDArray[np.float64],
    bin_size_m: float,
    range_offset_m: float,
    geometry: CartesianGeometry,
) -> NDArray[np.float32]:
    """Convert polar rows with explicit per-row ``azimuths`` (rad) to Cartesian."""
    polar = np.asarray(polar)
    if polar.ndim != 2 or polar.shape[0] != azimuths.size:
        raise ConfigError(f"polar image {polar.shape} does not match {azimuths.size} azimuths")
    mx, my = remap_table(
        geometry,
        np.ascontiguousarray(azimuths, dtype=np.float64).tobytes(),
        polar.shape[1],
        float(bin_size_m),
        float(range_offset_m),
    )
    # Only the bins inside the image are converted and padded (same result, less work).
    w = cartesian_bins(geometry, polar.shape[1], bin_size_m, range_offset_m)
    polar = polar[:, :w].astype(np.float32, copy=False)
    padded = np.concatenate([polar[-1:], polar, polar[:1]], axis=0)
    return cv2.remap(
        padded, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0.0
    )
