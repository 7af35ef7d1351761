"""The plan language of the routes: a drive built up section by section along arc length.

A route builder makes a :class:`Plan`, appends sections to it (each adds straights and
turns to the curvature profile, speed limits, stops, a clutter zone, a
:class:`TrafficSpec` and a scenery callback) and hands it to
:func:`fusionodom.sim.routes.assemble.assemble`, which turns it into a
:class:`~fusionodom.sim.world.Scene`. Arc length ``s`` (m) starts at 0 where the drive
starts; the path extends :data:`PRE_ROLL_M` before it and :data:`POST_ROLL_M` after the
last section so that the world and the traffic have somewhere to come from and go to.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from fusionodom.sim.builder import WorldBuilder
from fusionodom.sim.motion import RoadPath
from fusionodom.sim.world import ClutterZone

__all__ = [
    "A_LAT",
    "POST_ROLL_M",
    "PRE_ROLL_M",
    "RAMP_M",
    "ROUTE_SALT",
    "TRAFFIC_SALT",
    "WORLD_SALT",
    "Plan",
    "Scenery",
    "TrafficSpec",
    "tangent_length",
]

PRE_ROLL_M = 300.0  # path before the start (m)
POST_ROLL_M = 400.0  # path after the last section (m)
A_LAT = 2.0  # comfortable lateral acceleration in turns (m/s²)
RAMP_M = 4.0  # length of the curvature ramps into and out of a turn (m)

# Salts: each random stream of a route draws its own generator from
# ``np.random.default_rng([seed, salt])``, so adding draws to one stream (more scenery,
# say) leaves the others — and the logs that depend only on them — unchanged.
#: Salt of the route's planning stream (walk, stops, speed targets, section seeds).
ROUTE_SALT: dict[str, int] = {"wall": 1, "tunnel": 2, "campus": 3, "mixed": 4}
#: Salt of the traffic stream (which cars come, when and how fast).
TRAFFIC_SALT = 5
#: Salt of the world builder's stream (foliage shapes, surface samples, phases).
WORLD_SALT = 99

#: Adds a section's objects to the world between arc lengths ``lo`` and ``hi`` (m).
Scenery = Callable[[WorldBuilder, RoadPath, float, float], None]


@dataclass(frozen=True, kw_only=True)
class TrafficSpec:
    """Oncoming and overtaking cars over one stretch of the route.

    Attributes:
        s_start_m: arc length where the stretch begins (m).
        s_end_m: arc length where it ends (m).
        oncoming_per_min: mean number of oncoming cars per minute the ego vehicle
            spends in the stretch (scaled by ``RouteOptions.traffic``; Poisson).
        overtaking_per_min: the same for cars overtaking the ego vehicle.
        lane_offset_m: lateral offset of the other cars' lane from the ego path (m,
            right positive).
        oncoming_speed_mps: nominal speed of oncoming cars (m/s); each car draws
            ×U(0.8, 1.2) of it (at least 4 m/s). Overtaking cars drive 3–7 m/s faster
            than the ego vehicle when they pass.
    """

    s_start_m: float
    s_end_m: float
    oncoming_per_min: float
    overtaking_per_min: float
    lane_offset_m: float
    oncoming_speed_mps: float


@dataclass
class Plan:
    """A route under construction: curvature, limits and scenery along arc length.

    Attributes:
        knots_s: arc lengths of the curvature knots (m); the curvature is linear
            between knots.
        knots_k: curvature at each knot (1/m, positive turns right).
        vmax: ``(s_start, s_end, v_max)`` speed limits (m, m, m/s).
        stops: ``(s, dwell_s)``: stop at arc length ``s`` (m) for ``dwell_s`` seconds.
        sections: ``(s_start, s_end, kind)`` of each section (m, m, name).
        clutter: ground-clutter zones in order of ``s_start``.
        traffic: the traffic of each section.
        scenery: callbacks that add each section's objects to the world.
        s: arc length reached so far (m).
        start_dwell_s: standing still at the start (s).
        v_start: speed at the start (m/s).
    """

    knots_s: list[float] = field(default_factory=lambda: [-PRE_ROLL_M])
    knots_k: list[float] = field(default_factory=lambda: [0.0])
    vmax: list[tuple[float, float, float]] = field(default_factory=list)
    stops: list[tuple[float, float]] = field(default_factory=list)
    sections: list[tuple[float, float, str]] = field(default_factory=list)
    clutter: list[ClutterZone] = field(default_factory=list)
    traffic: list[TrafficSpec] = field(default_factory=list)
    scenery: list[Scenery] = field(default_factory=list)
    s: float = 0.0
    start_dwell_s: float = 0.0
    v_start: float = 0.0

    def straight(self, length: float) -> None:
        """A straight of ``length`` metres (nothing for a non-positive length)."""
        if length > 0:
            self.s += length

    def turn(self, angle: float, radius: float) -> None:
        """A turn by ``angle`` (rad, + right) of radius ``radius``, with curvature ramps."""
        k = np.sign(angle) / radius
        arc = abs(angle) * radius
        s0 = self.s
        # ∫κ = k·arc exactly: ramps of RAMP_M up and down around a plateau of arc − ramp.
        self.knots_s += [s0, s0 + RAMP_M, s0 + arc, s0 + arc + RAMP_M]
        self.knots_k += [0.0, k, k, 0.0]
        self.s = s0 + arc + RAMP_M

    def limit(self, s0: float, s1: float, v: float) -> None:
        """A speed limit of ``v`` (m/s) between arc lengths ``s0`` and ``s1`` (m)."""
        self.vmax.append((s0, s1, v))

    def section(self, kind: str, s0: float, s1: float, *, cnr_db_at_10m: float) -> None:
        """Record a finished section: its extent and its ground-clutter level.

        Args:
            kind: the section's name (``"campus"``, ``"link"``, …).
            s0: arc length where it starts (m).
            s1: arc length where it ends (m).
            cnr_db_at_10m: its ground-clutter level (see :class:`ClutterZone`).
        """
        self.sections.append((s0, s1, kind))
        self.clutter.append(ClutterZone(s_start=s0, cnr_db_at_10m=cnr_db_at_10m))


def tangent_length(radius: float, angle: float) -> float:
    """Distance from a turn's start to the corner it rounds (approximately R·tan(θ/2))."""
    return radius * np.tan(abs(angle) / 2.0) + 0.5 * RAMP_M
