"""``radar_config.json``: the sensor facts a log needs beyond its PNGs."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

from fusionodom.core import navtech
from fusionodom.errors import CheckedSettings, setting

__all__ = ["RadarConfig", "CHIRP_CONVENTIONS", "CONFIG_FILENAME"]

CONFIG_FILENAME = "radar_config.json"

#: How the per-azimuth modulation is known: row parity (rows counted from 0),
#: byte 10 of each row (255 = up, newer Boreas data), no modulation, or detected.
CHIRP_CONVENTIONS = ("even_up", "odd_up", "byte10", "none", "auto")


@dataclass(frozen=True, kw_only=True)
class RadarConfig(CheckedSettings):
    """Sensor configuration of one log; missing keys take Navtech CTS350-X defaults.

    Attributes:
        bin_size_m: range-bin size (m); CTS350-X: 0.0438.
        range_offset_m: range of bin 0's lower edge (m).
        encoder_size: encoder counts per revolution (azimuth = count / size · 2π).
        doppler_beta_s: Doppler constant β (s): apparent range shift per m/s.
        chirp: one of :data:`CHIRP_CONVENTIONS`.

    """

    bin_size_m: float = setting(navtech.BIN_SIZE_M, above=0)
    range_offset_m: float = setting(navtech.RANGE_OFFSET_M)
    encoder_size: int = setting(
        navtech.ENCODER_SIZE, above=0, at_most=65536, integer=True, note="a uint16 count"
    )
    doppler_beta_s: float = setting(navtech.DOPPLER_BETA_S)
    chirp: str = setting("auto", choices=CHIRP_CONVENTIONS)

    @classmethod
    def load(cls, log_dir: str | Path) -> RadarConfig:
        """Read ``LOG_DIR/radar_config.json`` (with its ``"dataset"`` preset, if any).

        Keys the file omits take the preset's values, else the defaults; see
        :func:`fusionodom.io.datasets.resolve_radar_config` for where each came from.
        """
        from fusionodom.io.datasets import resolve_radar_config  # the one reader of the file

        return resolve_radar_config(log_dir).config

    def save(self, log_dir: str | Path) -> Path:
        """Write ``LOG_DIR/radar_config.json`` and return its path."""
        path = Path(log_dir) / CONFIG_FILENAME
        path.write_text(json.dumps(asdict(self), indent=2) + "\n")
        return path
