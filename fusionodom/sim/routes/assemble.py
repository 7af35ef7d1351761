"""Assembling a route: from a :class:`~fusionodom.sim.routes.plan.Plan` to a scene."""

from __future__ import annotations

import numpy as np

from fusionodom.errors import SimulationError
from fusionodom.sim.builder import WorldBuilder
from fusionodom.sim.motion import RoadPath, SpeedProfile, VehicleMotion, plan_speed
from fusionodom.sim.routes.options import RouteOptions
from fusionodom.sim.routes.plan import (
    A_LAT,
    POST_ROLL_M,
    PRE_ROLL_M,
    TRAFFIC_SALT,
    WORLD_SALT,
    Plan,
)
from fusionodom.sim.scenery import CAR_LENGTH_M, CAR_WIDTH_M, car_body
from fusionodom.sim.world import Agent, ClutterZone, Scene

__all__ = ["assemble"]


def assemble(name: str, plan: Plan, seed: int, duration_s: float, options: RouteOptions) -> Scene:
    """Turn a finished plan into a scene: path, speed profile, world and traffic.

    Args:
        name: the route's name (for the scene and messages).
        plan: the sections, in driving order.
        seed: the route seed (the world and the traffic draw their own streams).
        duration_s: how long the drive lasts (s).
        options: shared knobs.

    Raises:
        SimulationError: the plan is too short for ``duration_s`` (a bug guard).
    """
    s_end = plan.s
    path = RoadPath.from_curvature(
        plan.knots_s + [s_end + POST_ROLL_M],
        plan.knots_k + [0.0],
        s0=-PRE_ROLL_M,
        s1=s_end + POST_ROLL_M,
        ds=0.25,
    )
    # Speed limits: per section, and from the curvature (a_lat = v² κ).
    grid = np.arange(0.0, s_end + POST_ROLL_M, 1.0)
    vmax = np.full(grid.size, 12.0)
    for a, e, v in plan.vmax:
        vmax[(grid >= a) & (grid < e)] = v
    kappa = np.abs(path.curvature_at(grid))
    vmax = np.minimum(vmax, np.sqrt(A_LAT / np.maximum(kappa, 1e-9)))
    stops = tuple(st for st in plan.stops if st[0] > 10.0)
    profile = plan_speed(
        grid, vmax, v_start=plan.v_start, stops=stops, t_start_dwell=plan.start_dwell_s
    )
    if profile.end_time < duration_s:
        raise SimulationError(  # the plan is sized generously; this is a bug guard
            f"route {name!r}: planned drive lasts {profile.end_time:.0f} s < {duration_s} s"
        )
    ego = VehicleMotion(path=path, profile=profile)
    s_reach = float(profile.s_at(duration_s)) + 250.0
    rng = np.random.default_rng([seed, WORLD_SALT])
    b = WorldBuilder(rng)
    for scenery in plan.scenery:
        scenery(b, path, -PRE_ROLL_M, s_reach)
    world = b.build(ghosts=options.ghosts)
    agents = _traffic(
        plan, path, profile, duration_s, options, np.random.default_rng([seed, TRAFFIC_SALT])
    )
    return Scene(
        name=name,
        world=world,
        ego=ego,
        agents=tuple(agents),
        clutter=tuple(plan.clutter) or (ClutterZone(s_start=-np.inf, cnr_db_at_10m=12.0),),
        duration_s=float(duration_s),
        sections=tuple((a, k) for a, _, k in plan.sections),
    )


_AGENT_MARGIN_M = 200.0


def _car_agent(
    name: str,
    traj: VehicleMotion,
    rng: np.random.Generator,
    window_t: tuple[float, float] = (-np.inf, np.inf),
) -> Agent:
    sc, seg = car_body(rng)
    radius = 0.5 * float(np.hypot(CAR_LENGTH_M, CAR_WIDTH_M))
    return Agent(
        name=name,
        trajectory=traj,
        scatterers=sc,
        segments=seg,
        radius_m=radius,
        active_from_s=float(window_t[0]),
        active_until_s=float(window_t[1]),
    )


def _traffic(
    plan: Plan,
    path: RoadPath,
    ego: SpeedProfile,
    duration_s: float,
    options: RouteOptions,
    rng: np.random.Generator,
) -> list[Agent]:
    agents: list[Agent] = []
    if options.chase_car:
        agents.append(
            _car_agent(
                "chase", VehicleMotion(path=path, profile=ego.shifted(-options.chase_gap_m)), rng
            )
        )
    t = np.arange(0.0, duration_s, 0.05)
    s_e = ego.s_at(t)
    v_e = ego.v_at(t)
    for spec in plan.traffic:
        s0, s1, lane = spec.s_start_m, spec.s_end_m, spec.lane_offset_m
        inside = (s_e >= s0) & (s_e < s1)
        if not np.any(inside):
            continue
        window = float(inside.sum() * 0.05)
        times = t[inside]
        for _ in range(rng.poisson(spec.oncoming_per_min * options.traffic * window / 60.0)):
            tm = float(rng.choice(times))
            sm = float(ego.s_at(tm))
            v = max(4.0, spec.oncoming_speed_mps * float(rng.uniform(0.8, 1.2)))
            s_at_0 = sm + v * tm
            prof = SpeedProfile(
                t=np.array([0.0]), s=np.array([s_at_0]), v=np.array([-v]), a=np.array([0.0])
            )
            # On the road only while within its section (not driving through the car park).
            window_t = ((s_at_0 - s1 - _AGENT_MARGIN_M) / v, (s_at_0 - s0 + _AGENT_MARGIN_M) / v)
            agents.append(
                _car_agent(
                    "oncoming",
                    VehicleMotion(path=path, profile=prof, offset_m=lane, backwards=True),
                    rng,
                    window_t,
                )
            )
        for _ in range(rng.poisson(spec.overtaking_per_min * options.traffic * window / 60.0)):
            k = int(rng.choice(np.flatnonzero(inside)))
            tp, sp = float(t[k]), float(s_e[k])
            v = float(v_e[k]) + float(rng.uniform(3.0, 7.0))
            s_at_0 = sp - v * tp
            prof = SpeedProfile(
                t=np.array([0.0]), s=np.array([s_at_0]), v=np.array([v]), a=np.array([0.0])
            )
            window_t = ((s0 - _AGENT_MARGIN_M - s_at_0) / v, (s1 + _AGENT_MARGIN_M - s_at_0) / v)
            agents.append(
                _car_agent(
                    "overtaking",
                    VehicleMotion(path=path, profile=prof, offset_m=lane),
                    rng,
                    window_t,
                )
            )
    return agents
