import zlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fusionodom.errors import LogFormatError
from fusionodom.io import (
    PolarRows,
    decode_polar_png,
    encode_polar_png,
    read_polar_png,
    rows_of_scan,
)


def _rows(seed=0, a=16, b=40):
    rng = np.random.default_rng(seed)
    return PolarRows(
        timestamps=(1_700_000_000_000_000 + np.cumsum(rng.integers(500, 700, a))).astype(np.int64),
        encoder=(np.arange(a) * 350).astype(np.uint16),
        flags=rng.choice([0, 255], a).astype(np.uint8),
        power=rng.integers(0, 256, (a, b), dtype=np.uint8),
    )


def test_round_trip_bit_exact(tmp_path):
    rows = _rows()
    data = encode_polar_png(rows)
    back = decode_polar_png(data)
    for f in ("timestamps", "encoder", "flags", "power"):
        np.testing.assert_array_equal(getattr(back, f), getattr(rows, f))
    # Re-encoding the decoded rows gives the same pixels.
    assert decode_polar_png(encode_polar_png(back)).power.tobytes() == rows.power.tobytes()


def test_scan_round_trip(scan_factory):
    s = scan_factory()
    back = decode_polar_png(encode_polar_png(rows_of_scan(s)))
    np.testing.assert_array_equal(back.power, s.power)
    np.testing.assert_array_equal(back.timestamps, s.timestamps)
    np.testing.assert_array_equal(back.encoder, s.encoder)


def test_truncated_and_not_png(tmp_path):
    data = encode_polar_png(_rows())
    p = tmp_path / "x.png"
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(LogFormatError, match="x.png"):
        read_polar_png(p)
    p.write_bytes(b"hello")
    with pytest.raises(LogFormatError, match="not a PNG"):
        read_polar_png(p)
    with pytest.raises(LogFormatError, match="cannot read"):
        read_polar_png(tmp_path / "missing.png")


def _png(width, height, channels=1):
    import cv2

    img = np.zeros((height, width, channels) if channels > 1 else (height, width), np.uint8)
    return cv2.imencode(".png", img)[1].tobytes()


def test_bad_geometry_rejected():
    with pytest.raises(LogFormatError, match="header"):
        decode_polar_png(_png(11, 10))
    with pytest.raises(LogFormatError, match="single-channel"):
        decode_polar_png(_png(20, 10, 3))
    with pytest.raises(LogFormatError, match="at least 2"):
        decode_polar_png(_png(20, 1))


def _chunk(kind: bytes, payload: bytes) -> bytes:
    import struct

    return (
        struct.pack(">I", len(payload))
        + kind
        + payload
        + struct.pack(">I", zlib.crc32(kind + payload))
    )


SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _same_as_pillow(rows, data):
    """A successful decode returned the image's rows byte for byte.

    Pillow (an independent PNG decoder; ours uses OpenCV) is the reference.
    """
    import io

    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(data)))
    assert img.dtype == np.uint8 and img.ndim == 2
    a = img.shape[0]
    assert rows.power.shape == (a, img.shape[1] - 11)
    np.testing.assert_array_equal(rows.power, img[:, 11:])
    np.testing.assert_array_equal(rows.timestamps, img[:, 0:8].copy().view("<i8").ravel())
    np.testing.assert_array_equal(rows.encoder, img[:, 8:10].copy().view("<u2").ravel())
    np.testing.assert_array_equal(rows.flags, img[:, 10])


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.binary(max_size=400))
def test_arbitrary_bytes_load_or_raise_fusionodom_error(data):
    try:
        rows = decode_polar_png(data)
    except LogFormatError as exc:
        if not data.startswith(SIGNATURE):
            assert "not a PNG" in str(exc)
        return
    _same_as_pillow(rows, data)


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=300), st.integers(0, 2000))
def test_png_signature_then_garbage(data, cut):
    original = _rows(a=4, b=20)
    valid = encode_polar_png(original)
    candidates = [
        SIGNATURE + data,
        valid[:cut] + data,
        valid[:8] + _chunk(b"IHDR", data[:13]),
    ]
    for c in candidates:
        try:
            rows = decode_polar_png(c)
        except LogFormatError:
            continue
        _same_as_pillow(rows, c)
        if c.startswith(valid):  # the whole PNG, then junk after its end: the same rows
            for f in ("timestamps", "encoder", "flags", "power"):
                np.testing.assert_array_equal(getattr(rows, f), getattr(original, f))
    # However it is cut, the complete file decodes only when nothing is missing.
    if cut < len(valid):
        with pytest.raises(LogFormatError):
            decode_polar_png(valid[:cut])
