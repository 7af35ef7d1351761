"""Simulated training logs with randomised sensor and scene parameters.

A model trained on one simulator setting learns that setting (the issue's prototypes
fell apart on logs from another generator). For the *training* split only, each log
draws its sensor and scene knobs from ranges around the CTS350-X defaults, using only
what :mod:`fusionodom.sim` exposes (:class:`~fusionodom.sim.SensorConfig`,
:class:`~fusionodom.sim.RouteOptions`):

- ``snr_db_1m2_at_100m`` ± 6 dB (target gain), ``noise_offset_counts`` 17–29 (noise
  floor), ``counts_per_db`` 1.7–2.4 (display gain), ``stc_corner_m`` 20–40 m;
- ``doppler_beta_s`` in 0.047–0.051 s (the spread of the published values, see
  ``/work/shared/docs/reference-notes.md``);
- ``traffic`` 0–2 (clutter density from moving cars), the chase car on or off.

The route's own seed draws the drive, and so the speeds. Validation and test logs use
the default sensor, so a model is measured on a setting it never trained on exactly.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from fusionodom.errors import ConfigError
from fusionodom.sim import RouteOptions, SensorConfig, write_log

__all__ = ["randomised_sensor", "randomised_options", "write_randomised_logs"]


def randomised_sensor(rng: np.random.Generator, base: SensorConfig | None = None) -> SensorConfig:
    """A sensor drawn around ``base`` (defaults: the CTS350-X) for one training log."""
    base = base or SensorConfig()
    return dataclasses.replace(
        base,
        snr_db_1m2_at_100m=float(base.snr_db_1m2_at_100m + rng.uniform(-6.0, 6.0)),
        noise_offset_counts=float(rng.uniform(17.0, 29.0)),
        counts_per_db=float(rng.uniform(1.7, 2.4)),
        stc_corner_m=float(rng.uniform(20.0, 40.0)),
        doppler_beta_s=float(rng.uniform(0.047, 0.051)),
    )


def randomised_options(rng: np.random.Generator) -> RouteOptions:
    """Scene knobs drawn for one training log (traffic density, chase car)."""
    return RouteOptions(traffic=float(rng.uniform(0.0, 2.0)), chase_car=bool(rng.random() < 0.6))


def write_randomised_logs(
    out: str | Path,
    *,
    routes: Sequence[str],
    seeds: Sequence[int],
    duration_s: float,
    randomise: bool = True,
    base: SensorConfig | None = None,
    force: bool = False,
) -> list[Path]:
    """Write one log per ``(route, seed)`` under ``out`` (``<route>_s<seed>``).

    Args:
        out: parent directory.
        routes: route of each log.
        seeds: seed of each log (also seeds the randomisation).
        duration_s: length of each log (s).
        randomise: draw sensor and scene knobs per log (training logs only).
        base: the sensor the draws are centred on.
        force: replace existing logs.

    Returns:
        The log directories, in order.
    """
    if len(routes) != len(seeds):
        raise ConfigError(f"need one seed per route, got {len(routes)} routes, {len(seeds)} seeds")
    paths = []
    for route, seed in zip(routes, seeds, strict=True):
        rng = np.random.default_rng([int(seed), 7919])
        sensor = randomised_sensor(rng, base) if randomise else (base or SensorConfig())
        options = randomised_options(rng) if randomise else None
        path = Path(out) / f"{route}_s{seed}"
        write_log(path, route=route, duration_s=duration_s, seed=int(seed), sensor=sensor,
                  options=options, force=force)
        paths.append(path)
    return paths
