"""Raw PNG rows + a log's config → a :class:`RadarScan` (azimuths, chirp per row)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from fusionodom.core import RadarScan
from fusionodom.core.scan import CHIRP_DOWN, CHIRP_UP
from fusionodom.errors import LogFormatError
from fusionodom.io.config import RadarConfig
from fusionodom.io.polar_png import PolarRows

__all__ = ["scan_from_rows", "chirp_from_convention", "flags_alternate"]


def chirp_from_convention(convention: str, flags: NDArray[np.uint8]) -> NDArray[np.int8]:
    """Per-row chirp (+1 up, −1 down, 0 unknown) for a resolved convention."""
    n = flags.size
    rows = np.arange(n)
    if convention == "even_up":
        return np.where(rows % 2 == 0, CHIRP_UP, CHIRP_DOWN).astype(np.int8)
    if convention == "odd_up":
        return np.where(rows % 2 == 1, CHIRP_UP, CHIRP_DOWN).astype(np.int8)
    if convention == "byte10":
        return np.where(flags == 255, CHIRP_UP, CHIRP_DOWN).astype(np.int8)
    return np.zeros(n, dtype=np.int8)


def flags_alternate(flags: NDArray[np.uint8]) -> bool:
    """Whether byte 10 alternates 0/255 row by row (a chirp flag, not a valid flag)."""
    f = np.asarray(flags)
    return bool(f.size >= 2 and np.all(np.isin(f, (0, 255))) and np.all(f[1:] != f[:-1]))


def scan_from_rows(
    rows: PolarRows,
    config: RadarConfig,
    timestamp: int,
    source: str | None = None,
    chirp_convention: str | None = None,
) -> RadarScan:
    """Build a :class:`RadarScan` from raw PNG rows and a log's config.

    Args:
        rows: the decoded PNG.
        config: the log's sensor settings.
        timestamp: the scan's timestamp (µs), i.e. its file name.
        source: where the rows came from (for messages).
        chirp_convention: the resolved convention when ``config.chirp`` is ``auto``;
            ``None`` resolves ``auto`` from byte 10 only (alternating → byte10, else none).

    """
    where = source or str(timestamp)
    d = np.diff(rows.timestamps)
    if np.any(d < 0):
        k = int(np.flatnonzero(d < 0)[0])
        raise LogFormatError(
            f"{where}: azimuth timestamps go backwards at row {k + 1} "
            f"({rows.timestamps[k]} → {rows.timestamps[k + 1]}); the file is corrupt"
        )
    if np.any(rows.encoder >= config.encoder_size):
        raise LogFormatError(
            f"{where}: encoder counts up to {int(rows.encoder.max())} exceed encoder_size "
            f"{config.encoder_size}; set encoder_size in radar_config.json"
        )
    conv = config.chirp
    if conv == "auto":
        conv = chirp_convention or ("byte10" if flags_alternate(rows.flags) else "none")
    azimuths = rows.encoder.astype(np.float64) / config.encoder_size * 2.0 * np.pi
    return RadarScan(
        power=rows.power,
        azimuths=azimuths,
        timestamps=rows.timestamps,
        chirp=chirp_from_convention(conv, rows.flags),
        bin_size_m=float(config.bin_size_m),
        range_offset_m=float(config.range_offset_m),
        doppler_beta_s=float(config.doppler_beta_s),
        timestamp=int(timestamp),
        source=source,
        encoder=rows.encoder,
        flags=rows.flags,
        encoder_size=config.encoder_size,
    )
