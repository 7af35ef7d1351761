"""The one rule for the time order of a scan stream.

Every consumer of consecutive scans (the pipeline, every estimator, every fuser)
requires strictly increasing timestamps. A non-increasing timestamp is the caller's
error and raises :class:`~fusionodom.errors.ScanOrderError`; it is never turned into
an invalid estimate (that would coast silently) and never reported as anything else.
"""

from __future__ import annotations

import math

from fusionodom.errors import ScanOrderError

__all__ = ["check_scan_order", "check_dt"]


def check_scan_order(previous_us: int, current_us: int, where: str) -> float:
    """Seconds from ``previous_us`` to ``current_us``, which must be strictly later.

    Args:
        previous_us: timestamp of the earlier scan (µs).
        current_us: timestamp of the later scan (µs).
        where: who checks (an estimator or file name), for the message.

    Raises:
        ScanOrderError: ``current_us <= previous_us``.
    """
    if not int(current_us) > int(previous_us):
        raise ScanOrderError(
            f"{where}: scan {int(current_us)} µs is not later than the previous scan "
            f"{int(previous_us)} µs (dt = {(int(current_us) - int(previous_us)) / 1e6:g} s); "
            "scans must be given in time order"
        )
    return (int(current_us) - int(previous_us)) / 1e6


def check_dt(dt: float, where: str) -> float:
    """``dt`` (s) if it is a positive finite number, as fusers receive it.

    Raises:
        ScanOrderError: ``dt`` is zero, negative or not finite.
    """
    try:
        d = float(dt)
    except (TypeError, ValueError):
        d = math.nan
    if not (math.isfinite(d) and d > 0):
        raise ScanOrderError(
            f"{where}: got dt = {dt!r} s; dt must be positive (scans must be given in time order)"
        )
    return d
