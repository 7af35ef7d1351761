"""Absolute trajectories in the formats other odometry tools read (TUM, KITTI).

Poses are those of each scan in the first scan's frame, in this project's frame
(``docs/conventions.md``): x forward, y right, z down, yaw θ a rotation about +z
(clockwise seen from above). The planar pose ``(x, y, θ)`` becomes the 3-D pose
``t = (x, y, 0)``, ``R = Rz(θ)`` in that right-handed frame, so path lengths, drift
and relative errors computed by evo, the KITTI devkit or the TUM tools equal ours.

* **TUM** (``t x y z qx qy qz qw``): one line per scan, ``t`` in seconds (UNIX time,
  microsecond precision), the quaternion of ``Rz(θ)``: ``(0, 0, sin θ/2, cos θ/2)``.
* **KITTI**: one line per scan, the first 3 rows of the 4×4 pose matrix, row-major
  (12 numbers); no timestamps (KITTI keeps them in a separate ``times.txt``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from fusionodom.errors import ConfigError

__all__ = ["EXPORT_FORMATS", "EXPORT_SUFFIXES", "write_tum", "write_kitti"]

#: Formats ``fusionodom export`` writes; ``oxford`` is the relative-pose CSV.
EXPORT_FORMATS = ("tum", "kitti", "oxford")
#: The file name ``run --export`` gives each format inside OUT_DIR.
EXPORT_SUFFIXES = {
    "tum": "trajectory_tum.txt",
    "kitti": "trajectory_kitti.txt",
    "oxford": "odometry_oxford.csv",
}


def _checked(poses: ArrayLike) -> np.ndarray:
    p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    if not np.all(np.isfinite(p)):
        k = int(np.flatnonzero(~np.all(np.isfinite(p), axis=1))[0])
        raise ConfigError(
            f"pose {k} is not finite: the odometry has a gap before it, and absolute poses "
            "cannot be chained across a gap; export the part before the gap"
        )
    return p


def write_tum(path: str | Path, timestamps_us: ArrayLike, poses: ArrayLike) -> Path:
    """Write ``t x y z qx qy qz qw`` lines (t in s) for ``(N, 3)`` poses ``(x, y, θ)``."""
    p = _checked(poses)
    t = np.asarray(timestamps_us, dtype=np.int64).reshape(-1)
    if t.size != p.shape[0]:
        raise ConfigError(f"{t.size} timestamps for {p.shape[0]} poses")
    out = Path(path)
    with out.open("w") as fh:
        for ts, (x, y, th) in zip(t, p, strict=True):
            sec, us = divmod(int(ts), 1_000_000)
            qz, qw = float(np.sin(th / 2)), float(np.cos(th / 2))
            fh.write(f"{sec}.{us:06d} {float(x)!r} {float(y)!r} 0.0 0.0 0.0 {qz!r} {qw!r}\n")
    return out


def write_kitti(path: str | Path, poses: ArrayLike) -> Path:
    """Write KITTI pose lines (``r11 r12 r13 tx r21 r22 r23 ty r31 r32 r33 tz``)."""
    p = _checked(poses)
    out = Path(path)
    with out.open("w") as fh:
        for x, y, th in p:
            c, s = float(np.cos(th)), float(np.sin(th))
            row = (c, -s, 0.0, float(x), s, c, 0.0, float(y), 0.0, 0.0, 1.0, 0.0)
            fh.write(" ".join(repr(v) for v in row) + "\n")
    return out
