"""``RadarScan``: one full rotation of a scanning radar, in polar form."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from fusionodom.core import navtech
from fusionodom.errors import LogFormatError

__all__ = ["RadarScan", "CHIRP_UP", "CHIRP_DOWN", "CHIRP_UNKNOWN"]

CHIRP_UP = 1
CHIRP_DOWN = -1
CHIRP_UNKNOWN = 0


@dataclass(frozen=True, eq=False)
class RadarScan:
    """One radar scan (one rotation) in polar form, as stored in a Navtech log.

    Frames and units follow ``docs/conventions.md``: azimuth ``a`` is measured clockwise
    from the sensor's forward axis seen from above, so a return at range ``r`` lies at
    ``(r cos a, r sin a)`` in the sensor frame (x forward, y right). Bin ``i`` covers the
    ranges around its centre ``range_offset_m + (i + 0.5) * bin_size_m``.

    Attributes:
        power: ``(A, B)`` uint8 log-power, one row per azimuth, as stored on disk.
        azimuths: ``(A,)`` float64 azimuth of each row (rad, in ``[0, 2π)``).
        timestamps: ``(A,)`` int64 UNIX time of each row (µs).
        chirp: ``(A,)`` int8 modulation of each row: +1 up-chirp (apparent range
            ``r + β·u``), −1 down-chirp (``r − β·u``), 0 unknown / no modulation.
        bin_size_m: range-bin size (m).
        range_offset_m: range of bin 0's lower edge (m), usually 0 or slightly negative.
        doppler_beta_s: Doppler constant β (s): range shift per m/s of radial velocity.
        timestamp: the scan's own timestamp (µs), the file name in a log.
        source: file the scan was read from, or ``None`` for an in-memory scan.
        encoder: ``(A,)`` uint16 encoder counts as stored (kept for bit-exact writing).
        flags: ``(A,)`` uint8 byte-10 values as stored (valid flag or chirp flag).
        encoder_size: encoder counts per revolution (5600 for Navtech).

    """

    power: NDArray[np.uint8]
    azimuths: NDArray[np.float64]
    timestamps: NDArray[np.int64]
    chirp: NDArray[np.int8]
    bin_size_m: float
    range_offset_m: float
    doppler_beta_s: float
    timestamp: int
    source: str | None = None
    encoder: NDArray[np.uint16] | None = field(default=None, repr=False)
    flags: NDArray[np.uint8] | None = field(default=None, repr=False)
    encoder_size: int = navtech.ENCODER_SIZE

    def __post_init__(self) -> None:
        where = f" (scan {self.source})" if self.source else ""
        p = self.power
        if not isinstance(p, np.ndarray) or p.dtype != np.uint8 or p.ndim != 2:
            raise LogFormatError(f"power must be a 2-D uint8 array{where}")
        a = p.shape[0]
        for name in ("azimuths", "timestamps", "chirp"):
            v = getattr(self, name)
            if np.asarray(v).shape != (a,):
                raise LogFormatError(
                    f"{name} must have one entry per azimuth row ({a}), "
                    f"got shape {np.asarray(v).shape}{where}"
                )
        for name in ("encoder", "flags"):
            v = getattr(self, name)
            if v is not None and np.asarray(v).shape != (a,):
                raise LogFormatError(f"{name} must have shape ({a},){where}")
        if not self.bin_size_m > 0:
            raise LogFormatError(f"bin_size_m must be positive, got {self.bin_size_m}{where}")
        if not np.isfinite(self.doppler_beta_s):
            raise LogFormatError(f"doppler_beta_s must be finite{where}")
        # Freeze the arrays too: a frozen dataclass holding writable arrays is not frozen.
        for name in ("power", "azimuths", "timestamps", "chirp", "encoder", "flags"):
            v = getattr(self, name)
            if isinstance(v, np.ndarray):
                v.flags.writeable = False

    @property
    def num_azimuths(self) -> int:
        """Number of azimuth rows ``A``."""
        return int(self.power.shape[0])

    @property
    def num_bins(self) -> int:
        """Number of range bins ``B``."""
        return int(self.power.shape[1])

    @property
    def max_range_m(self) -> float:
        """Range of the far edge of the last bin (m)."""
        return self.range_offset_m + self.num_bins * self.bin_size_m

    @cached_property
    def power_float(self) -> NDArray[np.float32]:
        """``(A, B)`` float32 power in ``[0, 1]`` (stored value / 255), computed once."""
        out = self.power.astype(np.float32) / np.float32(255.0)
        out.flags.writeable = False
        return out

    @cached_property
    def ranges(self) -> NDArray[np.float64]:
        """``(B,)`` range of each bin centre (m)."""
        return self.range_offset_m + (np.arange(self.num_bins) + 0.5) * self.bin_size_m

    @property
    def has_doppler(self) -> bool:
        """Whether rows carry a known alternating up/down modulation."""
        return bool(np.any(self.chirp > 0) and np.any(self.chirp < 0))

    @property
    def duration_us(self) -> int:
        """Time between the first and the last azimuth (µs)."""
        return int(self.timestamps[-1] - self.timestamps[0])

    def with_chirp(self, chirp: NDArray[np.int8]) -> RadarScan:
        """Return a copy of this scan with another per-row chirp labelling."""
        from dataclasses import replace

        return replace(self, chirp=np.asarray(chirp, dtype=np.int8).copy())
