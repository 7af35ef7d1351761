"""A physically grounded FMCW scanning-radar simulator that writes RDD-like logs.

``fusionodom.sim`` renders Navtech CTS350-X-class scans (alternating up/down chirps,
so static targets zig-zag with the ego speed) of named, seeded routes — ``wall``,
``tunnel``, ``campus``, ``mixed`` — with exact ground truth, and writes them in the
real log layout so everything downstream reads them through
:class:`fusionodom.io.RadarLog`. See ``docs/simulator.md`` for the model.

Typical use::

    from fusionodom.sim import SensorConfig, simulate_route, write_log

    for item in simulate_route("tunnel", duration_s=5, seed=1):
        item.scan, item.truth          # RadarScan, ScanTruth (in memory)

    write_log("logs/mixed_1", route="mixed", duration_s=90, seed=1)
"""

from fusionodom.sim.builder import WorldBuilder
from fusionodom.sim.motion import RoadPath, SpeedProfile, VehicleMotion, plan_speed
from fusionodom.sim.routes import (
    ROUTE_DESCRIPTIONS,
    RouteOptions,
    build_route,
    check_route_name,
    route_names,
)
from fusionodom.sim.sensor import SensorConfig, SensorModel
from fusionodom.sim.simulate import (
    DEFAULT_START_US,
    ScanTruth,
    SimulatedScan,
    SimulationSummary,
    num_scans,
    radar_config_for,
    simulate,
    simulate_route,
    write_log,
    write_scene_log,
)
from fusionodom.sim.world import Agent, ClutterZone, Scene, World

__all__ = [
    "DEFAULT_START_US",
    "ROUTE_DESCRIPTIONS",
    "Agent",
    "ClutterZone",
    "RoadPath",
    "RouteOptions",
    "ScanTruth",
    "Scene",
    "SensorConfig",
    "SensorModel",
    "SimulatedScan",
    "SimulationSummary",
    "SpeedProfile",
    "VehicleMotion",
    "World",
    "WorldBuilder",
    "build_route",
    "check_route_name",
    "num_scans",
    "plan_speed",
    "radar_config_for",
    "route_names",
    "simulate",
    "simulate_route",
    "write_log",
    "write_scene_log",
]
