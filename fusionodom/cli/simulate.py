"""``fusionodom simulate``: write a simulated RDD-like radar log."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from tqdm import tqdm

from fusionodom.cli.fields import FieldOption, add_field_options, field_values
from fusionodom.cli.options import add_executor_options, add_progress_option, executor_from_args
from fusionodom.sim import (
    ROUTE_DESCRIPTIONS,
    RouteOptions,
    SensorConfig,
    check_route_name,
    write_log,
)
from fusionodom.sim.artefacts import ArtefactSettings
from fusionodom.sim.sensor import BYTE10_MODES, PARITIES

__all__ = ["SENSOR_OPTIONS", "add_sensor_arguments", "add_arguments", "sensor_from_args"]


#: The sensor settings on the command line (shared with make-splits); help and defaults
#: come from :class:`SensorConfig`.
SENSOR_OPTIONS = (
    FieldOption(field="num_azimuths", flag="--azimuths", metavar="A"),
    FieldOption(field="num_bins", flag="--bins", metavar="B"),
    FieldOption(field="bin_size_m", flag="--bin-size", metavar="M"),
    FieldOption(field="doppler_beta_s", flag="--beta", metavar="S"),
    FieldOption(field="chirp", flag="--chirp", metavar="PARITY", choices=PARITIES),
    FieldOption(field="byte10", flag="--byte10", metavar="MODE", choices=BYTE10_MODES),
)
_ROUTE_OPTIONS = (FieldOption(field="traffic", flag="--traffic", metavar="X"),)


def add_sensor_arguments(p: argparse.ArgumentParser) -> None:
    """Options that size and configure the simulated radar (shared with make-splits)."""
    g = p.add_argument_group("sensor")
    add_field_options(g, SensorConfig, SENSOR_OPTIONS)
    g.add_argument(
        "--no-artefacts",
        nargs="*",
        default=None,
        choices=("interference", "vehicle", "clutter"),
        metavar="KIND",
        help="switch off scan artefacts (default: all on): interference streaks, "
        "vehicle-fixed near returns, dense extended clutter; no KIND: all of them",
    )


def sensor_from_args(args: argparse.Namespace) -> SensorConfig:
    """The :class:`SensorConfig` the sensor options describe (raises ConfigError)."""
    return SensorConfig(
        **field_values(args, SENSOR_OPTIONS),
        artefacts=_artefacts(getattr(args, "no_artefacts", None)),
    )


def _artefacts(off: list[str] | None) -> ArtefactSettings:
    if off is None:
        return ArtefactSettings()
    if not off:
        return ArtefactSettings.coerce(False)
    return ArtefactSettings(
        interference="interference" not in off,
        vehicle_returns="vehicle" not in off,
        clutter="clutter" not in off,
    )


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Fill the ``simulate`` subcommand's parser: description, options, ``func``."""
    routes = "; ".join(f"{k}: {v}" for k, v in ROUTE_DESCRIPTIONS.items())
    p.description = (
        "Simulate a Navtech CTS350-X-class FMCW scanning radar with alternating up/down "
        "chirps driving a named route, and write the log in the real layout "
        "(radar/*.png, radar.timestamps, radar_config.json, gt/radar_odometry.csv, "
        f"gt/velocity.csv). Routes: {routes}. The same arguments give a bit-identical log."
    )
    p.add_argument("--route", required=True, nargs="+", metavar="ROUTE",
                   help="route name(s): " + ", ".join(ROUTE_DESCRIPTIONS) + "; with several "
                   "routes or seeds, one log per (route, seed) goes to LOG_DIR/<route>_s<seed>")
    p.add_argument(
        "--duration",
        type=float,
        required=True,
        metavar="SECONDS",
        help="how long to drive, in seconds (whole 0.25 s scans are written)",
    )
    p.add_argument("--seed", type=int, nargs="+", default=[0], metavar="N",
                   help="random seed(s) (default 0)")
    p.add_argument("--out", required=True, metavar="LOG_DIR",
                   help="log directory to write (the parent directory for several logs)")
    p.add_argument(
        "--force",
        action="store_true",
        help="replace a log already in LOG_DIR (other files there are kept)",
    )
    p.add_argument("--no-chase-car", action="store_true", help="leave out the chase car")
    add_field_options(p, RouteOptions, _ROUTE_OPTIONS)
    add_progress_option(p, quiet_alias=True)
    add_sensor_arguments(p)
    add_executor_options(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    routes = [check_route_name(r) for r in args.route]
    sensor = sensor_from_args(args)
    options = RouteOptions(chase_car=not args.no_chase_car, **field_values(args, _ROUTE_OPTIONS))
    if len(routes) * len(args.seed) > 1:
        return _run_many(args, routes, sensor, options)
    route, args.seed = routes[0], args.seed[0]
    bar: list[tqdm] = []

    def progress(done: int, total: int) -> None:
        # The bar starts with the first scan: bad arguments fail before it appears.
        if not bar:
            desc = f"simulate {route}"
            bar.append(tqdm(total=total, unit="scan", desc=desc, disable=args.no_progress))
        bar[0].update(done - bar[0].n)

    try:
        summary = write_log(
            args.out,
            route=route,
            duration_s=args.duration,
            seed=args.seed,
            sensor=sensor,
            options=options,
            force=args.force,
            progress=progress,
        )
    finally:
        if bar:
            bar[0].close()
    print(
        f"wrote {summary.scans} scans ({summary.duration_s:.2f} s, {summary.distance_m:.0f} m "
        f"driven) of route {summary.route} (seed {summary.seed}) to {summary.path}"
    )
    return 0


def _run_many(
    args: argparse.Namespace, routes: list[str], sensor: SensorConfig, options: RouteOptions
) -> int:
    """One log per (route, seed) under ``--out``, as parallel tasks with ``--workers``."""
    from fusionodom.benchmark.plan import simulate_calls

    logs = [
        (r, s, args.duration, Path(args.out) / f"{r}_s{s}") for r in routes for s in args.seed
    ]
    calls = simulate_calls(logs, sensor, force=args.force, options=dataclasses.asdict(options))
    results = executor_from_args(args, progress=not args.no_progress).map(calls, desc="simulate")
    for (r, s, _, path), res in zip(logs, results, strict=True):
        print(f"wrote {res['scans']} scans ({res['distance_m']:.0f} m driven) of route {r} "
              f"(seed {s}) to {path}")
    return 0
