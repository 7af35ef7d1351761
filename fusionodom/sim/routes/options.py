"""Names, options and argument checks shared by every route."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fusionodom.errors import CheckedSettings, SimulationError, check_choice, setting
from fusionodom.sim.scenery import CAR_LENGTH_M

__all__ = ["ROUTE_DESCRIPTIONS", "RouteOptions", "check_route_name", "check_seed", "route_names"]


@dataclass(frozen=True, kw_only=True)
class RouteOptions(CheckedSettings):
    """Knobs shared by all routes.

    Attributes:
        chase_car: include the chase car.
        chase_gap_m: distance from the chase car's centre to the ego radar (m).
        traffic: multiplier on each section's rate of oncoming / overtaking cars (0 for
            none).
        ghosts: add multipath mirror ghosts of strong scatterers.
    """

    chase_car: bool = True
    chase_gap_m: float = setting(14.0, above=CAR_LENGTH_M, note="more than a car length")
    traffic: float = setting(1.0, at_least=0)
    ghosts: bool = True


ROUTE_DESCRIPTIONS: dict[str, str] = {
    "wall": "car park: 10 mph towards a building facade, U-turn, away again (laps)",
    "tunnel": "long straight rural lane between continuous hedges; speed varies 5-16 m/s",
    "campus": "feature-rich street grid: buildings, poles, signs, trees, parked cars, traffic",
    "mixed": "campus, rural link, tunnel of trees, link, wall car park (~30/45/25 % of time)",
}


def route_names() -> tuple[str, ...]:
    """The valid route names."""
    return tuple(ROUTE_DESCRIPTIONS)


def check_route_name(name: str) -> str:
    """Return ``name`` if it is a route, else raise :class:`ConfigError` listing them."""
    check_choice("route (--route)", name, route_names())
    return name


def check_seed(seed: object, where: str = "seed") -> int:
    """Return ``seed`` if it is a non-negative integer (numpy seeds must be), else raise.

    Raises:
        SimulationError: a negative or non-integer seed (``where`` names the option).
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise SimulationError(f"{where} must be a non-negative integer, got {seed!r}")
    return int(seed)
