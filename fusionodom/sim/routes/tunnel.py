"""Route and section ``tunnel``: a long rural lane between continuous hedges."""

from __future__ import annotations

import numpy as np

from fusionodom.sim.builder import WorldBuilder
from fusionodom.sim.motion import RoadPath
from fusionodom.sim.routes.assemble import assemble
from fusionodom.sim.routes.options import RouteOptions
from fusionodom.sim.routes.plan import (
    POST_ROLL_M,
    PRE_ROLL_M,
    RAMP_M,
    ROUTE_SALT,
    Plan,
    TrafficSpec,
)
from fusionodom.sim.scenery import add_hedge
from fusionodom.sim.world import Scene

__all__ = ["build_tunnel", "tunnel_section"]

_LEFT_FACE_M = -2.8  # inner face of the left hedge (m, lateral offset)
_RIGHT_FACE_M = 5.6  # inner face of the right hedge
_HEDGE_DEPTH_M = 5.0


def tunnel_section(
    plan: Plan,
    rng: np.random.Generator,
    duration_s: float,
    *,
    hedge_before_m: float = 0.0,
    hedge_after_m: float = 0.0,
) -> None:
    """A rural lane between hedges, long enough for about ``duration_s`` seconds.

    The speed keeps changing: targets of 5–16 m/s held for 120–250 m each, reached
    with the planner's accelerations; the section ends when the targets add up to the
    requested time. Like a real country road it is not ruler-straight: each stretch
    bends gently (2–8° over 40 % of its length, radii of hundreds of metres), so the
    heading changes while the hedges still offer nothing to match along the track.
    """
    s0 = plan.s
    s, t = s0, 0.0
    while t < duration_s - 0.5:
        ln = float(rng.uniform(120.0, 250.0))
        v = float(rng.uniform(5.0, 16.0))
        ln = min(ln, max(40.0, (duration_s - t) * v))  # the last target only as long as needed
        plan.limit(s, s + ln, v)
        angle = float(np.deg2rad(rng.uniform(2.0, 8.0)) * rng.choice([-1.0, 1.0]))
        arc = 0.4 * ln
        lead = 0.5 * (ln - arc - RAMP_M)
        plan.straight(lead)
        plan.turn(angle, arc / abs(angle))
        plan.straight(s + ln - plan.s)
        s += ln
        t += ln / v
    s1 = plan.s
    plan.section("tunnel", s0, s1, cnr_db_at_10m=14.0)
    plan.traffic.append(
        TrafficSpec(
            s_start_m=s0,
            s_end_m=s1,
            oncoming_per_min=1.5,
            overtaking_per_min=0.25,
            lane_offset_m=3.0,
            oncoming_speed_mps=11.0,
        )
    )
    h0, h1 = s0 - hedge_before_m, s1 + hedge_after_m

    def scenery(b: WorldBuilder, path: RoadPath, lo: float, hi: float) -> None:
        a, e = max(h0, lo), min(h1, hi)
        if e <= a:
            return
        add_hedge(b, path, a, e, face_offset_m=_LEFT_FACE_M, depth_m=_HEDGE_DEPTH_M)
        add_hedge(b, path, a, e, face_offset_m=_RIGHT_FACE_M, depth_m=_HEDGE_DEPTH_M)

    plan.scenery.append(scenery)


def build_tunnel(duration_s: float, seed: int, options: RouteOptions) -> Scene:
    """The ``tunnel`` route: hedges from the path's start to its end, 8 m/s at the start."""
    rng = np.random.default_rng([seed, ROUTE_SALT["tunnel"]])
    plan = Plan()
    plan.v_start = 8.0
    tunnel_section(
        plan, rng, duration_s * 1.3 + 20.0, hedge_before_m=PRE_ROLL_M, hedge_after_m=POST_ROLL_M
    )
    return assemble("tunnel", plan, seed, duration_s, options)
