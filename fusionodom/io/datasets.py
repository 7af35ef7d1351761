"""Dataset presets: each public dataset's documented sensor facts, with their sources.

A log's :class:`~fusionodom.io.RadarConfig` is resolved in layers, and every value
remembers the layer it came from (``fusionodom info`` prints them)::

    CTS350-X defaults  <  preset (--dataset, or "dataset" in radar_config.json)
                       <  keys written in radar_config.json  <  a config given in code

A log with neither a ``radar_config.json`` nor a preset runs on the defaults, and
:func:`resolve_radar_config` says so in a warning: on a real Oxford download the
default bin size (0.0438 m) is 1.4 % off the SDK's 0.0432 m. The facts and their
sources are tabulated in ``docs/datasets.md``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, fields
from datetime import datetime, timezone
from pathlib import Path
from types import MappingProxyType

from fusionodom.core import navtech
from fusionodom.errors import ConfigError, LogFormatError, check_choice
from fusionodom.io.config import CONFIG_FILENAME, RadarConfig

__all__ = ["DatasetPreset", "PRESETS", "ResolvedConfig", "resolve_radar_config", "preset_names"]

DEFAULT_SOURCE = "default (Navtech CTS350-X, RadarConfig)"
#: Boreas changed its radar's range resolution on this date (pyboreas / DATA_REFERENCE.md).
BOREAS_RESOLUTION_CHANGE_US = int(datetime(2021, 9, 21, tzinfo=timezone.utc).timestamp() * 1e6)


@dataclass(frozen=True, kw_only=True)
class DatasetPreset:
    """The documented sensor facts of one dataset.

    Attributes:
        name: the preset's name (``--dataset NAME``).
        title: the dataset's full name.
        values: :class:`RadarConfig` field values (bin size in m, offset in m, β in s).
        sources: per field in ``values``, where the fact is documented.
        byte10: what byte 10 of each PNG row means in this dataset.
        shape: ``(azimuths, bins)`` of a scan as documented, or ``None`` if it varies.

    """

    name: str
    title: str
    values: Mapping[str, object]
    sources: Mapping[str, str]
    byte10: str
    shape: tuple[int, int] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "values", MappingProxyType(dict(self.values)))
        object.__setattr__(self, "sources", MappingProxyType(dict(self.sources)))

    def values_for(self, first_timestamp_us: int | None) -> dict[str, object]:
        """The preset's values for a log starting at ``first_timestamp_us``.

        Only Boreas depends on the date: its bins are 0.0596 m before 2021-09-21.
        """
        v = dict(self.values)
        if (
            self.name == "boreas"
            and first_timestamp_us is not None
            and first_timestamp_us < BOREAS_RESOLUTION_CHANGE_US
        ):
            v["bin_size_m"] = 0.0596
        return v


#: The CTS350-X values of the paper's sensor, which RDD and the simulator use.
_CTS350X = {
    "bin_size_m": navtech.BIN_SIZE_M,
    "range_offset_m": navtech.RANGE_OFFSET_M,
    "encoder_size": navtech.ENCODER_SIZE,
    "doppler_beta_s": navtech.DOPPLER_BETA_S,
}
_OXFORD_SDK = "Oxford Radar RobotCar SDK (hard-codes 0.0432 m per bin; the website says 4.38 cm)"
_BOREAS_REF = "Boreas DATA_REFERENCE.md / pyboreas"
_BURNETT = "Burnett et al., RA-L 2021, and the pyboreas default radar_doppler_beta"

PRESETS: Mapping[str, DatasetPreset] = MappingProxyType(
    {
        "oxford": DatasetPreset(
            name="oxford",
            title="Oxford Radar RobotCar (Navtech CTS350-X)",
            values={
                "bin_size_m": 0.0432,
                "range_offset_m": 0.0,
                "encoder_size": 5600,
                "doppler_beta_s": 0.049,
                "chirp": "none",
            },
            sources={
                "bin_size_m": _OXFORD_SDK,
                "range_offset_m": "Oxford Radar RobotCar SDK (no range offset applied)",
                "encoder_size": "Oxford Radar RobotCar SDK (azimuth = count / 5600 · 2π)",
                "doppler_beta_s": f"{_BURNETT} (unused: Oxford has no Doppler modulation)",
                "chirp": "Oxford Radar RobotCar: no alternating modulation; byte 10 is a "
                "valid flag",
            },
            byte10="valid flag (255 = measured, otherwise interpolated)",
            shape=(400, 3768),
        ),
        "boreas": DatasetPreset(
            name="boreas",
            title="Boreas (Navtech CIR304-H, then RAS6)",
            values={
                "bin_size_m": 0.04381,
                "range_offset_m": -0.31,
                "encoder_size": 5600,
                "doppler_beta_s": 0.049,
                "chirp": "auto",
            },
            sources={
                "bin_size_m": f"{_BOREAS_REF}: 0.04381 m from 2021-09-21, 0.0596 m before "
                "(chosen from the log's first timestamp)",
                "range_offset_m": f"{_BOREAS_REF}: range = bin · resolution − 0.31 m",
                "encoder_size": f"{_BOREAS_REF}: azimuth = encoder · π / 2800",
                "doppler_beta_s": _BURNETT,
                "chirp": f"{_BOREAS_REF}: byte 10 is the chirp flag (255 = up) in the "
                "Doppler-enabled data from late 2024; 'auto' detects it",
            },
            byte10="chirp flag (255 = up-chirp) in the Doppler-enabled data from late 2024",
            shape=None,
        ),
        "rdd": DatasetPreset(
            name="rdd",
            title="Radar Doppler Dataset (Rennie et al., Navtech CTS350-X)",
            values={**_CTS350X, "chirp": "auto"},
            sources={
                "bin_size_m": "Rennie et al. (the paper): CTS350-X, 3600 bins of 4.38 cm",
                "range_offset_m": "Rennie et al.: none stated",
                "encoder_size": "Navtech CTS350-X encoder (5600 counts per turn)",
                "doppler_beta_s": _BURNETT,
                "chirp": "Rennie et al.: alternating modulation on odd/even azimuths; which "
                "parity is up is not stated, so 'auto' detects it from the zig-zag",
            },
            byte10="not documented (the parity is detected from the data)",
            shape=(navtech.AZIMUTHS, navtech.BINS),
        ),
        "sim": DatasetPreset(
            name="sim",
            title="fusionodom simulate (default SensorConfig)",
            values={**_CTS350X, "chirp": "even_up"},
            sources={
                k: "fusionodom.sim.SensorConfig defaults (docs/simulator.md)"
                for k in ("bin_size_m", "range_offset_m", "encoder_size", "doppler_beta_s", "chirp")
            },
            byte10="valid flag (255) by default; chirp flag with --byte10 chirp",
            shape=(400, 3600),
        ),
    }
)


def preset_names() -> tuple[str, ...]:
    """The preset names, for ``--dataset`` choices."""
    return tuple(PRESETS)


def _preset(name: object, where: str) -> DatasetPreset:
    check_choice(f"{where}: dataset", name, PRESETS)
    return PRESETS[name]  # type: ignore[index]  # checked: one of its keys


@dataclass(frozen=True)
class ResolvedConfig:
    """A log's sensor settings and where each came from.

    Attributes:
        config: the settings.
        sources: per :class:`RadarConfig` field, a phrase naming its origin.
        dataset: the preset used, or ``None``.
        warnings: sentences to show the user (e.g. "defaults were used").

    """

    config: RadarConfig
    sources: Mapping[str, str]
    dataset: str | None
    warnings: tuple[str, ...] = ()


def _read_config_file(path: Path) -> dict[str, object]:
    try:
        data = json.loads(path.read_text(encoding="utf-8-sig"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise LogFormatError(f"{path}: not valid JSON ({exc}); fix or delete the file") from exc
    if not isinstance(data, dict):
        raise LogFormatError(f"{path}: expected a JSON object with sensor settings")
    known = {f.name for f in fields(RadarConfig)} | {"dataset"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise LogFormatError(f"{path}: unknown keys {unknown}; allowed keys are {sorted(known)}")
    return data


def resolve_radar_config(
    log_dir: str | Path,
    *,
    dataset: str | None = None,
    first_timestamp_us: int | None = None,
) -> ResolvedConfig:
    """Resolve a log's :class:`RadarConfig` from defaults, a preset and its file.

    Args:
        log_dir: the log directory (``radar_config.json`` is read if present).
        dataset: a preset name (``--dataset``); overrides ``"dataset"`` in the file.
        first_timestamp_us: the log's first scan time, for date-dependent facts.

    Raises:
        ConfigError: unknown preset name.
        LogFormatError: an unreadable or invalid ``radar_config.json``.
    """
    path = Path(log_dir) / CONFIG_FILENAME
    data = _read_config_file(path) if path.is_file() else None
    names = [f.name for f in fields(RadarConfig)]
    values: dict[str, object] = {}
    sources = dict.fromkeys(names, DEFAULT_SOURCE)
    name = dataset
    if name is None and data is not None and "dataset" in data:
        name = data["dataset"]  # type: ignore[assignment]
        _preset(name, str(path))
    preset = _preset(name, "--dataset") if name is not None else None
    if preset is not None:
        for k, v in preset.values_for(first_timestamp_us).items():
            values[k] = v
            sources[k] = f"preset {preset.name!r}: {preset.sources[k]}"
    if data is not None:
        for k in names:
            if k in data:
                note = ""
                if k in values and values[k] != data[k]:
                    note = f" (overrides preset {preset.name!r}: {values[k]!r})"  # type: ignore[union-attr]
                values[k] = data[k]
                sources[k] = f"{path}{note}"
    try:
        config = RadarConfig(**values)  # type: ignore[arg-type]
    except ConfigError as exc:
        raise LogFormatError(f"{path}: {exc}") from exc
    warnings: tuple[str, ...] = ()
    if data is None and preset is None:
        d = RadarConfig()
        warnings = (
            f"{log_dir}: no {CONFIG_FILENAME} and no --dataset: using Navtech CTS350-X defaults "
            f"(bin_size_m {d.bin_size_m}, range_offset_m {d.range_offset_m}, encoder_size "
            f"{d.encoder_size}, doppler_beta_s {d.doppler_beta_s}, chirp {d.chirp}); pass "
            f"--dataset {'|'.join(PRESETS)} or write {CONFIG_FILENAME}",
        )
    elif data is not None and preset is None:
        missing = [k for k in names if k not in data]
        if missing:
            sources.update({k: f"{DEFAULT_SOURCE} ({CONFIG_FILENAME} omits it)" for k in missing})
    return ResolvedConfig(
        config=config, sources=MappingProxyType(sources), dataset=name, warnings=warnings
    )
