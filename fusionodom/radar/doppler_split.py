"""Split a scan into its two modulations (the paper's 2-channel Doppler image)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from fusionodom.core import RadarScan
from fusionodom.errors import EstimatorError
from fusionodom.radar.cartesian import CartesianGeometry, polar_rows_to_cartesian

__all__ = ["doppler_channels", "doppler_channels_cartesian", "channel_rows"]


def channel_rows(scan: RadarScan) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Row indices of the up-chirp and the down-chirp azimuths, paired one to one.

    Both arrays have the same length (the smaller count), in azimuth order, so row
    ``up[k]`` and ``down[k]`` look in nearly the same direction.
    """
    if not scan.has_doppler:
        raise EstimatorError(
            f"scan {scan.source or scan.timestamp} carries no up/down modulation; "
            "set 'chirp' in radar_config.json (even_up, odd_up, byte10) if it does"
        )
    up = np.flatnonzero(scan.chirp > 0)
    down = np.flatnonzero(scan.chirp < 0)
    n = min(up.size, down.size)
    return up[:n], down[:n]


def doppler_channels(scan: RadarScan) -> tuple[NDArray[np.float32], NDArray[np.float64]]:
    """The ``(2, A/2, B)`` polar image: channel 0 the up-chirp rows, 1 the down-chirp rows.

    Returns:
        The image (float32 in [0, 1]) and the ``(2, A/2)`` azimuths of its rows.

    """
    up, down = channel_rows(scan)
    p = scan.power_float
    img = np.stack([p[up], p[down]], axis=0)
    az = np.stack([scan.azimuths[up], scan.azimuths[down]], axis=0)
    return img, az


def doppler_channels_cartesian(scan: RadarScan, geometry: CartesianGeometry) -> NDArray[np.float32]:
    """The ``(2, size, size)`` Cartesian forms of :func:`doppler_channels`."""
    img, az = doppler_channels(scan)
    return np.stack(
        [
            polar_rows_to_cartesian(img[c], az[c], scan.bin_size_m, scan.range_offset_m, geometry)
            for c in range(2)
        ]
    )
