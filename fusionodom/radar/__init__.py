"""Radar geometry: polar → Cartesian conversion, Doppler channel split, zig-zag shifts.

Names are loaded on first access (PEP 562), so importing the package stays cheap.
"""

from fusionodom.registry import lazy_attributes

_LAZY = {
    "CartesianGeometry": ".cartesian",
    "polar_to_cartesian": ".cartesian",
    "doppler_channels": ".doppler_split",
    "doppler_channels_cartesian": ".doppler_split",
    "ZigzagDetection": ".zigzag",
    "detect_chirp": ".zigzag",
    "neighbour_shifts": ".zigzag",
}
__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)

__all__ = [
    "CartesianGeometry",
    "ZigzagDetection",
    "detect_chirp",
    "doppler_channels",
    "doppler_channels_cartesian",
    "neighbour_shifts",
    "polar_to_cartesian",
]
