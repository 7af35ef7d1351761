"""Route ``mixed``: campus, a rural link, the tunnel, another link and the wall car park."""

from __future__ import annotations

import numpy as np

from fusionodom.sim.routes.assemble import assemble
from fusionodom.sim.routes.campus import campus_section
from fusionodom.sim.routes.link import link_section
from fusionodom.sim.routes.options import RouteOptions
from fusionodom.sim.routes.plan import ROUTE_SALT, Plan
from fusionodom.sim.routes.tunnel import tunnel_section
from fusionodom.sim.routes.wall import WALL_SPEED_MPS, wall_section
from fusionodom.sim.world import Scene

__all__ = ["build_mixed"]

# Typical mean speed on the campus (m/s), turns and stops included, to size it from a
# duration (the tunnel sizes itself from its own speed targets); the last section
# gets a generous margin.
_CAMPUS_MEAN_SPEED_MPS = 6.0
# Shares of the duration planned for the campus and the tunnel (the wall gets the rest
# and more: the drive ends wherever the time runs out).
_CAMPUS_SHARE = 0.28
_TUNNEL_SHARE = 0.36
_LINK_IN_M = 80.0  # campus → tunnel
_LINK_OUT_M = 50.0  # tunnel → car park


def build_mixed(duration_s: float, seed: int, options: RouteOptions) -> Scene:
    """The ``mixed`` route: about 30 / 45 / 25 % of the time on campus, tunnel and wall."""
    rng = np.random.default_rng([seed, ROUTE_SALT["mixed"]])
    plan = Plan()
    plan.v_start = 6.0
    campus_section(
        plan,
        rng,
        _CAMPUS_SHARE * duration_s * _CAMPUS_MEAN_SPEED_MPS,
        monotone_east=True,
        seed=seed,
    )
    link_section(plan, rng, _LINK_IN_M)
    tunnel_section(plan, rng, _TUNNEL_SHARE * duration_s)
    link_section(plan, rng, _LINK_OUT_M)
    wall_section(plan, rng, duration_s * WALL_SPEED_MPS + 100.0)
    return assemble("mixed", plan, seed, duration_s, options)
