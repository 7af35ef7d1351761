"""Section: an open rural road between two other sections."""

from __future__ import annotations

import numpy as np

from fusionodom.sim.builder import WorldBuilder
from fusionodom.sim.motion import RoadPath
from fusionodom.sim.routes.plan import Plan, TrafficSpec
from fusionodom.sim.scenery import add_fence, add_pole, add_tree

__all__ = ["link_section"]

_CLEAR_ENDS_M = 30.0  # nothing this close to the ends, where the neighbours manoeuvre
_TREE_OFFSET_M = (6.0, 14.0)  # lateral distance of the odd tree, either side (m)
_POLE_OFFSET_M = 9.0  # telegraph poles, right of the road (m)
_POLE_SPACING_M = 50.0
_FENCE_OFFSET_M = -7.0  # field fence, left of the road (m)


def link_section(plan: Plan, rng: np.random.Generator, length: float) -> None:
    """An open rural road: verges, the odd tree, telegraph poles, a field fence."""
    s0 = plan.s
    plan.straight(length)
    s1 = plan.s
    plan.limit(s0, s1, 12.0)
    plan.section("link", s0, s1, cnr_db_at_10m=15.0)
    plan.traffic.append(
        TrafficSpec(
            s_start_m=s0,
            s_end_m=s1,
            oncoming_per_min=1.5,
            overtaking_per_min=0.3,
            lane_offset_m=3.0,
            oncoming_speed_mps=12.0,
        )
    )
    seed = int(rng.integers(0, 2**31))

    def scenery(b: WorldBuilder, path: RoadPath, lo: float, hi: float) -> None:
        r = np.random.default_rng(seed)
        a, e = max(s0, lo), min(s1, hi)
        if e <= a:
            return
        s = max(a, s0 + _CLEAR_ENDS_M) + r.uniform(0, 30)
        while s < min(e, s1 - _CLEAR_ENDS_M):
            add_tree(
                b,
                path.offset_pose(s, float(r.choice([-1, 1]) * r.uniform(*_TREE_OFFSET_M)))[:2],
                crown_radius_m=float(r.uniform(2.5, 4.5)),
            )
            s += r.uniform(25, 70)
        s = max(a, s0 + _CLEAR_ENDS_M) + r.uniform(0, 40)
        while s < min(e, s1 - _CLEAR_ENDS_M):
            add_pole(b, path.offset_pose(s, _POLE_OFFSET_M)[:2], rcs_m2=4.0)
            s += _POLE_SPACING_M
        f0 = path.offset_pose(a, _FENCE_OFFSET_M)[:2]
        f1 = path.offset_pose(e, _FENCE_OFFSET_M)[:2]
        add_fence(b, f0, f1)

    plan.scenery.append(scenery)
