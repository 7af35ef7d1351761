"""Route and section ``wall``: racetrack laps in a car park towards a building facade."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from fusionodom.sim.builder import Surface, WorldBuilder
from fusionodom.sim.motion import RoadPath
from fusionodom.sim.routes.assemble import assemble
from fusionodom.sim.routes.options import RouteOptions
from fusionodom.sim.routes.plan import RAMP_M, ROUTE_SALT, Plan
from fusionodom.sim.scenery import GLASS_FRONT, add_building, add_car, add_pole, add_tree
from fusionodom.sim.world import Scene

__all__ = ["WALL_SPEED_MPS", "build_wall", "wall_section"]

WALL_SPEED_MPS = 4.4704  # 10 mph
_TURN_RADIUS_M = 8.0  # the U-turns at either end of a lap
_STRAIGHT_M = 55.0  # each straight of a lap
# Lateral positions across the lot, from the outbound lane (m; the return lane is
# 2 × the turn radius to the right).
_POLE_OFFSET_M = 6.5
_BAY_OFFSET_M = 10.5  # parked cars' centres
_KERB_OFFSET_M = 4.8
_FACADE_GAP_M = 9.0  # from the end of the U-turn to the facade
#: The facade: a glass-and-concrete front, a multipath mirror.
_FACADE = replace(GLASS_FRONT, specular=20.0)
#: The lot's kerbs: faint, see-through, no specular lobe.
_CAR_PARK_KERB = Surface(rcs_per_m=0.01, spacing_m=0.15, specular=0.0, opaque=False)


def wall_section(plan: Plan, rng: np.random.Generator, length: float) -> None:
    """Racetrack laps (at least ``length`` metres) in a car park towards a facade and away."""
    s0 = plan.s
    lap = 2 * _STRAIGHT_M + 2 * (np.pi * _TURN_RADIUS_M + RAMP_M)
    laps = max(1, int(np.ceil(length / lap)))
    for _ in range(laps):
        plan.straight(_STRAIGHT_M)
        plan.turn(np.pi, _TURN_RADIUS_M)
        plan.straight(_STRAIGHT_M)
        plan.turn(np.pi, _TURN_RADIUS_M)
    s1 = plan.s
    plan.limit(s0, s1, WALL_SPEED_MPS)
    plan.section("wall", s0, s1, cnr_db_at_10m=12.0)  # a private car park: no traffic
    seed = int(rng.integers(0, 2**31))

    def scenery(b: WorldBuilder, path: RoadPath, lo: float, hi: float) -> None:
        r = np.random.default_rng(seed)
        o = path.pose(s0)
        c, s = np.cos(o[2]), np.sin(o[2])

        def w(q: NDArray[np.float64]) -> NDArray[np.float64]:
            q = np.atleast_2d(np.asarray(q, dtype=np.float64))
            return np.stack(
                [o[0] + c * q[:, 0] - s * q[:, 1], o[1] + s * q[:, 0] + c * q[:, 1]], axis=1
            )

        xw = _STRAIGHT_M + _TURN_RADIUS_M + 0.5 * RAMP_M + _FACADE_GAP_M
        lane2 = 2 * _TURN_RADIUS_M
        # The facade (a glass-and-concrete front: a multipath mirror) and its building.
        add_building(
            b,
            w(
                np.array(
                    [[xw, -16.0], [xw + 25.0, -16.0], [xw + 25.0, lane2 + 16.0], [xw, lane2 + 16.0]]
                )
            ),
            walls=_FACADE,
        )
        for x in np.arange(-5.0, xw - 5.0, 20.0):
            add_pole(b, w([x, -_POLE_OFFSET_M])[0], rcs_m2=6.0)
            add_pole(b, w([x + 10.0, lane2 + _POLE_OFFSET_M])[0], rcs_m2=6.0)
        for y, heading in ((-_BAY_OFFSET_M, np.pi / 2), (lane2 + _BAY_OFFSET_M, -np.pi / 2)):
            for x in np.arange(0.0, xw - 10.0, 2.9):
                if r.uniform() < 0.55:
                    q = w([x, y])[0]
                    add_car(b, (q[0], q[1], o[2] + heading))
        # Kerbs along both sides of the lot, facing the lanes. They are sampled as a
        # rough surface from the builder's generator, unlike add_kerb's street kerbs:
        # sampling them that way would change every wall log (docs/architecture.md).
        for y, side in ((-_KERB_OFFSET_M, 1), (lane2 + _KERB_OFFSET_M, -1)):
            a, e = w([-15.0, y])[0], w([xw - 2.0, y])[0]
            b.add_surface(a, e, _CAR_PARK_KERB, normal_side=side)
        add_tree(b, w([-25.0, -14.0])[0], crown_radius_m=3.5)
        add_tree(b, w([-30.0, lane2 + 14.0])[0], crown_radius_m=3.0)

    plan.scenery.append(scenery)


def build_wall(duration_s: float, seed: int, options: RouteOptions) -> Scene:
    """The ``wall`` route: car-park laps only, starting with 2 s standing still."""
    rng = np.random.default_rng([seed, ROUTE_SALT["wall"]])
    plan = Plan()
    plan.start_dwell_s = 2.0
    wall_section(plan, rng, duration_s * WALL_SPEED_MPS * 1.2 + 100.0)
    return assemble("wall", plan, seed, duration_s, options)
