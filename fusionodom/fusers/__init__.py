"""Fusers: combine the estimators' estimates of one step into one relative pose.

Importing this package registers ``softmax`` (the paper's complementary filter),
``kalman`` (filterpy, constant-velocity twist), ``pose-graph`` (GTSAM, iSAM2 fixed-lag)
and ``none`` (pass one estimator through) as lazy registry entries: filterpy and GTSAM
are imported only when their fuser is first created or its class first accessed.
"""

from fusionodom.registry import FUSERS, lazy_attributes

#: Built-in fusers: registry name -> "module:class".
BUILTIN_FUSERS = {
    "kalman": "fusionodom.fusers.kalman:KalmanFuser",
    "none": "fusionodom.fusers.passthrough:PassthroughFuser",
    "pose-graph": "fusionodom.fusers.pose_graph:PoseGraphFuser",
    "softmax": "fusionodom.fusers.softmax:SoftmaxFuser",
}
FUSERS.register_lazy_table(BUILTIN_FUSERS)

_LAZY = {
    "Fuser": ".base",
    "KalmanConfig": ".kalman",
    "KalmanFuser": ".kalman",
    "PassthroughConfig": ".passthrough",
    "PassthroughFuser": ".passthrough",
    "PoseGraphConfig": ".pose_graph",
    "PoseGraphFuser": ".pose_graph",
    "SoftmaxConfig": ".softmax",
    "SoftmaxFuser": ".softmax",
}
__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)

__all__ = [
    "BUILTIN_FUSERS",
    "Fuser",
    "KalmanConfig",
    "KalmanFuser",
    "PassthroughConfig",
    "PassthroughFuser",
    "PoseGraphConfig",
    "PoseGraphFuser",
    "SoftmaxConfig",
    "SoftmaxFuser",
]
