"""SE(2) geometry in the Oxford/Navtech frame convention (see ``docs/conventions.md``)."""

from fusionodom.geometry.se2 import (
    between,
    compose,
    exp,
    from_matrix,
    integrate,
    inverse,
    log,
    relative_poses,
    to_matrix,
    transform_points,
    wrap_angle,
)

__all__ = [
    "between",
    "compose",
    "exp",
    "from_matrix",
    "integrate",
    "inverse",
    "log",
    "relative_poses",
    "to_matrix",
    "transform_points",
    "wrap_angle",
]
