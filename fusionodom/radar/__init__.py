"""Radar geometry: polar → Cartesian conversion, Doppler channel split, zig-zag shifts.

Names are loaded on first access (PEP 562), so importing the package stays cheap.
"""

from fusionodom.registry import lazy_exports

_LAZY = {
    ".cartesian": ("CartesianGeometry", "polar_to_cartesian"),
    ".doppler_split": ("doppler_channels", "doppler_channels_cartesian"),
    ".zigzag": ("ZigzagDetection", "detect_chirp", "neighbour_shifts"),
}
__getattr__, __dir__, __all__ = lazy_exports(__name__, _LAZY)
