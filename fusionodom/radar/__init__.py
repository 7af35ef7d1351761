"""Radar geometry: polar → Cartesian conversion, Doppler channel split, zig-zag shifts."""

from fusionodom.radar.cartesian import CartesianGeometry, polar_to_cartesian
from fusionodom.radar.doppler_split import doppler_channels, doppler_channels_cartesian
from fusionodom.radar.zigzag import ZigzagDetection, detect_chirp, neighbour_shifts

__all__ = [
    "CartesianGeometry",
    "ZigzagDetection",
    "detect_chirp",
    "doppler_channels",
    "doppler_channels_cartesian",
    "neighbour_shifts",
    "polar_to_cartesian",
]
