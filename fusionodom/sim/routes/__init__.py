"""Named, seeded routes modelled on the drives of the Radar Doppler Dataset.

========  ===================================================================
``wall``    a car park: laps of a racetrack at 10 mph (4.47 m/s) towards a
            building facade, a U-turn in front of it and away again; starts
            with 2 s standing still
``tunnel``  a long straight rural lane walled by continuous hedges / trees on
            both sides (a "tunnel of trees"): foliage that decorrelates from scan
            to scan, no point features, speed varying between about 5 and 16 m/s
``campus``  a feature-rich science park: a grid of streets with 90° turns,
            buildings (some glass: multipath mirrors), lamp posts, signs, trees,
            parked cars, kerbs and fences; stops at some junctions; traffic
``mixed``   campus, then a rural link, the tunnel, another link and the car park
            with the wall (about 30 / 45 / 25 % of the time)
========  ===================================================================

Every route has a chase car following the ego vehicle at a fixed gap (so at its
speed), and — except in the car park — oncoming and overtaking traffic. The same
name, duration, seed and options always give the same scene.

The package holds one module per route (``wall``, ``tunnel``, ``campus``, ``mixed``;
the rural ``link`` is a section only), the plan language they are written in
(:mod:`~fusionodom.sim.routes.plan`) and the step that turns a plan into a scene
(:mod:`~fusionodom.sim.routes.assemble`). A new route is a module with a
``build_<name>(duration_s, seed, options)`` function, registered in ``_BUILDERS``
and ``ROUTE_DESCRIPTIONS``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from fusionodom.errors import SimulationError
from fusionodom.sim.routes.campus import build_campus
from fusionodom.sim.routes.mixed import build_mixed
from fusionodom.sim.routes.options import (
    ROUTE_DESCRIPTIONS,
    RouteOptions,
    check_route_name,
    check_seed,
    route_names,
)
from fusionodom.sim.routes.plan import TrafficSpec
from fusionodom.sim.routes.tunnel import build_tunnel
from fusionodom.sim.routes.wall import build_wall
from fusionodom.sim.world import Scene

__all__ = [
    "ROUTE_DESCRIPTIONS",
    "RouteOptions",
    "TrafficSpec",
    "build_route",
    "check_route_name",
    "check_seed",
    "route_names",
]

_BUILDERS: dict[str, Callable[[float, int, RouteOptions], Scene]] = {
    "wall": build_wall,
    "tunnel": build_tunnel,
    "campus": build_campus,
    "mixed": build_mixed,
}


def build_route(
    name: str, *, duration_s: float, seed: int = 0, options: RouteOptions | None = None
) -> Scene:
    """Generate the scene of a named route.

    Args:
        name: one of :func:`route_names`.
        duration_s: how long the drive lasts (s); the world is generated as far as the
            ego vehicle gets in that time plus the radar's reach.
        seed: random seed of the world, the drive and the traffic.
        options: shared knobs (:class:`RouteOptions`).

    Raises:
        ConfigError: unknown route name (the message lists the valid ones).
        SimulationError: non-positive duration, negative seed.
    """
    check_route_name(name)
    seed = check_seed(seed)
    if not (isinstance(duration_s, (int, float)) and np.isfinite(duration_s) and duration_s > 0):
        raise SimulationError(
            f"route {name!r}: duration must be a positive number of seconds, got {duration_s!r}"
        )
    return _BUILDERS[name](float(duration_s), int(seed), options or RouteOptions())
