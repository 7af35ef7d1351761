"""Fusers: combine the estimators' estimates of one step into one relative pose.

Importing this package registers ``softmax`` (the paper's complementary filter),
``kalman`` (filterpy, constant-velocity twist), ``pose-graph`` (GTSAM, iSAM2 fixed-lag)
and ``none`` (pass one estimator through).
"""

from fusionodom.fusers.base import Fuser
from fusionodom.fusers.kalman import KalmanConfig, KalmanFuser
from fusionodom.fusers.passthrough import PassthroughConfig, PassthroughFuser
from fusionodom.fusers.pose_graph import PoseGraphConfig, PoseGraphFuser
from fusionodom.fusers.softmax import SoftmaxConfig, SoftmaxFuser

__all__ = [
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
