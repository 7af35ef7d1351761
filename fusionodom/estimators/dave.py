"""``dave``: DAVE-NN, the motion of the sensor read from one scan's Doppler zig-zag.

A trained network (``fusionodom train dave``; see :mod:`.learned.dave_net`) turns
each scan into three logit vectors over fixed bins of ``t_x``, ``t_y`` and ``θ``, the
motion *during that scan's own sweep*: from its first azimuth ``T_k`` to the next
scan's ``T_{k+1}``, the interval its zig-zag measures. The network output of a scan
is computed once and reused when the scan is ``previous`` in the next call.

The pair ``(k−1, k)`` covers ``[T_{k−1}, T_k]``. As in the ``doppler`` estimator
(:mod:`.velocity.interval`), each scan's motion is read as a mean rate over its sweep,
attributed to mid-sweep, ``v_j = E_j / P_j`` (``P_j`` the sweep period, ``E_j`` the
soft-argmax mean of its bins), and integrated over the pair's interval:

    t = Δt · [(1 − λ) v_{k−1} + λ v_k],   var = Δt² [(1 − λ)² σ²_{k−1}/P² + λ² σ²_k/P²],

with σ² the calibrated variance of the bin distribution and λ the
interpolation weight (≈ 0 at a steady 4 Hz: the pair's interval *is* scan k−1's
sweep). θ follows the same rule. The grids ``"tx"``, ``"ty"``, ``"theta"`` are the
log-probabilities of the two scans' bin distributions, rescaled to the pair's
interval and resampled onto the network's supports, combined with weights
``(1 − λ, λ)``: at λ = 0 they are scan k−1's logits exactly, which is what the
``softmax`` fuser reads as DAVE-NN's ``l_x`` in the paper.

Calibration (:mod:`.learned.calibration`, fitted on the validation logs after
training and stored in the checkpoint): the grids are the log-probabilities of
``softmax(logits / T)``; each scan's mean is the network's soft-argmax at ``T = 1`` (the
output training fitted) and its variance ``var_scale · v + var_floor`` (``v`` the
spread of the network's own distribution). A checkpoint without a calibration uses the
raw distribution and warns. The default ``softmax`` fuser standardises the grids, so
the temperature does not change its weights (standardising removes the factor 1/T).

A scan without up/down modulation cannot be served and raises
:class:`~fusionodom.errors.EstimatorError` with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import torch
from numpy.typing import NDArray

from fusionodom.core import Estimate, RadarScan, ScoreGrid1D, invalid_estimate
from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.core.grids import grid_moments
from fusionodom.core.options import resolve_config
from fusionodom.errors import CheckedSettings, ConfigError, setting
from fusionodom.estimators.doppler import VelocityFit, integrate_interval
from fusionodom.estimators.learned import (
    AXES,
    dave_input,
    load_dave,
    resolve_device,
)
from fusionodom.estimators.scan_cache import ScanCache
from fusionodom.registry import register_estimator

__all__ = ["DAVE_ROTATION", "DaveConfig", "DaveEstimator", "ScanMotion", "sweep_period_us"]

#: Choices of :attr:`DaveConfig.rotation`.
DAVE_ROTATION = ("unobserved", "network")


@dataclass(frozen=True, kw_only=True)
class DaveConfig(CheckedSettings):
    """Configuration of the ``dave`` estimator.

    Attributes:
        checkpoint: path of a checkpoint from ``fusionodom train dave`` (required).
        device: ``cpu``, ``cuda`` or ``auto``.
        cache_size: number of scans whose network output is kept.
        rotation: what the estimate's θ variance says. ``"unobserved"`` (default): the
            network's θ is kept as the mean and in ``grids["theta"]``, but its variance is
            ``UNOBSERVED_VARIANCE``, because a scan's Doppler zig-zag carries no yaw rate
            (paper, Sec. V-D) and the network's θ distribution claims what it cannot
            know: after the ``cpu`` training it reported σ ≈ 0.002 rad while ~0.1 rad
            off in turns, and the ``kalman`` fuser followed it (validation log mixed,
            seed 2001: 4.96 % against 1.19 % with θ unobserved). ``"network"``: the
            bin distribution's variance, as for ``t_x`` and ``t_y``.
    """

    option_label: ClassVar[str] = "dave option"

    checkpoint: str | None = None
    device: str = "cpu"
    cache_size: int = 4
    rotation: str = setting("unobserved", choices=DAVE_ROTATION)

    def __post_init__(self) -> None:
        if self.checkpoint is None:
            raise ConfigError(
                "the dave estimator needs a trained network: give checkpoint=PATH (or "
                "`--checkpoint dave=PATH` on the command line); train one with "
                "`fusionodom train dave`"
            )
        super().__post_init__()
        object.__setattr__(self, "checkpoint", str(self.checkpoint))
        resolve_device(self.device)


@dataclass(frozen=True, eq=False)
class ScanMotion:
    """DAVE-NN's reading of one scan: its motion over its own sweep.

    Attributes:
        logits: ``(3, bins)`` logits of ``t_x`` (m), ``t_y`` (m), ``θ`` (rad), divided by
            the calibration's temperatures.
        mean: ``(3,)`` soft-argmax means over the sweep (network output, ``T = 1``).
        var: ``(3,)`` calibrated variances (from the bin distributions' spreads
            + bin²/12).
        mid_us: mid-sweep time (µs), where the rate ``mean / period`` is attributed.
        period_us: the sweep period ``P`` (µs).
    """

    logits: NDArray[np.float64]
    mean: NDArray[np.float64]
    var: NDArray[np.float64]
    mid_us: float
    period_us: float


def sweep_period_us(scan: RadarScan) -> float:
    """The rotation period of ``scan`` (µs): its row span times ``A / (A − 1)``."""
    a = scan.num_azimuths
    span = float(scan.timestamps[-1] - scan.timestamps[0])
    return span * a / (a - 1) if a > 1 and span > 0 else float("nan")


@register_estimator("dave")
class DaveEstimator:
    """DAVE-NN as an :class:`Estimator` (see the module docstring).

    Args:
        config: a :class:`DaveConfig`; keyword ``overrides`` replace its fields
            (``DaveEstimator(checkpoint="dave.pt", device="auto")``).
    """

    name = "dave"
    checkpoint_option = "checkpoint"

    def __init__(self, *, config: DaveConfig | None = None, **overrides: Any) -> None:
        self.config = resolve_config(DaveConfig, config, overrides, "dave estimator")
        self.device = resolve_device(self.config.device)
        net, self.input_config, self.calibration = load_dave(self.config.checkpoint)
        self.net = net.to(self.device).eval()
        self.supports = net.config.supports().double().numpy()
        self._cache: ScanCache[ScanMotion] = ScanCache(self.config.cache_size)

    def motion(self, scan: RadarScan) -> ScanMotion:
        """The (cached) network reading of ``scan``."""
        return self._cache.get(scan, self._motion)

    def _motion(self, scan: RadarScan) -> ScanMotion:
        x = torch.from_numpy(dave_input(scan, self.input_config))[None].to(self.device)
        with torch.inference_mode():
            logits = self.net(x)[0].double().cpu().numpy()
        mv = [grid_moments(self.supports[i], logits[i]) for i in range(len(AXES))]
        cal = [self.calibration.axis(i) for i in range(len(AXES))]
        return ScanMotion(
            logits=logits / np.array([c.temperature for c in cal])[:, None],
            mean=np.array([m for m, _ in mv]),
            var=np.array([c.variance(v) for c, (_, v) in zip(cal, mv, strict=True)]),
            mid_us=float(np.mean(scan.timestamps)),
            period_us=sweep_period_us(scan),
        )

    def _grid(
        self, i: int, motions: list[ScanMotion], weights: list[float], dt_us: float
    ) -> ScoreGrid1D:
        s = self.supports[i]
        logp = np.zeros_like(s)
        for m, w in zip(motions, weights, strict=True):
            if w == 0.0:
                continue
            lp = m.logits[i] - np.max(m.logits[i])
            lp = lp - np.log(np.sum(np.exp(lp)))
            # Bin values are motions over P; over Δt they are scaled by Δt / P.
            logp += w * np.interp(s, s * dt_us / m.period_us, lp)
        return ScoreGrid1D(s, logp)

    def estimate(self, previous: RadarScan | None, current: RadarScan) -> Estimate:
        """Motion of ``current`` in ``previous``'s frame over their timestamps."""
        if previous is None:
            return invalid_estimate(self.name, "no previous scan")
        if not current.timestamp > previous.timestamp:
            return invalid_estimate(
                self.name,
                f"scan timestamps must increase (previous {previous.timestamp}, "
                f"current {current.timestamp})",
            )
        prev, cur = self.motion(previous), self.motion(current)
        if not (np.isfinite(prev.period_us) and np.isfinite(cur.period_us)):
            return invalid_estimate(self.name, "a scan has no per-row timing (sweep period)")
        t0, t1 = int(previous.timestamp), int(current.timestamp)
        mean, var = np.zeros(3), np.zeros(3)
        lam = 0.0
        for i in range(3):
            fits = [
                VelocityFit(True, np.array([m.mean[i] / m.period_us * 1e6, 0.0]),
                            np.diag([m.var[i] / (m.period_us * 1e-6) ** 2, 1.0]),
                            m.mid_us, 1, 1, 0.0, np.zeros(0))
                for m in (prev, cur)
            ]
            motion = integrate_interval(fits[0], fits[1], t0, t1)
            if motion is None:  # cannot happen with two valid fits
                return invalid_estimate(self.name, "no usable network output")
            mean[i] = motion.translation[0]
            var[i] = motion.cov[0, 0]
            lam = motion.weight_current
        if self.config.rotation == "unobserved":
            var[2] = UNOBSERVED_VARIANCE
        dt = float(t1 - t0)
        grids = {
            axis: self._grid(i, [prev, cur], [1.0 - lam, lam], dt) for i, axis in enumerate(AXES)
        }
        info: dict[str, object] = {
            "weight_current": lam,
            "dt_s": dt * 1e-6,
            "input": self.input_config.kind,
            "checkpoint": self.config.checkpoint,
            "calibration": self.calibration.describe(),
            "theta": "from the network's θ head; Doppler does not observe rotation (paper, "
            f"Sec. V-D); variance: {self.config.rotation}",
        }
        for tag, m in (("", cur), ("_prev", prev)):
            for i, axis in enumerate(AXES):
                info[f"sweep_{axis}{tag}"] = float(m.mean[i])
        return Estimate(mean=mean, cov=np.diag(var), name=self.name, grids=grids, info=info)
