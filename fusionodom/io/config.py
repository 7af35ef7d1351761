"""``radar_config.json``: the sensor facts a log needs beyond its PNGs."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

from fusionodom.core import navtech
from fusionodom.errors import ConfigError, check_choice

__all__ = ["RadarConfig", "CHIRP_CONVENTIONS", "CONFIG_FILENAME"]

CONFIG_FILENAME = "radar_config.json"

#: How the per-azimuth modulation is known: row parity (rows counted from 0),
#: byte 10 of each row (255 = up, newer Boreas data), no modulation, or detected.
CHIRP_CONVENTIONS = ("even_up", "odd_up", "byte10", "none", "auto")


def _is_number(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


@dataclass(frozen=True, kw_only=True)
class RadarConfig:
    """Sensor configuration of one log; missing keys take Navtech CTS350-X defaults.

    Attributes:
        bin_size_m: range-bin size (m); CTS350-X: 0.0438.
        range_offset_m: range of bin 0's lower edge (m).
        encoder_size: encoder counts per revolution (azimuth = count / size · 2π).
        doppler_beta_s: Doppler constant β (s): apparent range shift per m/s.
        chirp: one of :data:`CHIRP_CONVENTIONS`.

    """

    bin_size_m: float = navtech.BIN_SIZE_M
    range_offset_m: float = navtech.RANGE_OFFSET_M
    encoder_size: int = navtech.ENCODER_SIZE
    doppler_beta_s: float = navtech.DOPPLER_BETA_S
    chirp: str = "auto"

    def __post_init__(self) -> None:
        if not (_is_number(self.bin_size_m) and 0 < self.bin_size_m < math.inf):
            raise ConfigError(f"bin_size_m must be a positive number, got {self.bin_size_m!r}")
        if not (
            isinstance(self.encoder_size, int)
            and not isinstance(self.encoder_size, bool)
            and 0 < self.encoder_size <= 65536  # a uint16 count (bytes 8-9 of each row)
        ):
            raise ConfigError(
                f"encoder_size must be a positive integer up to 65536, got {self.encoder_size!r}"
            )
        if not (_is_number(self.doppler_beta_s) and math.isfinite(self.doppler_beta_s)):
            raise ConfigError(
                f"doppler_beta_s must be a finite number, got {self.doppler_beta_s!r}"
            )
        if not (_is_number(self.range_offset_m) and math.isfinite(self.range_offset_m)):
            raise ConfigError(f"range_offset_m must be a number, got {self.range_offset_m!r}")
        check_choice("chirp", self.chirp, CHIRP_CONVENTIONS)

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
