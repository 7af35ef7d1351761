"""Fusers: combine the estimators' estimates of one step into one relative pose.

Importing this package registers ``softmax`` (the paper's complementary filter),
``kalman`` (filterpy, constant-velocity twist), ``pose-graph`` (GTSAM, iSAM2 fixed-lag)
and ``none`` (pass one estimator through) as lazy registry entries: filterpy and GTSAM
are imported only when their fuser is first created or its class first accessed.
"""

from fusionodom.registry import FUSERS, lazy_exports

#: Built-in fusers: registry name -> "module:class".
BUILTIN_FUSERS = {
    "kalman": "fusionodom.fusers.kalman:KalmanFuser",
    "none": "fusionodom.fusers.passthrough:PassthroughFuser",
    "pose-graph": "fusionodom.fusers.pose_graph:PoseGraphFuser",
    "softmax": "fusionodom.fusers.softmax:SoftmaxFuser",
}
FUSERS.register_lazy_table(BUILTIN_FUSERS)

_LAZY = {
    ".base": ("Fuser",),
    ".kalman": ("KalmanConfig", "KalmanFuser"),
    ".passthrough": ("PassthroughConfig", "PassthroughFuser"),
    ".pose_graph": ("PoseGraphConfig", "PoseGraphFuser"),
    ".softmax": ("SoftmaxConfig", "SoftmaxFuser"),
}
__getattr__, __dir__, __all__ = lazy_exports(__name__, _LAZY, eager=("BUILTIN_FUSERS",))
