"""SE(2) geometry in the Oxford/Navtech frame convention (see ``docs/conventions.md``)."""

from fusionodom.geometry.se2 import (
    between,
    compose,
    from_matrix,
    integrate,
    inverse,
    relative_poses,
    to_matrix,
    transform_points,
    wrap_angle,
)

__all__ = [
    "between",
    "compose",
    "from_matrix",
    "integrate",
    "inverse",
    "relative_poses",
    "to_matrix",
    "transform_points",
    "wrap_angle",
]
