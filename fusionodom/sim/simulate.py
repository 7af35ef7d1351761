"""Simulation entry points: scans in memory, or a log directory on disk.

Timing (``docs/simulator.md``): scan ``k`` starts at
``start_time_us + round(k · 10⁶ / rotation_hz)``; that first row's timestamp is the
scan's timestamp (its file name), and row ``j`` follows at
``round(j · 10⁶ / (rotation_hz · A))`` µs (625 µs by default). Only whole scans that
end within the requested duration are produced.

Ground truth per scan (:class:`ScanTruth`):

* ``pose``: the sensor pose in the world frame at the scan's timestamp (its first row);
* ``relative``: the pose of scan k in scan k−1's frame, ``T_{k−1,k} = P_{k−1}⁻¹ ∘ P_k``,
  written to ``gt/radar_odometry.csv`` (Oxford columns, x forward, y right, yaw
  clockwise);
* ``velocity``: the *instantaneous* body-frame velocity ``(v_x, v_y, ω)`` at the
  middle of the sweep, halfway between the first and the last row's timestamps,
  written to ``gt/velocity.csv``. The vehicle does not slip, so ``v_y = 0``; with a
  constant acceleration over the sweep ``v_x`` equals its sweep average exactly.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from fusionodom.core import RadarScan
from fusionodom.errors import SimulationError
from fusionodom.geometry import between
from fusionodom.io import LogWriter, RadarConfig
from fusionodom.sim.gather import scan_geometry
from fusionodom.sim.routes import RouteOptions, build_route, check_route_name, check_seed
from fusionodom.sim.scan_renderer import ScanRenderer, receiver_back_end
from fusionodom.sim.sensor import SensorConfig, SensorModel
from fusionodom.sim.world import Scene

__all__ = [
    "DEFAULT_START_US",
    "ScanTruth",
    "SimulatedScan",
    "SimulationSummary",
    "num_scans",
    "radar_config_for",
    "simulate",
    "simulate_route",
    "write_log",
    "write_scene_log",
]

#: 2023-11-14T22:13:20Z: a fixed, plausible UNIX start time for simulated logs (µs).
DEFAULT_START_US = 1_700_000_000_000_000


@dataclass(frozen=True, eq=False)
class ScanTruth:
    """Ground truth of one simulated scan (world frame of the scene; m, rad, µs).

    Attributes:
        index: scan number in the log (0-based).
        timestamp_us: the scan's timestamp (its first row's).
        pose: ``(3,)`` sensor pose ``(x, y, ψ)`` in the world at ``timestamp_us``.
        relative: ``(3,)`` this scan's pose in the previous scan's frame, or ``None``
            for the first scan.
        velocity: ``(3,)`` body-frame ``(v_x, v_y, yaw_rate)`` (m/s, m/s, rad/s) at
            ``velocity_time_us``.
        velocity_time_us: the middle of the sweep (µs, may be fractional).
        row_poses: ``(A, 3)`` world sensor pose at every row's timestamp.
    """

    index: int
    timestamp_us: int
    pose: NDArray[np.float64]
    relative: NDArray[np.float64] | None
    velocity: NDArray[np.float64]
    velocity_time_us: float
    row_poses: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class SimulatedScan:
    """A rendered scan and its ground truth; unpacks as ``scan, truth``."""

    scan: RadarScan
    truth: ScanTruth

    def __iter__(self) -> Iterator[RadarScan | ScanTruth]:
        return iter((self.scan, self.truth))


@dataclass(frozen=True)
class SimulationSummary:
    """What :func:`write_log` wrote.

    Attributes:
        path: the log directory.
        route: route (scene) name.
        seed: random seed.
        scans: number of scans written.
        duration_s: time covered by the scans (s).
        distance_m: distance the ego vehicle travelled over them (m).
    """

    path: str
    route: str
    seed: int
    scans: int
    duration_s: float
    distance_m: float


def radar_config_for(sensor: SensorConfig) -> RadarConfig:
    """The ``radar_config.json`` describing logs of this sensor."""
    return RadarConfig(
        bin_size_m=float(sensor.bin_size_m),
        range_offset_m=float(sensor.range_offset_m),
        encoder_size=int(sensor.encoder_size),
        doppler_beta_s=float(sensor.doppler_beta_s),
        chirp=sensor.log_chirp_convention,
    )


def num_scans(duration_s: float, sensor: SensorConfig) -> int:
    """Whole scans that fit in ``duration_s`` seconds."""
    return int(np.floor(duration_s * sensor.rotation_hz + 1e-9))


def _check_duration(duration_s: float, sensor: SensorConfig, where: str) -> int:
    if (
        not isinstance(duration_s, (int, float))
        or isinstance(duration_s, bool)
        or not np.isfinite(duration_s)
    ):
        raise SimulationError(f"{where}: duration must be a number of seconds, got {duration_s!r}")
    if duration_s <= 0:
        raise SimulationError(f"{where}: duration must be positive, got {duration_s} s")
    n = num_scans(duration_s, sensor)
    if n < 1:
        raise SimulationError(
            f"{where}: duration {duration_s} s is shorter than one scan "
            f"({1.0 / sensor.rotation_hz} s at {sensor.rotation_hz} Hz); ask for more"
        )
    return n


def simulate(
    scene: Scene,
    *,
    sensor: SensorConfig | None = None,
    seed: int = 0,
    start_time_us: int = DEFAULT_START_US,
    duration_s: float | None = None,
    first_scan: int = 0,
) -> Iterator[SimulatedScan]:
    """Yield the scans of ``scene`` with their ground truth, without touching disk.

    Args:
        scene: world, ego motion and agents (:func:`fusionodom.sim.build_route` or
            a hand-made one).
        sensor: the radar (CTS350-X defaults).
        seed: seeds the per-scan randomness (leaves, noise); scan ``k`` uses
            ``SeedSequence([seed, 1, k])``, so any scan can be re-rendered alone.
        start_time_us: UNIX time of the route's ``t = 0`` (µs).
        duration_s: how long to simulate (s); the scene's duration by default.
        first_scan: start at this scan (each scan is rendered independently, so the
            result is the same as skipping the earlier ones).

    Yields:
        :class:`SimulatedScan` objects, in time order.
    """
    sensor = sensor or SensorConfig()
    duration = scene.duration_s if duration_s is None else duration_s
    n = _check_duration(duration, sensor, f"simulate({scene.name!r})")
    model = SensorModel(sensor)
    renderer = ScanRenderer(scene, model)
    if not (isinstance(first_scan, int) and 0 <= first_scan):
        raise SimulationError(f"first_scan must be a non-negative integer, got {first_scan!r}")
    check_seed(seed)
    prev_pose: NDArray[np.float64] | None = None
    if first_scan > 0:
        prev_pose = scene.ego.pose(int(round((first_scan - 1) * sensor.scan_period_us)) * 1e-6)
    buf = np.empty((sensor.num_azimuths, model.nfft), np.complex64)
    for k in range(first_scan, n):
        field, ts_rows, truth = _front(renderer, k, seed, int(start_time_us), prev_pose, buf)
        scan = _make_scan(receiver_back_end(field, model), ts_rows, model)
        prev_pose = truth.pose
        yield SimulatedScan(scan=scan, truth=truth)


def _front(
    renderer: ScanRenderer,
    k: int,
    seed: int,
    start_time_us: int,
    prev_pose: NDArray[np.float64] | None,
    buf: NDArray[np.complex64] | None = None,
) -> tuple[NDArray[np.complex64], NDArray[np.int64], ScanTruth]:
    """Scan ``k``'s bin field (before the receiver back end), row times and truth."""
    scene, model = renderer.scene, renderer.model
    sensor = model.config
    offset_us = int(round(k * sensor.scan_period_us))
    geo = scan_geometry(scene, model, offset_us * 1e-6)
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), 1, k])))
    field = renderer.field(geo, rng, out=buf)
    ts_rows = (start_time_us + offset_us + model.row_offsets_us).astype(np.int64)
    pose = geo.poses[0].copy()
    t_vel_rel_us = offset_us + 0.5 * float(model.row_offsets_us[-1])
    truth = ScanTruth(
        index=k,
        timestamp_us=int(ts_rows[0]),
        pose=pose,
        relative=None if prev_pose is None else between(prev_pose, pose),
        velocity=np.asarray(scene.ego.body_velocity(t_vel_rel_us * 1e-6), dtype=np.float64),
        velocity_time_us=start_time_us + t_vel_rel_us,
        row_poses=geo.poses,
    )
    return field, ts_rows, truth


def _make_scan(
    power: NDArray[np.uint8], ts_rows: NDArray[np.int64], model: SensorModel
) -> RadarScan:
    sensor = model.config
    return RadarScan(
        power=power,
        azimuths=model.azimuths.copy(),
        timestamps=ts_rows,
        chirp=model.chirp.copy(),
        bin_size_m=float(sensor.bin_size_m),
        range_offset_m=float(sensor.range_offset_m),
        doppler_beta_s=float(sensor.doppler_beta_s),
        timestamp=int(ts_rows[0]),
        source=None,
        encoder=sensor.encoder_counts(),
        flags=sensor.byte10_flags(),
        encoder_size=int(sensor.encoder_size),
    )


def simulate_route(
    route: str,
    *,
    duration_s: float,
    seed: int = 0,
    sensor: SensorConfig | None = None,
    options: RouteOptions | None = None,
    start_time_us: int = DEFAULT_START_US,
) -> Iterator[SimulatedScan]:
    """Yield the scans of a named route (see :func:`fusionodom.sim.route_names`).

    The world is generated from ``seed`` before the first scan; the same arguments
    always give bit-identical scans.
    """
    sensor = sensor or SensorConfig()
    check_route_name(route)
    _check_duration(duration_s, sensor, f"route {route!r}")
    scene = build_route(route, duration_s=float(duration_s), seed=seed, options=options)
    yield from simulate(scene, sensor=sensor, seed=seed, start_time_us=start_time_us)


def write_scene_log(
    out_dir: str | Path,
    scene: Scene,
    *,
    sensor: SensorConfig | None = None,
    seed: int = 0,
    force: bool = False,
    start_time_us: int = DEFAULT_START_US,
    progress: Callable[[int, int], None] | None = None,
) -> SimulationSummary:
    """Simulate ``scene`` and write it as a log directory (real Navtech layout).

    Writes ``radar/<timestamp>.png``, ``radar.timestamps``, ``radar_config.json``,
    ``gt/radar_odometry.csv`` and ``gt/velocity.csv`` with
    :class:`fusionodom.io.LogWriter`. The receiver back end and PNG encoding run on a
    second thread while the next scan is rendered.

    Args:
        out_dir: the log directory; an existing log there is only replaced with ``force``.
        scene: what to simulate.
        sensor: the radar.
        seed: per-scan randomness (see :func:`simulate`).
        force: replace an existing log (only the log's own entries are removed).
        start_time_us: UNIX time of the route's ``t = 0`` (µs).
        progress: called as ``progress(done, total)`` after each scan is written.

    Raises:
        OutputExistsError: ``out_dir`` already holds a log and ``force`` is false.
        SimulationError: the duration is too short.
    """
    sensor = sensor or SensorConfig()
    _check_duration(scene.duration_s, sensor, f"simulate({scene.name!r})")
    with LogWriter(Path(out_dir), config=radar_config_for(sensor), force=force) as writer:
        return _write_into(writer, lambda: scene, sensor, seed, start_time_us, progress)


def _write_into(
    writer: LogWriter,
    make_scene: Callable[[], Scene],
    sensor: SensorConfig,
    seed: int,
    start_time_us: int,
    progress: Callable[[int, int], None] | None,
) -> SimulationSummary:
    """Render every scan into an open writer, then write the ground truth.

    A two-stage pipeline: the main thread runs the renderer's front end (scan k + 1)
    while a worker thread runs the receiver back end, PNG encoding and writing of
    scan k. Three rotating field buffers keep memory flat.
    """
    scene = make_scene()
    n = _check_duration(scene.duration_s, sensor, f"simulate({scene.name!r})")
    model = SensorModel(sensor)
    renderer = ScanRenderer(scene, model)
    bufs = [np.empty((sensor.num_azimuths, model.nfft), np.complex64) for _ in range(3)]
    ts: list[int] = []
    poses: list[NDArray[np.float64]] = []
    vels: list[NDArray[np.float64]] = []
    done = [0]

    def back(field: NDArray[np.complex64], ts_rows: NDArray[np.int64]) -> None:
        writer.write(_make_scan(receiver_back_end(field, model), ts_rows, model))
        done[0] += 1
        if progress is not None:
            progress(done[0], n)

    prev_pose: NDArray[np.float64] | None = None
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="radar-back-end") as pool:
        pending: list[Future[None]] = []
        for k in range(n):
            # A buffer is free again once the scan that used it three scans ago is done.
            while len(pending) >= len(bufs) - 1:
                pending.pop(0).result()
            field, ts_rows, truth = _front(renderer, k, seed, start_time_us, prev_pose, bufs[k % 3])
            pending.append(pool.submit(back, field, ts_rows))
            prev_pose = truth.pose
            ts.append(truth.timestamp_us)
            poses.append(truth.pose)
            vels.append(truth.velocity)
        for f in pending:
            f.result()
    t = np.asarray(ts, dtype=np.int64)
    p = np.asarray(poses).reshape(-1, 3)
    rel = between(p[:-1], p[1:]) if len(p) > 1 else np.zeros((0, 3))
    writer.write_odometry(t[:-1], t[1:], rel)
    writer.write_velocity(t, np.asarray(vels).reshape(-1, 3))
    dist = float(np.sum(np.hypot(*np.diff(p[:, :2], axis=0).T))) if len(p) > 1 else 0.0
    return SimulationSummary(
        path=str(writer.path),
        route=scene.name,
        seed=int(seed),
        scans=len(ts),
        duration_s=len(ts) / sensor.rotation_hz,
        distance_m=dist,
    )


def write_log(
    out_dir: str | Path,
    *,
    route: str,
    duration_s: float,
    seed: int = 0,
    sensor: SensorConfig | None = None,
    options: RouteOptions | None = None,
    force: bool = False,
    start_time_us: int = DEFAULT_START_US,
    progress: Callable[[int, int], None] | None = None,
) -> SimulationSummary:
    """Simulate a named route and write it as a log directory.

    The route name, the duration and the output directory are checked before the
    world is generated or anything is written.

    Args:
        out_dir: the log directory.
        route: one of :func:`fusionodom.sim.route_names`.
        duration_s: how long to drive (s); whole scans only.
        seed: seeds the world, the drive, the traffic and the per-scan noise.
        sensor: the radar (CTS350-X defaults).
        options: route knobs (:class:`fusionodom.sim.RouteOptions`).
        force: replace an existing log in ``out_dir``.
        start_time_us: UNIX time of the route's ``t = 0`` (µs).
        progress: called as ``progress(done, total)`` after each scan is written.

    Raises:
        ConfigError: unknown route name (the message lists the valid ones).
        SimulationError: non-positive or too short duration.
        OutputExistsError: ``out_dir`` already holds a log and ``force`` is false.
    """
    sensor = sensor or SensorConfig()
    check_route_name(route)
    check_seed(seed)
    _check_duration(duration_s, sensor, f"route {route!r}")
    with LogWriter(Path(out_dir), config=radar_config_for(sensor), force=force) as writer:
        return _write_into(
            writer,
            lambda: build_route(route, duration_s=float(duration_s), seed=seed, options=options),
            sensor,
            seed,
            start_time_us,
            progress,
        )
