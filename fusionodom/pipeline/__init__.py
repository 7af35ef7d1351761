"""The pipeline: estimators and a fuser over a stream of scans, integrated.

Names are loaded on first access (PEP 562), so importing the package stays cheap.
"""

from fusionodom.registry import lazy_attributes

_LAZY = {
    "PipelineConfig": ".config",
    "Pipeline": ".pipeline",
    "PipelineStep": ".pipeline",
    "Trajectory": ".trajectory",
    "align_relative": ".trajectory",
    "ground_truth_trajectory": ".trajectory",
}
__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)

__all__ = [
    "Pipeline",
    "PipelineConfig",
    "PipelineStep",
    "Trajectory",
    "align_relative",
    "ground_truth_trajectory",
]
