"""The pipeline: estimators and a fuser over a stream of scans, integrated."""

from fusionodom.pipeline.config import PipelineConfig
from fusionodom.pipeline.pipeline import Pipeline, PipelineStep
from fusionodom.pipeline.trajectory import Trajectory, align_relative, ground_truth_trajectory

__all__ = [
    "Pipeline",
    "PipelineConfig",
    "PipelineStep",
    "Trajectory",
    "align_relative",
    "ground_truth_trajectory",
]
