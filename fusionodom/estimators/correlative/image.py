"""The correlative estimator's scan image: conditioned polar rows → (de-skewed) Cartesian channels.

Shared by inference (:class:`~fusionodom.estimators.correlative.estimator.
CorrelativeEstimator`) and the mask training (:mod:`fusionodom.train.datasets`), so a
mask sees at training exactly the images it masks at inference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fusionodom.core import RadarScan
from fusionodom.estimators.correlative.config import CorrelativeConfig
from fusionodom.radar.cartesian import polar_rows_to_cartesian
from fusionodom.radar.conditioning import box_decimate, condition_polar
from fusionodom.radar.deskew import compensate_rows
from fusionodom.radar.doppler_split import channel_rows

__all__ = ["ConditionedPolar", "conditioned_polar", "scan_image"]


def _rows_for_mode(scan: RadarScan, mode: str) -> list[NDArray[np.intp]]:
    """Polar row indices of each image channel for ``mode``."""
    if mode in ("no-doppler-400", "full-scan"):
        return [np.arange(scan.num_azimuths)]
    if mode == "no-doppler-200":
        if scan.has_doppler:
            return [channel_rows(scan)[0]]
        return [np.arange(0, scan.num_azimuths, 2)]
    up, down = channel_rows(scan)  # raises EstimatorError without modulation
    return [up, down]


@dataclass(frozen=True, eq=False)
class ConditionedPolar:
    """A scan's polar rows as the Cartesian projection takes them.

    What does not depend on the twist (anti-aliased, decimated, conditioned), so it is
    computed once per scan and reused by the refinement pass.

    Attributes:
        rows: ``(A, B')`` float rows.
        bin_size_m: size of ``rows``' range bins (m).
        range_offset_m: range of bin 0's lower edge (m).
    """

    rows: NDArray[np.floating]
    bin_size_m: float
    range_offset_m: float


def conditioned_polar(
    scan: RadarScan, config: CorrelativeConfig, compensate: bool
) -> ConditionedPolar:
    """The polar rows of ``scan`` that :func:`scan_image` projects.

    Args:
        scan: the scan.
        config: the estimator's configuration (anti-aliasing, conditioning).
        compensate: whether the image will be motion compensated (the rows are then
            decimated as for conditioning).
    """
    polar = scan.power_float
    bin_m, offset_m = scan.bin_size_m, scan.range_offset_m
    k = int(round(config.resolution_m / scan.bin_size_m)) if config.antialias_range else 1
    # Bins averaged over a pixel need no more than two samples per pixel: conditioning
    # and compensation then work on 1/s of the bins (s ≈ 5 at 0.5 m/px), and only those
    # samples of the box average are computed.
    s = max(1, k // 2) if (config.conditioning.enabled or compensate) else 1
    if k > 1 or s > 1:
        polar, bin_m, offset_m = box_decimate(polar, bin_m, offset_m, k, s)
    if config.conditioning.enabled or compensate:
        ranges = offset_m + (np.arange(polar.shape[1]) + 0.5) * bin_m
        polar = condition_polar(polar, ranges, config.conditioning, bins_per_sample=s)
    return ConditionedPolar(polar, bin_m, offset_m)


def scan_image(
    scan: RadarScan,
    config: CorrelativeConfig,
    twist: NDArray[np.float64] | None = None,
    polar: ConditionedPolar | None = None,
) -> NDArray[np.float32]:
    """The ``(C, N, N)`` Cartesian image of ``scan`` for ``config.mode`` (values in [0, 1]).

    With a body ``twist`` ``(v_x, v_y, ω)`` (m/s, rad/s) and ``config.deskew`` on, every
    azimuth is de-skewed to ``scan.timestamp`` and its ±βu range shift undone
    (:func:`fusionodom.radar.deskew.compensated_cartesian`). ``polar``: the scan's
    :func:`conditioned_polar` when already computed (with the same ``compensate``).

    Raises:
        EstimatorError: ``2-channel-doppler`` on a scan without modulation.
    """
    geo = config.geometry
    compensate = twist is not None and config.deskew.active
    if polar is None:
        polar = conditioned_polar(scan, config, compensate)
    rows_all, bin_m, offset_m = polar.rows, polar.bin_size_m, polar.range_offset_m
    if compensate:
        chans = [
            compensate_rows(scan, rows_all, rows, geo, twist, config.deskew, bin_m, offset_m)
            for rows in _rows_for_mode(scan, config.mode)
        ]
    else:
        chans = [
            polar_rows_to_cartesian(rows_all[rows], scan.azimuths[rows], bin_m, offset_m, geo)
            for rows in _rows_for_mode(scan, config.mode)
        ]
    return np.stack(chans).astype(np.float32, copy=False)
