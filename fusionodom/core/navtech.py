"""The Navtech CTS350-X, the default radar of every layer (the paper's sensor, as in the RDD).

Defined once here: :class:`~fusionodom.core.RadarScan` (encoder size),
:class:`~fusionodom.io.RadarConfig` (a log without ``radar_config.json``) and
:class:`~fusionodom.sim.SensorConfig` (the simulated sensor) take their defaults from
these constants. Sources: ``docs/reference-notes.md`` (4 Hz, 400 azimuths × 3600 bins
of 4.38 cm, encoder 5600 counts per turn; β = 0.049 s as pyboreas and Burnett et al.).
"""

from __future__ import annotations

__all__ = [
    "AZIMUTHS",
    "BINS",
    "BIN_SIZE_M",
    "DOPPLER_BETA_S",
    "ENCODER_SIZE",
    "RANGE_OFFSET_M",
    "ROTATION_HZ",
]

AZIMUTHS = 400  # rows per scan
BINS = 3600  # range bins per row
BIN_SIZE_M = 0.0438  # range-bin size (m)
RANGE_OFFSET_M = 0.0  # range of bin 0's lower edge (m)
ENCODER_SIZE = 5600  # encoder counts per revolution
ROTATION_HZ = 4.0  # scans per second
DOPPLER_BETA_S = 0.049  # apparent range shift per m/s of closing speed (s)
