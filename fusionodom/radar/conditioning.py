"""Input conditioning of polar scans before scan matching.

A scan holds, besides the scene, content that is fixed to the sensor and so correlates
at zero shift in every pair of scans, pulling a correlative matcher's estimate short:

* **the first metres**: transmitter leakage and returns from the vehicle itself (the
  pyboreas loader zeroes bins closer than 2.5 m for this reason);
* **the per-range background**: the receiver's noise floor after range compensation,
  range rings and interference residue, the same at every azimuth;
* **speckle and noise**: most of the image's energy on a noisy scan, uncorrelated
  between scans but lowering the correlation peak's contrast (a detector is optional:
  with motion compensation on, the simulated routes matched better without one).

:func:`condition_polar` removes them in that order: it blanks ``r < min_range_m``,
subtracts a per-range quantile over azimuth (the median: what is the same in every
direction, the default; a higher quantile also removes the diffuse clutter and the
sensor-bound occlusion shadows in it), clamps at 0, and suppresses speckle with a
detector: the Cen-2018-style filter of
:func:`fusionodom.radar.zigzag.denoise_profiles` (a per-row floor and a noise threshold
at ``z_q`` σ) or cell-averaging CFAR. Every step is an option of
:class:`ConditioningSettings`; the defaults are measured (``docs/estimators.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import torch
import torch.nn.functional as nnf
from numpy.typing import NDArray
from scipy.ndimage import uniform_filter1d

from fusionodom.errors import CheckedSettings, ConfigError, setting
from fusionodom.radar.zigzag import DenoiseSettings, denoise_profiles

__all__ = [
    "SPECKLE_FILTERS",
    "ConditioningSettings",
    "condition_polar",
    "ca_cfar",
    "box_decimate",
]

SPECKLE_FILTERS = ("none", "cen", "cfar")


@dataclass(frozen=True, kw_only=True)
class ConditioningSettings(CheckedSettings):
    """How a polar scan is cleaned before the Cartesian projection.

    Attributes:
        enabled: apply any conditioning at all (``False``: the raw scan).
        min_range_m: bins closer than this are zeroed (m); 2.5 m is the blanking
            range of the pyboreas loader for the Navtech sensors; 0 keeps them.
        background: subtract a per-range quantile over azimuth and clamp at 0.
        background_quantile: which quantile over azimuth (0.5: the median, the floor
            only). Above the median it also removes the diffuse clutter: what stays is
            the returns that stand out in their range. The clutter carries the
            occlusion shadows of the objects in front of it, which are fixed to the
            sensor's position, not to the world, and sweep faster than the scene as
            the vehicle moves (a shadow cast by an object at distance d is displaced
            by t·(R/d − 1) at range R), pulling the translation long in proportion to
            the speed. Default 0.5: 0.75 lowered the median per-frame translation
            error on the campus and mixed routes (dev seeds 21, 22; reporting seeds
            1, 5) but, as the default, made the raw matcher's KITTI drift worse in the
            demo and in the benchmark's campus and mixed rows (more frames fail in
            the tunnel and car park), so it was reverted; 0.9 removed more of the
            bias but lost yaw in turns on one of four (``docs/estimators.md``).
        background_range_window_m: when > 0, the background of each row is also its
            own local level along range: the median of blocks of this length (m),
            linearly interpolated between block centres, and the larger of it and the
            per-range quantile is subtracted. The diffuse clutter is extended in range
            (it runs from the sensor to the first opaque surface of each azimuth) and
            its occlusion shadows have radial edges, which a window along range never
            straddles: each row loses its own clutter level, so a shadow stops being
            a hole in a bright surround. What is thin in range (walls, poles, a weak
            isolated target) stays, and where a row holds only noise its local median
            is the noise floor, about the per-range median. 0 (default): off, the
            per-range quantile alone. Not the default: 8 m took the along-track bias out
            of the campus and mixed routes (median per-frame error 0.0168 → 0.0102 m on
            campus seed 5) but also removes what is extended in range and holds the
            match in sparse scenes: 53 of 62 tunnel frames of a dev mixed log failed
            (1 with the median; ``docs/estimators.md``).
        speckle: ``"cen"`` (Cen 2018 floor + threshold, soft), ``"cfar"``
            (cell-averaging CFAR along range) or ``"none"`` (default: on the simulated
            campus route with de-skew, ``"none"`` gave 0.012 m median error against
            0.019 m with ``"cen"``; ``docs/estimators.md``).
        cen_sigma_bins: σ of the Cen filter's floor (range bins).
        cen_z_q: Cen threshold (noise standard deviations above the floor).
        cfar_window_bins, cfar_guard_bins: CA-CFAR training cells and guard cells on
            each side of the cell under test (range bins).
        cfar_scale: CA-CFAR threshold factor over the training cells' mean.
        background_range_cap_quantile: with ``background_range_window_m`` > 0, the
            row's local level is capped at this per-range quantile over azimuth before
            the larger of it and ``background_quantile``'s level is subtracted, so
            what is bright in its whole ring (hedges and tree rows along a tunnel
            road, seen at a grazing angle) keeps its excess over the ring's upper
            quantile. 1 (default): no cap. With 8 m and 0.75, at 0.25 m/px (512 px),
            no tunnel frame of a dev mixed log failed (21 of 30 uncapped) and the car
            park kept its accuracy, but the tunnel's t_x RMS rose by a third against
            the median (``docs/estimators.md``); not a default.
    """

    option_label: ClassVar[str] = "conditioning"

    enabled: bool = True
    min_range_m: float = setting(2.5, at_least=0)
    background: bool = True
    background_quantile: float = setting(0.5, at_least=0, below=1)
    background_range_window_m: float = setting(0.0, at_least=0)
    speckle: str = setting("none", choices=SPECKLE_FILTERS)
    cen_sigma_bins: float = setting(15.0, above=0)
    cen_z_q: float = setting(2.5, at_least=0)
    cfar_window_bins: int = setting(40, at_least=1, integer=True)
    cfar_guard_bins: int = setting(4, at_least=0, integer=True)
    cfar_scale: float = setting(1.5, above=0)
    background_range_cap_quantile: float = setting(1.0, at_least=0.5, at_most=1, note="1: no cap")


def ca_cfar(
    power: NDArray[np.floating], window: int, guard: int, scale: float
) -> NDArray[np.float32]:
    """Cell-averaging CFAR along range: keep ``x − scale·μ`` where it is positive.

    ``μ`` is the mean of the ``window`` training cells on each side of each cell,
    beyond ``guard`` guard cells (``2·window`` cells in all; shorter at the ends, where
    the row is extended by its edge value). The excess over the threshold is kept
    (a soft detector), so the detections keep their shape for correlation.
    """
    x = np.asarray(power, dtype=np.float32)
    outer = uniform_filter1d(x, size=2 * (window + guard) + 1, axis=-1, mode="nearest")
    inner = uniform_filter1d(x, size=2 * guard + 1, axis=-1, mode="nearest")
    n_out, n_in = 2 * (window + guard) + 1, 2 * guard + 1
    mu = (outer * n_out - inner * n_in) / (n_out - n_in)
    return np.maximum(x - scale * mu, 0.0).astype(np.float32)


def box_decimate(
    polar: NDArray[np.floating], bin_size_m: float, range_offset_m: float, size: int, step: int
) -> tuple[NDArray[np.float32], float, float]:
    """Every ``step``-th sample of the ``size``-bin box average of ``(A, B)`` rows.

    The same values as ``uniform_filter1d(polar, size, axis=1, mode="nearest")[:, ::step]``
    (edges extended by their value), but only the kept samples are computed (a strided
    convolution): at 400 × 3600 and ``size=11, step=5`` about a third cheaper. Bin ``i'``
    of the result is centred on input bin ``step·i'``, whose centre
    ``offset + (step·i' + ½)·bin`` is ``offset' + (i' + ½)·bin'`` with
    ``bin' = step·bin`` and ``offset' = offset + ½·bin·(1 − step)``. Use ``size ≥ step``
    (anti-aliased rows), where decimation loses nothing.

    Returns:
        ``(rows, bin_size_m', range_offset_m')``.
    """
    arr = np.ascontiguousarray(polar, dtype=np.float32)
    x = torch.from_numpy(arr if arr.flags.writeable else arr.copy())[:, None]
    size, step = max(int(size), 1), max(int(step), 1)
    if size > 1:
        left = size // 2  # scipy's centring: window [i − size//2, i + size − 1 − size//2]
        x = nnf.pad(x, (left, size - 1 - left), mode="replicate")
        w = torch.full((1, 1, size), 1.0 / size, dtype=torch.float32)
        with torch.no_grad():
            x = nnf.conv1d(x, w, stride=step)
    elif step > 1:
        x = x[..., ::step]
    return (
        np.ascontiguousarray(x[:, 0].numpy()),
        bin_size_m * step,
        range_offset_m + 0.5 * bin_size_m * (1 - step),
    )


def _range_block_median(
    x: NDArray[np.float32], ranges_m: NDArray[np.floating], settings: ConditioningSettings
) -> NDArray[np.float32]:
    """Each row's local level along range: block medians, interpolated (``(A, B)``).

    Blocks of ``background_range_window_m`` (whole columns, at least 3) start at column
    0; the last, partial block is folded into the one before it. The median of a block
    sits at the block's centre column; between centres the level is linear, beyond the
    first and last centre constant.
    """
    a, b = x.shape
    r = np.asarray(ranges_m, dtype=np.float64)
    step = float(np.median(np.diff(r))) if r.size > 1 else 1.0
    n = max(int(round(settings.background_range_window_m / step)), 3)
    nb = max(b // n, 1)
    if nb == 1:
        return np.repeat(np.median(x, axis=1, keepdims=True), b, axis=1)
    head = np.median(x[:, : (nb - 1) * n].reshape(a, nb - 1, n), axis=2)
    last = np.median(x[:, (nb - 1) * n :], axis=1, keepdims=True)
    blocks = np.concatenate([head, last], axis=1).astype(np.float32)
    centres = np.r_[(np.arange(nb - 1) + 0.5) * n - 0.5, 0.5 * ((nb - 1) * n + b - 1)]
    f = np.interp(np.arange(b, dtype=np.float64), centres, np.arange(nb, dtype=np.float64))
    i0 = np.minimum(np.floor(f).astype(np.intp), nb - 2)
    w = (f - i0).astype(np.float32)
    lo = blocks[:, i0]
    return lo + w * (blocks[:, i0 + 1] - lo)  # exact where neighbouring blocks agree


def condition_polar(
    polar: NDArray[np.floating],
    ranges_m: NDArray[np.floating],
    settings: ConditioningSettings,
    bins_per_sample: float = 1.0,
) -> NDArray[np.float32]:
    """Conditioned copy of ``(A, B)`` polar power (float, e.g. ``scan.power_float``).

    Args:
        polar: ``(A, B)`` rows of power (any non-negative scale).
        ranges_m: ``(B,)`` centre range of each column (m).
        settings: what to apply.
        bins_per_sample: sensor bins per column (after :func:`decimate_bins`); the
            settings' widths in bins (Cen σ, CFAR windows) are scaled by it.

    Returns:
        ``(A, B)`` float32, non-negative.
    """
    x = np.array(polar, dtype=np.float32, copy=True)
    if x.ndim != 2 or x.shape[1] != np.asarray(ranges_m).size:
        raise ConfigError(
            f"polar image {x.shape} does not match {np.asarray(ranges_m).size} ranges"
        )
    if not settings.enabled:
        return x
    near = np.asarray(ranges_m) < settings.min_range_m
    x[:, near] = 0.0
    if settings.background:
        # The median over azimuth is what every direction shares: noise floor, rings,
        # leakage tails; a higher quantile also removes the diffuse clutter (and with
        # it the sensor-bound occlusion shadows in it). Every other row (both
        # modulations) estimates it as well.
        rows = x[::2]
        q = float(settings.background_quantile)
        floor = np.median(rows, axis=0) if q == 0.5 else np.quantile(rows, q, axis=0)
        floor = floor[None, :].astype(np.float32)
        if settings.background_range_window_m > 0:
            local = _range_block_median(x, ranges_m, settings)
            cq = float(settings.background_range_cap_quantile)
            if cq < 1:
                local = np.minimum(local, np.quantile(rows, cq, axis=0)[None, :].astype(np.float32))
            floor = np.maximum(floor, local)
        x -= floor
        np.maximum(x, 0.0, out=x)
    b = float(bins_per_sample)
    if settings.speckle == "cen":
        cen = DenoiseSettings(
            sigma_bins=max(settings.cen_sigma_bins / b, 1.0), z_q=settings.cen_z_q, soft=True
        )
        x = denoise_profiles(x, cen)
    elif settings.speckle == "cfar":
        win = max(1, int(round(settings.cfar_window_bins / b)))
        guard = int(round(settings.cfar_guard_bins / b))
        x = ca_cfar(x, win, guard, settings.cfar_scale)
    x[:, near] = 0.0
    return x
