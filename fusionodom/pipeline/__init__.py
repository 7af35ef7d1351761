"""The pipeline: estimators and a fuser over a stream of scans, integrated.

Names are loaded on first access (PEP 562), so importing the package stays cheap.
"""

from fusionodom.registry import lazy_exports

_LAZY = {
    ".config": ("PipelineConfig",),
    ".pipeline": ("Pipeline", "PipelineStep"),
    ".trajectory": ("Trajectory", "align_relative", "ground_truth_trajectory"),
}
__getattr__, __dir__, __all__ = lazy_exports(__name__, _LAZY)
