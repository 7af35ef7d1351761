"""Shared fixtures: the real Boreas scan and small synthetic scans/logs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fusionodom.core import RadarScan

DATA = Path(__file__).parent / "data"
BOREAS_LOG = DATA / "boreas_log"


@pytest.fixture(scope="session")
def boreas_log_dir() -> Path:
    return BOREAS_LOG


def make_scan(
    *,
    azimuths: int = 64,
    bins: int = 128,
    t0: int = 1_600_000_000_000_000,
    bin_size: float = 0.25,
    seed: int = 0,
    chirp: str = "even_up",
    power: np.ndarray | None = None,
) -> RadarScan:
    """A small synthetic scan with uniform azimuths, 625 µs rows, random power."""
    rng = np.random.default_rng(seed)
    if power is None:
        power = rng.integers(0, 256, size=(azimuths, bins), dtype=np.uint8)
    enc = (np.arange(azimuths) * (5600 // azimuths)).astype(np.uint16)
    rows = np.arange(azimuths)
    ch = {
        "even_up": np.where(rows % 2 == 0, 1, -1),
        "odd_up": np.where(rows % 2 == 1, 1, -1),
        "none": np.zeros(azimuths),
    }[chirp].astype(np.int8)
    return RadarScan(
        power=power,
        azimuths=enc / 5600.0 * 2 * np.pi,
        timestamps=t0 + 625 * rows.astype(np.int64),
        chirp=ch,
        bin_size_m=bin_size,
        range_offset_m=0.0,
        doppler_beta_s=0.049,
        timestamp=t0,
        encoder=enc,
        flags=np.full(azimuths, 255, np.uint8),
    )


@pytest.fixture
def scan_factory():
    return make_scan


@pytest.fixture(scope="session")
def sim_log(tmp_path_factory) -> Path:
    """A 3 s simulated campus log (12 scans of 128 × 512, 0.25 m bins, even_up), read-only."""
    from fusionodom.sim.sensor import SensorConfig
    from fusionodom.sim.simulate import write_log

    out = tmp_path_factory.mktemp("sim") / "log"
    write_log(
        out,
        route="campus",
        duration_s=3.0,
        seed=3,
        sensor=SensorConfig(num_azimuths=128, num_bins=512, bin_size_m=0.25),
    )
    return out
