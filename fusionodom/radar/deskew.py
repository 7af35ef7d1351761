"""Motion-distortion and Doppler compensation of a spinning-radar scan (torch, differentiable).

A scan's rows are measured one after another (625 µs apart at 4 Hz, 400 rows): row
``j`` at time ``τ_j`` (relative to the scan's reference time, its ``timestamp``) sees
the point ``p = r (cos a_j, sin a_j)`` of the sensor frame *at* ``τ_j``. With a constant
body twist ``ξ = (v_x, v_y, ω)`` over the sweep, that frame is
``T(τ) = exp(τ ξ)`` in the reference frame (SE(2), ``fusionodom.geometry.exp``), so the
point lies at ``q = R(ωτ_j) p + t(τ_j)`` in the reference frame. Treating the scan as
instantaneous displaces it by ``t(τ_j)``: up to the whole motion over the sweep (2.5 m
at 10 m/s).

**De-skew.** The Cartesian image in the reference frame samples, for every pixel ``q``,
the polar cell that saw it: the row whose azimuth equals the bearing of ``q`` seen
from ``T(τ_j)``, ``a_j = ∠ T(τ_j)⁻¹ q``, found by fixed-point iteration over the
fractional row index (it contracts by ``(|v|/r) / (2π f_rot)``), and the range
``|T(τ_j)⁻¹ q|``. The map is evaluated with ``grid_sample`` (bilinear; rows wrap at the
seam), so the image is differentiable in the polar power *and* in ``ξ``.

**Doppler range shift.** On an up-chirp row a static target at range ``r`` appears at
``r + β u_j``, on a down-chirp row at ``r − β u_j``, ``u_j = v_x cos a_j + v_y sin a_j``
(the closing speed). With ``ξ`` known each row is resampled along range,
``corrected_j(r) = observed_j(r + c_j β u_j)`` (``c_j = ±1``, 0 for rows without
modulation), before the projection; neighbouring rows then agree again (the
``full-scan`` zig-zag is removed).

At ``ξ = 0`` both steps reduce to the plain projection of
:mod:`fusionodom.radar.cartesian` (the same pixel geometry).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np
import torch
import torch.nn.functional as nnf
from numpy.typing import NDArray
from torch import Tensor

from fusionodom.core import RadarScan
from fusionodom.errors import CheckedSettings, ConfigError, setting
from fusionodom.radar.cartesian import CartesianGeometry

__all__ = [
    "VELOCITY_SOURCES",
    "DeskewSettings",
    "PolarTiming",
    "twist_pose",
    "doppler_range_correction",
    "compensated_cartesian",
    "scan_timing",
    "compensate_rows",
]

VELOCITY_SOURCES = ("auto", "doppler", "previous")


@dataclass(frozen=True, kw_only=True)
class DeskewSettings(CheckedSettings):
    """Motion compensation of the scan image.

    Attributes:
        enabled: de-skew every azimuth to the scan's reference time (its timestamp).
        doppler_shift: correct each row's ±βu range shift (needs the velocity and the
            rows' chirp signs; rows without modulation are left alone).
        velocity_source: where the body velocity comes from: ``"doppler"`` (the Doppler
            velocity of the same scan; scans without modulation are not compensated),
            ``"previous"`` (the matcher's previous estimate, as a constant twist) or
            ``"auto"`` (Doppler when the scan is modulated, else the previous estimate).
            The yaw rate always comes from the previous estimate.
        refine: one more pass: re-image the current scan with the twist of the new
            estimate (its yaw rate; Doppler's linear velocity where available) and match
            again (about doubles the per-scan cost).
        refine_min_yaw_rate_deg_s: refine only when the new estimate's yaw rate differs
            from the one the current scan was imaged with by more than this (°/s; a yaw
            rate off by δ turns the image by about δ·T/2 over a sweep of T s); scans
            imaged without Doppler velocity or before any estimate always refine. 0:
            always refine. Default 0.25 °/s: on simulated campus and mixed routes (seed 2)
            the same accuracy as always refining at about two thirds of the matcher's
            time (docs/estimators.md).
        fused_prior: in a pipeline, predict the next scan's twist from the *fused*
            estimate of the last pair (the pipeline calls
            ``CorrelativeEstimator.observe_fused``) rather than from the matcher's own.
            Off by default: it made no difference on campus and mixed routes (seed 2,
            with ``doppler`` + ``softmax``: the velocity comes from Doppler and the fused
            yaw is the matcher's own), and with it on the matcher's estimates depend on
            the fuser, so ``pipeline.compare`` cannot share them between methods.
        iterations: fixed-point iterations of the row search (2–3 suffice).
        lookahead: 1 (default): de-skew each scan with the twist of its *own* sweep,
            read from the pairs on both sides of it, when the caller passes the next
            scan (``upcoming``; log replay does): a one-scan fixed-lag smoother, one scan
            of latency. 0: the causal prediction from the last pair (streaming). Pairs
            without an upcoming scan (the last of a log, a streaming call) get the
            causal estimate, flagged in the estimate's ``info``. Measured (seed 1,
            campus / start of mixed): yaw RMS 0.114° / 0.138° → 0.068° / 0.081°, at
            one more image and match per scan (docs/estimators.md).
    """

    option_label: ClassVar[str] = "deskew"

    enabled: bool = True
    doppler_shift: bool = True
    velocity_source: str = setting("auto", choices=VELOCITY_SOURCES)
    refine: bool = True
    refine_min_yaw_rate_deg_s: float = setting(0.25, at_least=0, note="°/s")
    fused_prior: bool = False
    iterations: int = setting(3, at_least=1, at_most=10, integer=True)
    lookahead: int = setting(1, at_least=0, at_most=1, integer=True)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.lookahead and self.fused_prior:
            raise ConfigError(
                "deskew lookahead=1 (the default) and fused_prior=True cannot be combined: "
                "the lookahead previews the pair after the one being fused; set "
                "lookahead=0 for fused_prior"
            )

    @property
    def active(self) -> bool:
        """Whether either compensation is on."""
        return self.enabled or self.doppler_shift


@dataclass(frozen=True, eq=False)
class PolarTiming:
    """Geometry and timing of a scan's rows (what the compensation needs).

    Attributes:
        azimuths: ``(A,)`` azimuth of each row (rad, monotonic modulo 2π).
        times_s: ``(A,)`` time of each row relative to the reference time (s).
        chirp: ``(A,)`` +1 up-chirp, −1 down-chirp, 0 unmodulated.
        bin_size_m: range-bin size (m).
        range_offset_m: range of bin 0's lower edge (m).
        beta_s: Doppler constant β (s).
    """

    azimuths: NDArray[np.float64]
    times_s: NDArray[np.float64]
    chirp: NDArray[np.int8]
    bin_size_m: float
    range_offset_m: float
    beta_s: float

    def __post_init__(self) -> None:
        a = np.asarray(self.azimuths).size
        if np.asarray(self.times_s).size != a or np.asarray(self.chirp).size != a or a < 2:
            raise ConfigError("PolarTiming needs azimuths, times_s and chirp of one length >= 2")


def twist_pose(twist: Tensor, tau: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """``exp(τ ξ)`` for a ``(3,)`` twist and times ``τ`` (any shape): ``(x, y, θ)``."""
    th = twist[2] * tau
    small = th.abs() < 1e-6
    safe = torch.where(small, torch.ones_like(th), th)
    a = torch.where(small, 1.0 - th * th / 6.0, torch.sin(safe) / safe)
    b = torch.where(small, th / 2.0, (1.0 - torch.cos(safe)) / safe)
    rx, ry = twist[0] * tau, twist[1] * tau
    return a * rx - b * ry, b * rx + a * ry, th


def doppler_range_correction(polar: Tensor, timing: PolarTiming, twist: Tensor) -> Tensor:
    """Rows resampled along range so that ``out_j(r) = polar_j(r + c_j β u_j)``.

    Args:
        polar: ``(A, B)`` power rows.
        timing: the rows' azimuths and chirp signs, and β.
        twist: ``(3,)`` body twist (only ``v_x, v_y`` matter).
    """
    a, nb = polar.shape
    az = torch.as_tensor(np.asarray(timing.azimuths), dtype=polar.dtype, device=polar.device)
    c = torch.as_tensor(np.asarray(timing.chirp), dtype=polar.dtype, device=polar.device)
    u = twist[0].to(polar.dtype) * torch.cos(az) + twist[1].to(polar.dtype) * torch.sin(az)
    shift = c * timing.beta_s * u / timing.bin_size_m  # bins, (A,)
    i = torch.arange(nb, device=polar.device, dtype=polar.dtype)
    gx = (i[None, :] + shift[:, None]) / max(nb - 1, 1) * 2.0 - 1.0
    gy = torch.arange(a, device=polar.device, dtype=polar.dtype) / max(a - 1, 1) * 2.0 - 1.0
    grid = torch.stack([gx, gy[:, None].expand(a, nb)], -1)[None]
    return nnf.grid_sample(
        polar[None, None], grid, mode="bilinear", padding_mode="zeros", align_corners=True
    )[0, 0]


def _row_index(ang: Tensor, a0: float, step: float, a: int) -> Tensor:
    return torch.remainder((ang - a0) / step, float(a))


def compensated_cartesian(
    polar: Tensor,
    timing: PolarTiming,
    geometry: CartesianGeometry,
    twist: Tensor,
    *,
    deskew: bool = True,
    doppler_shift: bool = True,
    iterations: int = 3,
) -> Tensor:
    """``(N, N)`` Cartesian image of ``(A, B)`` polar rows in the reference frame.

    Args:
        polar: ``(A, B)`` power rows (torch, float; gradients flow to it).
        timing: the rows' azimuths, times, chirp signs and range geometry.
        geometry: output image (``x = (c − row)·res`` forward, ``y = (col − c)·res`` right).
        twist: ``(3,)`` constant body twist ``(v_x, v_y, ω)`` over the sweep (m/s, m/s,
            rad/s, ω clockwise from above); gradients flow to it.
        deskew: undo the motion during the sweep.
        doppler_shift: undo the per-row ±βu range shift first.
        iterations: fixed-point iterations of the row search.

    Returns:
        ``(N, N)`` image, 0 beyond the last bin.
    """
    n_rows = np.asarray(timing.azimuths).size
    if polar.ndim != 2 or polar.shape[0] != n_rows:
        raise ConfigError(f"polar image {tuple(polar.shape)} does not match {n_rows} rows")
    if twist.shape != (3,):
        raise ConfigError(f"twist must be a (3,) tensor (v_x, v_y, ω), got {tuple(twist.shape)}")
    dtype, dev = polar.dtype, polar.device
    twist = twist.to(device=dev, dtype=dtype)
    if doppler_shift:
        polar = doppler_range_correction(polar, timing, twist)
    a, nb = polar.shape
    az = np.unwrap(np.asarray(timing.azimuths, dtype=np.float64))
    a0 = float(az[0])
    step = float(np.mean(np.diff(az)))
    idx = np.arange(a, dtype=np.float64)
    # Row time as a linear function of the fractional row index (a least-squares fit
    # absorbs timestamp jitter; at 10 m/s 100 µs of jitter is 1 mm).
    slope, t0 = np.polyfit(idx, np.asarray(timing.times_s, dtype=np.float64), 1)
    c = geometry.coords()
    xs = torch.as_tensor(-c, dtype=dtype, device=dev)[:, None].expand(geometry.size, geometry.size)
    ys = torch.as_tensor(c, dtype=dtype, device=dev)[None, :].expand(geometry.size, geometry.size)
    v = _row_index(torch.atan2(ys, xs), a0, step, a)
    px, py = xs, ys
    if deskew:
        for _ in range(iterations):
            tau = float(t0) + float(slope) * v
            tx, ty, th = twist_pose(twist, tau)
            dx, dy = xs - tx, ys - ty
            cs, sn = torch.cos(th), torch.sin(th)
            px, py = cs * dx + sn * dy, -sn * dx + cs * dy  # R(θ)ᵀ (q − t)
            v = _row_index(torch.atan2(py, px), a0, step, a)
    rng = torch.sqrt(px * px + py * py + 1e-12)
    u = (rng - timing.range_offset_m) / timing.bin_size_m - 0.5
    padded = torch.cat([polar[-1:], polar, polar[:1]], 0)
    gx = u / max(nb - 1, 1) * 2.0 - 1.0
    gy = (v + 1.0) / (a + 1) * 2.0 - 1.0
    grid = torch.stack([gx, gy], -1)[None]
    return nnf.grid_sample(
        padded[None, None], grid, mode="bilinear", padding_mode="zeros", align_corners=True
    )[0, 0]


def scan_timing(scan: RadarScan, rows: NDArray[np.intp] | None = None) -> PolarTiming:
    """The :class:`PolarTiming` of ``scan``'s ``rows`` (all rows by default).

    Row times are relative to ``scan.timestamp``, the scan's reference time.
    """
    rows = np.arange(scan.num_azimuths) if rows is None else np.asarray(rows)
    return PolarTiming(
        azimuths=scan.azimuths[rows],
        times_s=(scan.timestamps[rows] - scan.timestamp) * 1e-6,
        chirp=scan.chirp[rows],
        bin_size_m=scan.bin_size_m,
        range_offset_m=scan.range_offset_m,
        beta_s=scan.doppler_beta_s,
    )


def compensate_rows(
    scan: RadarScan,
    polar: NDArray[np.floating],
    rows: NDArray[np.intp],
    geometry: CartesianGeometry,
    twist: NDArray[np.float64],
    settings: DeskewSettings,
    bin_size_m: float | None = None,
    range_offset_m: float | None = None,
) -> NDArray[np.float32]:
    """``(N, N)`` compensated Cartesian image of ``polar[rows]`` (numpy in, numpy out).

    ``bin_size_m`` / ``range_offset_m`` describe ``polar``'s columns when they differ
    from the scan's (decimated rows); the row timing comes from ``scan``.
    """
    timing = scan_timing(scan, rows)
    if bin_size_m is not None:
        timing = replace(timing, bin_size_m=float(bin_size_m))
    if range_offset_m is not None:
        timing = replace(timing, range_offset_m=float(range_offset_m))
    img = compensated_cartesian(
        torch.from_numpy(np.ascontiguousarray(polar[rows], dtype=np.float32)),
        timing,
        geometry,
        torch.as_tensor(np.asarray(twist, dtype=np.float64)),
        deskew=settings.enabled,
        doppler_shift=settings.doppler_shift,
        iterations=settings.iterations,
    )
    return img.numpy()
