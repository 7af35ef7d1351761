"""SE(2) geometry in the Oxford/Navtech frame convention (see ``docs/conventions.md``)."""

from fusionodom.geometry.jacobians import exp_jacobian, log_jacobian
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
    "exp_jacobian",
    "from_matrix",
    "integrate",
    "inverse",
    "log",
    "log_jacobian",
    "relative_poses",
    "to_matrix",
    "transform_points",
    "wrap_angle",
]
