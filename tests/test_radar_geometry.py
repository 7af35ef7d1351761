import numpy as np
import pytest

from fusionodom.core import RadarScan
from fusionodom.io import LogWriter, RadarConfig, RadarLog
from fusionodom.radar import (
    CartesianGeometry,
    detect_chirp,
    doppler_channels,
    doppler_channels_cartesian,
    polar_to_cartesian,
)


def _blank(azimuths=400, bins=400, bin_size=0.25):
    enc = (np.arange(azimuths) * (5600 // azimuths)).astype(np.uint16)
    return dict(
        azimuths=enc / 5600 * 2 * np.pi,
        timestamps=1_600_000_000_000_000 + 625 * np.arange(azimuths, dtype=np.int64),
        chirp=np.where(np.arange(azimuths) % 2 == 0, 1, -1).astype(np.int8),
        bin_size_m=bin_size,
        range_offset_m=0.0,
        doppler_beta_s=0.049,
        timestamp=1_600_000_000_000_000,
        encoder=enc,
    )


@pytest.mark.parametrize("x,y", [(20.0, 0.0), (0.0, 15.0), (-12.0, -30.0), (25.0, -25.0)])
def test_single_reflector_lands_on_its_pixel(x, y):
    """A return at body (x, y) — x forward, y right — shows up at the documented pixel."""
    kw = _blank()
    power = np.zeros((400, 400), np.uint8)
    r, a = np.hypot(x, y), np.mod(np.arctan2(y, x), 2 * np.pi)
    row = int(np.argmin(np.abs(np.angle(np.exp(1j * (kw["azimuths"] - a))))))
    col = int(round(r / 0.25 - 0.5))
    power[row, col] = 255
    scan = RadarScan(power=power, **kw)
    geo = CartesianGeometry(size=401, resolution=0.25)
    cart = polar_to_cartesian(scan.power_float, scan, geo)
    pr, pc = np.unravel_index(np.argmax(cart), cart.shape)
    er, ec = geo.pixel_of(x, y)
    # Within the angular quantisation of one azimuth at this range (plus one pixel).
    tol = 1.0 + r * (2 * np.pi / 400) / 0.25
    assert np.hypot(pr - er, pc - ec) <= tol
    # Forward is up the page, right is right.
    if x > 5:
        assert pr < geo.centre
    if y > 5:
        assert pc > geo.centre


def test_remap_table_is_cached():
    """The same polar and output geometry give the very same (read-only) table."""
    from fusionodom.radar.cartesian import remap_table

    geo = CartesianGeometry(32, 0.5)
    az = np.linspace(0.0, 2 * np.pi, 64, endpoint=False).tobytes()
    a = remap_table(geo, az, 64, 0.5, 0.0)
    b = remap_table(geo, az, 64, 0.5, 0.0)
    assert a[0] is b[0] and a[1] is b[1]
    assert not a[0].flags.writeable
    other = remap_table(geo, az, 64, 0.25, 0.0)  # another bin size: another table
    assert other[0] is not a[0]
    # Bin centres of 0.25 m bins sit at twice the fractional index of 0.5 m bins.
    inside = (a[0] >= 0) & (other[0] >= 0)
    np.testing.assert_allclose(other[0][inside] + 0.5, 2 * (a[0][inside] + 0.5), rtol=1e-5)


def test_doppler_split_channels():
    kw = _blank(8, 4)
    power = np.arange(32, dtype=np.uint8).reshape(8, 4)
    scan = RadarScan(power=power, **kw)
    img, az = doppler_channels(scan)
    assert img.shape == (2, 4, 4)
    np.testing.assert_array_equal(img[0] * 255, power[0::2])
    np.testing.assert_array_equal(img[1] * 255, power[1::2])
    np.testing.assert_allclose(az[0], kw["azimuths"][0::2])
    assert doppler_channels_cartesian(scan, CartesianGeometry(16, 0.1)).shape == (2, 16, 16)


def zigzag_scan(v_forward=10.0, parity="even_up", azimuths=400, bins=512, bin_size=0.2, seed=0):
    """Reflectors at fixed body positions with r ± β·u on up/down rows."""
    rng = np.random.default_rng(seed)
    kw = _blank(azimuths, bins, bin_size)
    up = (np.arange(azimuths) % 2 == 0) if parity == "even_up" else (np.arange(azimuths) % 2 == 1)
    kw["chirp"] = np.where(up, 1, -1).astype(np.int8)
    if parity == "none":
        kw["chirp"] = np.zeros(azimuths, np.int8)
    ranges = np.sort(rng.uniform(10, 90, 25))
    amps = rng.uniform(0.4, 1.0, 25)
    rr = (np.arange(bins) + 0.5) * bin_size
    power = np.zeros((azimuths, bins))
    for k in range(azimuths):
        u = v_forward * np.cos(kw["azimuths"][k])
        sign = 0.0 if parity == "none" else (1.0 if up[k] else -1.0)
        for r0, amp in zip(ranges + rng.normal(0, 0.05, 25), amps, strict=True):
            power[k] += amp * np.exp(-0.5 * ((rr - r0 - sign * 0.049 * u) / 0.15) ** 2)
    power += rng.uniform(0, 0.05, power.shape)
    return RadarScan(power=(np.clip(power, 0, 1) * 255).astype(np.uint8), **kw)


@pytest.mark.parametrize("parity", ["even_up", "odd_up"])
def test_detect_chirp_parity_from_zigzag(parity):
    det = detect_chirp(zigzag_scan(10.0, parity))
    assert det.convention == parity
    assert det.forward_speed_m_s == pytest.approx(10.0, rel=0.1)


def test_detect_chirp_none_without_modulation_or_motion():
    assert detect_chirp(zigzag_scan(10.0, "none")).convention == "none"
    assert detect_chirp(zigzag_scan(0.0, "even_up")).convention == "none"


def test_log_auto_chirp_detects_parity(tmp_path):
    s = zigzag_scan(8.0, "odd_up")
    with LogWriter(tmp_path / "log", config=RadarConfig(bin_size_m=0.2, chirp="auto")) as w:
        w.write(s)
    log = RadarLog(tmp_path / "log")
    assert log.chirp.resolved == "odd_up" and "zig-zag" in log.chirp.how
    np.testing.assert_array_equal(log[0].chirp[:4], [-1, 1, -1, 1])


def test_boreas_scan_through_public_api(boreas_log_dir):
    log = RadarLog(boreas_log_dir)
    s = log[0]
    assert s.power.shape == (400, 6848)
    assert s.bin_size_m == pytest.approx(0.04381)
    d = np.diff(s.timestamps)
    assert np.all(d > 0)
    assert 600 < d.mean() < 650 and d.min() < d.max()  # ~625 µs with jitter
    assert s.encoder[0] == 7 and np.all(np.diff(s.encoder.astype(int)) == 14)
    assert (s.chirp == 1).sum() == 200 and (s.chirp == -1).sum() == 200
    assert np.all(s.chirp[1::2] == 1)  # up-chirp on the odd rows
    geo = CartesianGeometry.fit_range(256, 100.0)
    cart = polar_to_cartesian(s.power_float, s, geo)
    assert cart.shape == (256, 256) and np.isfinite(cart).all() and cart.max() > 0.3
    two = doppler_channels_cartesian(s, geo)
    assert two.shape == (2, 256, 256)
    # The two modulations see the same stationary scene: strongly correlated channels.
    c = np.corrcoef(two[0].ravel(), two[1].ravel())[0, 1]
    assert c > 0.6
