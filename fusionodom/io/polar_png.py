"""Navtech polar PNGs in the Oxford Radar RobotCar / Boreas layout.

One image row per azimuth, ``11 + B`` uint8 columns:

=========  ==========================================================
bytes 0–7  int64 UNIX timestamp of the azimuth (µs), little-endian
bytes 8–9  uint16 encoder count; azimuth = count / encoder_size · 2π
byte 10    flag: "valid" (255) in Oxford data, "chirp up" (255) in newer Boreas data
bytes 11+  power of each range bin, uint8 log scale
=========  ==========================================================
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from fusionodom.errors import LogFormatError

__all__ = ["PolarRows", "decode_polar_png", "encode_polar_png", "read_polar_png", "write_polar_png"]

HEADER_BYTES = 11


@dataclass(frozen=True, eq=False)
class PolarRows:
    """The raw content of one polar PNG, before any interpretation of the log config."""

    timestamps: NDArray[np.int64]
    encoder: NDArray[np.uint16]
    flags: NDArray[np.uint8]
    power: NDArray[np.uint8]


def _split(image: NDArray[np.uint8], where: str) -> PolarRows:
    if image.ndim != 2:
        raise LogFormatError(
            f"{where}: expected a single-channel (grey) PNG, got shape {image.shape}"
        )
    if image.dtype != np.uint8:
        raise LogFormatError(f"{where}: expected 8-bit pixels, got {image.dtype}")
    if image.shape[1] <= HEADER_BYTES:
        raise LogFormatError(
            f"{where}: rows are {image.shape[1]} bytes wide, need more than the "
            f"{HEADER_BYTES}-byte header (timestamp, encoder, flag) plus power bins"
        )
    if image.shape[0] < 2:
        raise LogFormatError(f"{where}: a scan needs at least 2 azimuth rows, got {image.shape[0]}")
    image = np.ascontiguousarray(image)
    ts = image[:, 0:8].copy().view("<i8").reshape(-1).astype(np.int64)
    enc = image[:, 8:10].copy().view("<u2").reshape(-1).astype(np.uint16)
    return PolarRows(
        timestamps=ts, encoder=enc, flags=image[:, 10].copy(), power=image[:, HEADER_BYTES:].copy()
    )


def decode_polar_png(data: bytes, where: str = "<bytes>") -> PolarRows:
    """Decode the bytes of a polar PNG; any malformed input raises :class:`LogFormatError`."""
    if len(data) < 8 or data[:8] != b"\x89PNG\r\n\x1a\n":
        raise LogFormatError(f"{where}: not a PNG file (bad signature); the file may be truncated")
    buf = np.frombuffer(data, dtype=np.uint8)
    try:
        image = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
    except cv2.error as exc:
        raise LogFormatError(
            f"{where}: corrupt PNG ({exc.msg.strip() if hasattr(exc, 'msg') else exc})"
        ) from exc
    if image is None:
        raise LogFormatError(f"{where}: corrupt or truncated PNG; re-copy the file from the source")
    return _split(image, where)


def read_polar_png(path: str | Path) -> PolarRows:
    """Read a polar PNG file."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise LogFormatError(f"{p}: cannot read ({exc.strerror})") from exc
    return decode_polar_png(data, str(p))


def encode_polar_png(rows: PolarRows) -> bytes:
    """Encode rows as PNG bytes (lossless, so reading them back is bit-identical)."""
    a = rows.power.shape[0]
    image = np.empty((a, HEADER_BYTES + rows.power.shape[1]), dtype=np.uint8)
    image[:, 0:8] = np.asarray(rows.timestamps, dtype="<i8").reshape(a, 1).view(np.uint8)
    image[:, 8:10] = np.asarray(rows.encoder, dtype="<u2").reshape(a, 1).view(np.uint8)
    image[:, 10] = rows.flags
    image[:, HEADER_BYTES:] = rows.power
    ok, buf = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, 1])
    if not ok:  # pragma: no cover - OpenCV failure
        raise LogFormatError("could not encode the polar PNG")
    return buf.tobytes()


def write_polar_png(path: str | Path, rows: PolarRows) -> Path:
    """Write a polar PNG file."""
    p = Path(path)
    p.write_bytes(encode_polar_png(rows))
    return p
