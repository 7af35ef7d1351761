"""``fusionodom simulate``: write a simulated RDD-like radar log."""

from __future__ import annotations

import argparse

from tqdm import tqdm

from fusionodom.sim import (
    ROUTE_DESCRIPTIONS,
    RouteOptions,
    SensorConfig,
    check_route_name,
    write_log,
)

__all__ = ["register", "add_sensor_arguments", "sensor_from_args"]


def add_sensor_arguments(p: argparse.ArgumentParser) -> None:
    """Options that size and configure the simulated radar (shared with make-splits)."""
    d = SensorConfig()
    g = p.add_argument_group("sensor")
    g.add_argument(
        "--azimuths",
        type=int,
        default=d.num_azimuths,
        metavar="A",
        help=f"azimuth rows per scan, even (default {d.num_azimuths})",
    )
    g.add_argument(
        "--bins",
        type=int,
        default=d.num_bins,
        metavar="B",
        help=f"range bins per row (default {d.num_bins})",
    )
    g.add_argument(
        "--bin-size",
        type=float,
        default=d.bin_size_m,
        metavar="M",
        help=f"range-bin size in metres (default {d.bin_size_m})",
    )
    g.add_argument(
        "--beta",
        type=float,
        default=d.doppler_beta_s,
        metavar="S",
        help=f"Doppler constant beta in seconds (default {d.doppler_beta_s})",
    )
    g.add_argument(
        "--chirp",
        default=d.chirp,
        metavar="PARITY",
        help="which rows are up-chirps: even_up (default) or odd_up",
    )
    g.add_argument(
        "--byte10",
        default=d.byte10,
        metavar="MODE",
        help="byte 10 of each row: valid (255, Oxford style; default) or "
        "chirp (255 on up rows, Boreas style)",
    )


def sensor_from_args(args: argparse.Namespace) -> SensorConfig:
    """The :class:`SensorConfig` the sensor options describe (raises ConfigError)."""
    return SensorConfig(
        num_azimuths=args.azimuths,
        num_bins=args.bins,
        bin_size_m=args.bin_size,
        doppler_beta_s=args.beta,
        chirp=args.chirp,
        byte10=args.byte10,
    )


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` subcommand."""
    routes = "; ".join(f"{k}: {v}" for k, v in ROUTE_DESCRIPTIONS.items())
    p = sub.add_parser(
        "simulate",
        help="write a simulated Doppler radar log (wall, tunnel, campus, mixed)",
        description=(
            "Simulate a Navtech CTS350-X-class FMCW scanning radar with alternating up/down "
            "chirps driving a named route, and write the log in the real layout "
            "(radar/*.png, radar.timestamps, radar_config.json, gt/radar_odometry.csv, "
            f"gt/velocity.csv). Routes: {routes}. The same arguments give a bit-identical log."
        ),
    )
    p.add_argument("--route", required=True, help="route name: " + ", ".join(ROUTE_DESCRIPTIONS))
    p.add_argument(
        "--duration",
        type=float,
        required=True,
        metavar="SECONDS",
        help="how long to drive, in seconds (whole 0.25 s scans are written)",
    )
    p.add_argument("--seed", type=int, default=0, metavar="N", help="random seed (default 0)")
    p.add_argument("--out", required=True, metavar="LOG_DIR", help="log directory to write")
    p.add_argument(
        "--force",
        action="store_true",
        help="replace a log already in LOG_DIR (other files there are kept)",
    )
    p.add_argument("--no-chase-car", action="store_true", help="leave out the chase car")
    p.add_argument(
        "--traffic",
        type=float,
        default=1.0,
        metavar="X",
        help="multiplier on oncoming/overtaking traffic (default 1, 0 for none)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_sensor_arguments(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    route = check_route_name(args.route)
    sensor = sensor_from_args(args)
    options = RouteOptions(chase_car=not args.no_chase_car, traffic=args.traffic)
    bar: list[tqdm] = []

    def progress(done: int, total: int) -> None:
        # The bar starts with the first scan: bad arguments fail before it appears.
        if not bar:
            bar.append(tqdm(total=total, unit="scan", desc=f"simulate {route}", disable=args.quiet))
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
