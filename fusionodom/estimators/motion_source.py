"""Where the scan matcher's motion compensation gets the body velocity of each scan.

:class:`MotionSource` keeps, per estimator, the twist of its last estimate (the relative
pose divided by the scan interval, through the SE(2) logarithm) and, for modulated scans,
asks the Doppler velocity fit of the same scan (:func:`fusionodom.estimators.doppler.
scan_velocity`, made once per scan and shared with a ``doppler`` estimator of the same
configuration). The yaw rate always comes from the last estimate: Doppler does not
observe it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from fusionodom.core import RadarScan
from fusionodom.estimators.doppler import DopplerConfig, VelocityFit, scan_velocity
from fusionodom.estimators.scan_cache import shared_scan_value
from fusionodom.geometry import log
from fusionodom.radar.deskew import DeskewSettings

__all__ = ["MotionSource", "doppler_velocity"]


def doppler_velocity(scan: RadarScan, config: DopplerConfig) -> VelocityFit:
    """The Doppler velocity fit of ``scan`` under ``config``, computed once per scan.

    Shared with the ``doppler`` estimator (same key): when both run on a scan with the
    same configuration, the fit is made once.
    """
    return shared_scan_value(
        scan, ("doppler.scan_velocity", config), lambda s: scan_velocity(s, config)
    )


class MotionSource:
    """Body twists ``(v_x, v_y, ω)`` for scans, per :class:`DeskewSettings`.

    Args:
        settings: the compensation settings (``velocity_source``).
        doppler: the Doppler fit's configuration (defaults).
    """

    def __init__(self, settings: DeskewSettings, doppler: DopplerConfig | None = None) -> None:
        self.settings = settings
        self.doppler = doppler or DopplerConfig()
        self._last: NDArray[np.float64] | None = None
        self._last_scan_us: int | None = None
        self._cold: dict[int, bool] = {}
        self._used: dict[int, tuple[str, NDArray[np.float64] | None]] = {}

    def set_prior(self, twist: NDArray[np.float64] | None) -> None:
        """Use ``twist`` (e.g. from a fused estimate) where the previous estimate would go."""
        self._last = None if twist is None else np.asarray(twist, dtype=np.float64).copy()

    def start_pair(self, previous: RadarScan) -> None:
        """Forget the last twist unless the last estimate ended at ``previous`` (a stream)."""
        if self._last_scan_us is not None and int(previous.timestamp) != self._last_scan_us:
            self._last = None

    def twist(self, scan: RadarScan) -> NDArray[np.float64] | None:
        """The twist to compensate ``scan`` with, or ``None`` (no compensation)."""
        s = self.settings
        if not s.active:
            return None
        src, tw = "none", None
        if s.velocity_source in ("auto", "doppler") and scan.has_doppler:
            fit = doppler_velocity(scan, self.doppler)
            if fit.valid:
                w = 0.0 if self._last is None else float(self._last[2])
                src, tw = "doppler", np.array([fit.v[0], fit.v[1], w])
        if tw is None and s.velocity_source in ("auto", "previous") and self._last is not None:
            src, tw = "previous", self._last.copy()
        self._used[int(scan.timestamp)] = (src, tw)
        self._cold[int(scan.timestamp)] = self._last is None
        if len(self._cold) > 16:
            self._cold.pop(next(iter(self._cold)))
        if len(self._used) > 16:
            self._used.pop(next(iter(self._used)))
        return tw

    def sweep_twist(
        self, scan: RadarScan, pair_twist: NDArray[np.float64]
    ) -> tuple[str, NDArray[np.float64] | None]:
        """``(source, twist)`` of ``scan``'s own sweep, given the motion over it.

        A scan's rows run from its timestamp to the next scan's, so its sweep's motion
        is that of the pair ``(scan, next)``: ``pair_twist`` ``(v_x, v_y, ω)`` (the
        lookahead de-skew's smoothed estimate). The linear velocity comes from the
        scan's own Doppler fit where ``velocity_source`` allows and the fit is valid
        (as in :meth:`twist`), else from ``pair_twist``; the yaw rate always from it.
        ``source`` is ``"doppler+lookahead"`` or ``"lookahead"``; the twist is ``None``
        (source ``"none"``) without compensation or when ``pair_twist`` is not finite.
        """
        s = self.settings
        tw = np.array(pair_twist, dtype=np.float64)
        if not s.active or not np.all(np.isfinite(tw)):
            return "none", None
        if s.velocity_source in ("auto", "doppler") and scan.has_doppler:
            fit = doppler_velocity(scan, self.doppler)
            if fit.valid:
                tw[:2] = fit.v[:2]
                return "doppler+lookahead", tw
        if s.velocity_source == "doppler":
            return "none", None  # as twist(): "doppler" needs the scan's own fit
        return "lookahead", tw

    def imaged_yaw_rate(self, scan: RadarScan) -> float:
        """The yaw rate ``scan``'s latest image was de-skewed with (rad/s; 0 if none)."""
        _, tw = self._used.get(int(scan.timestamp), ("none", None))
        return 0.0 if tw is None or not self.settings.enabled else float(tw[2])

    def needs_refine(self, pose: NDArray[np.float64], dt_s: float, scan: RadarScan) -> bool:
        """Whether ``scan`` should be re-imaged after the estimate ``pose`` over ``dt_s``.

        Yes when it was imaged without a Doppler velocity or a yaw rate, or when the
        estimate's yaw rate differs from the one used by more than
        ``refine_min_yaw_rate_deg_s``.
        """
        src, tw = self._used.get(int(scan.timestamp), ("none", None))
        if src != "doppler" or self.cold(scan) or not (dt_s > 0 and np.all(np.isfinite(pose))):
            return True
        w = float(log(pose)[2]) / dt_s
        return bool(abs(np.rad2deg(w - tw[2])) > self.settings.refine_min_yaw_rate_deg_s)

    def cold(self, scan: RadarScan) -> bool:
        """Whether ``scan`` was compensated before any estimate (no yaw rate known)."""
        return self._cold.get(int(scan.timestamp), True)

    def observe(self, pose: NDArray[np.float64], dt_s: float, scan: RadarScan) -> None:
        """Record the estimate ``pose`` over ``dt_s`` seconds as the latest twist."""
        if dt_s > 0 and np.all(np.isfinite(pose)):
            self._last = log(pose) / dt_s
            self._last_scan_us = int(scan.timestamp)

    def info(self, scan: RadarScan) -> dict[str, Any]:
        """Diagnostics for an estimate whose current scan is ``scan``."""
        if not self.settings.active:
            return {}
        src, tw = self._used.get(int(scan.timestamp), ("none", None))
        out: dict[str, Any] = {"deskew_source": src}
        if tw is not None:
            out.update(deskew_vx=float(tw[0]), deskew_vy=float(tw[1]), deskew_yaw_rate=float(tw[2]))
        return out
