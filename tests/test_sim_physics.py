"""Physics of the simulated radar, measured from the rendered polar images.

Every expectation is computed here from the scene's geometry in closed form (sensor
position at each row's own timestamp, line of sight, closing speed); the renderer's
internals are not used. Peaks are located on the uint8 rows by a parabola through the
five bins around the maximum.
"""

from __future__ import annotations

import numpy as np
import pytest

from fusionodom.radar.zigzag import pair_shifts
from fusionodom.sim import Scene, SensorConfig, simulate
from fusionodom.sim.builder import Leaves, Surface, WorldBuilder
from fusionodom.sim.motion import RoadPath, SpeedProfile, VehicleMotion
from fusionodom.sim.scenery import car_body
from fusionodom.sim.world import Agent, ClutterZone

BETA = 0.049
# The scatterer physics in isolation: the scan artefacts (streaks, vehicle returns, dense
# clutter; tested in test_sim_artefacts.py) are off.
CFG = SensorConfig(artefacts=False, num_azimuths=200, num_bins=1024)  # 1.8° rows, 4.38 cm bins
BIN = CFG.bin_size_m
QUIET = (ClutterZone(s_start=-np.inf, cnr_db_at_10m=-60.0),)  # receiver noise only


def straight_ego(speed: float) -> VehicleMotion:
    """Driving along +x from the origin at a constant speed (m/s)."""
    path = RoadPath.from_curvature([0.0], [0.0], s0=-200.0, s1=800.0)
    return VehicleMotion(path=path, profile=SpeedProfile.constant(speed))


def first_scan(builder: WorldBuilder, ego: VehicleMotion, agents=(), cfg=CFG, seed=0, k=0):
    scene = Scene(
        name="test",
        world=builder.build(),
        ego=ego,
        agents=tuple(agents),
        clutter=QUIET,
        duration_s=(k + 1) / cfg.rotation_hz,
    )
    items = list(simulate(scene, sensor=cfg, seed=seed))
    return items[k].scan


def row_times(scan) -> np.ndarray:
    """Seconds since the route start of every row (the route starts at the first scan)."""
    return (scan.timestamps - scan.timestamps[0]) * 1e-6 + 0.0


def peak_bin(row: np.ndarray, near: float, half: int = 40) -> tuple[float, float]:
    """Sub-bin position and height of the strongest peak within ``half`` bins of ``near``."""
    row = row.astype(np.float64)
    lo = max(2, int(near) - half)
    hi = min(row.size - 2, int(near) + half)
    k = lo + int(np.argmax(row[lo:hi]))
    c = np.polyfit(np.arange(-2, 3), row[k - 2 : k + 3], 2)
    return k - c[1] / (2.0 * c[0]), row[k]


def to_bin(r: np.ndarray) -> np.ndarray:
    """Fractional bin index of range ``r`` (bin i is centred at (i + 0.5) · size)."""
    return r / BIN - 0.5


def noise_level(scan) -> float:
    return float(np.median(scan.power[:, 200:]))


# --------------------------------------------------------------------- Doppler shift
@pytest.mark.parametrize("parity", ["even_up", "odd_up"])
def test_static_point_appears_at_r_plus_minus_beta_u_at_the_right_azimuth(parity):
    v = 10.0
    target = np.array([20.0, 5.0])
    b = WorldBuilder(np.random.default_rng(0))
    b.add_points(target[None, :], 10.0)
    cfg = SensorConfig(artefacts=False, num_azimuths=200, num_bins=1024, chirp=parity)
    scan = first_scan(b, straight_ego(v), cfg=cfg)
    t = row_times(scan)
    dx, dy = target[0] - v * t, target[1] - 0.0
    r = np.hypot(dx, dy)
    u = v * dx / r  # sensor velocity (v, 0) along the line of sight; closing > 0
    bearing = np.arctan2(dy, dx)
    # The brightest row is the one whose azimuth is nearest the target's bearing then.
    j = int(np.argmax(scan.power.max(axis=1)))
    assert abs(scan.azimuths[j] - bearing[j]) <= 0.5 * 2 * np.pi / cfg.num_azimuths + 1e-9
    floor = noise_level(scan)
    errors, signs, true_pos = [], [], []
    for jj in range(j - 2, j + 3):
        pos, height = peak_bin(scan.power[jj], to_bin(r[jj]))
        if height < floor + 60:  # 30 dB above the noise: a clean peak
            continue
        expected = to_bin(r[jj] + scan.chirp[jj] * BETA * u[jj])
        errors.append(pos - expected)
        signs.append(scan.chirp[jj])
        true_pos.append(pos - to_bin(r[jj]))  # apparent minus true range (bins)
    assert len(errors) >= 3 and set(signs) == {-1, 1}
    assert np.max(np.abs(errors)) < 0.5  # within half a bin (2.2 cm) of r ± β·u
    # Up rows appear beyond the target (+βu ≈ +11 bins), down rows before it.
    for c, d in zip(signs, true_pos, strict=True):
        assert np.sign(d) == c and abs(d) > 8
    # Row parity follows the configured convention.
    assert (scan.chirp[j] > 0) == ((j % 2 == 0) == (parity == "even_up"))


def test_stationary_vehicle_shows_no_zigzag():
    b = WorldBuilder(np.random.default_rng(1))
    for xy in ([15.0, 3.0], [25.0, -8.0], [-12.0, 6.0]):
        b.add_points(np.array([xy]), 10.0)
    scan = first_scan(b, straight_ego(0.0))
    floor = noise_level(scan)
    for xy in ([15.0, 3.0], [25.0, -8.0], [-12.0, 6.0]):
        r = float(np.hypot(*xy))
        az = np.mod(np.arctan2(xy[1], xy[0]), 2 * np.pi)
        j = int(np.argmin(np.abs(np.angle(np.exp(1j * (scan.azimuths - az))))))
        pos = []
        for jj in (j - 1, j, j + 1):
            p, h = peak_bin(scan.power[jj % CFG.num_azimuths], to_bin(r))
            if h >= floor + 60:
                pos.append((scan.chirp[jj % CFG.num_azimuths], p))
        ups = [p for c, p in pos if c > 0]
        downs = [p for c, p in pos if c < 0]
        assert ups and downs
        assert abs(np.mean(ups) - np.mean(downs)) < 0.5
        assert abs(np.mean([p for _, p in pos]) - to_bin(r)) < 0.5


def _alternating_shift(scan, rows, lo_bin, hi_bin):
    """Mean of (up row − down row) range shift (bins) over neighbouring row pairs."""
    prof = scan.power[:, lo_bin:hi_bin].astype(np.float32)
    prof = np.maximum(prof - np.median(prof, axis=1, keepdims=True) - 20, 0)
    out = []
    for j in rows:
        a, b = prof[j], prof[j + 1]
        s, peak, _ = pair_shifts(a[None, :], b[None, :], max_lag=60)
        # s: shift of row j+1 relative to row j; convert to (up − down).
        up_minus_down = -s[0] if scan.chirp[j] > 0 else s[0]
        out.append(up_minus_down)
    return np.array(out)


def test_wall_ahead_at_10_mph_shows_a_zigzag_of_two_beta_u():
    v = 4.4704  # 10 mph
    b = WorldBuilder(np.random.default_rng(2))
    b.add_surface([30.0, -25.0], [30.0, 25.0], Surface(rcs_per_m=0.3, specular=10.0), facing=[0, 0])
    scan = first_scan(b, straight_ego(v))
    t = row_times(scan)
    lo, hi = int(to_bin(26.0)), int(to_bin(40.0))
    # Rows looking within ±25° of straight ahead (both ends of the sweep).
    a = np.angle(np.exp(1j * scan.azimuths))
    rows = [
        j
        for j in range(CFG.num_azimuths - 1)
        if abs(a[j]) < np.radians(25) and abs(a[j + 1]) < np.radians(25)
    ]
    measured = _alternating_shift(scan, rows, lo, hi) * BIN
    # Along each row's beam the wall is at r = (30 − x(t)) / cos α and closes at
    # u = v cos α. A pair's (up − down) difference is 2βu plus the geometric change of r
    # between its two rows, whose sign flips with the pair's order.
    x = v * t
    rng_ = (30.0 - x) / np.cos(a)
    u = v * np.cos(a)
    app = rng_ + scan.chirp * BETA * u
    expected = np.array(
        [app[j] - app[j + 1] if scan.chirp[j] > 0 else app[j + 1] - app[j] for j in rows]
    )
    zigzag = np.array([BETA * (u[j] + u[j + 1]) for j in rows])  # the Doppler part alone
    assert np.median(np.abs(measured - expected)) < 0.5 * BIN
    # Averaged over pairs the geometry cancels: the zig-zag is 2βu ≈ 0.44 m (10 bins).
    assert abs(np.mean(measured) - np.mean(zigzag)) < 0.5 * BIN
    assert np.mean(zigzag) == pytest.approx(2 * BETA * v, rel=0.05)


def test_zigzag_grows_with_speed_and_cos_azimuth():
    b = WorldBuilder(np.random.default_rng(3))
    # A ring of walls facing the sensor at 25 m in every direction.
    ang = np.radians(np.arange(0, 360, 10))
    for a0 in ang:
        c = 25.0 * np.array([np.cos(a0), np.sin(a0)])
        tvec = np.array([-np.sin(a0), np.cos(a0)])
        wall = Surface(rcs_per_m=0.3, specular=10.0)
        b.add_surface(c - 2.0 * tvec, c + 2.0 * tvec, wall, facing=[0, 0])
    lo, hi = int(to_bin(20.0)), int(to_bin(30.0))
    results = {}
    for v in (5.0, 10.0):
        scan = first_scan(b, straight_ego(v), seed=4)
        a = scan.azimuths
        rows = [j for j in range(CFG.num_azimuths - 1)]
        meas = _alternating_shift(scan, rows, lo, hi) * BIN
        mid = 0.5 * (a[:-1] + a[1:])[rows]
        keep = np.abs(meas) < 2.0
        # Least squares of the alternating shift on cos(α): slope = 2βv.
        slope = np.sum(meas[keep] * np.cos(mid[keep])) / np.sum(np.cos(mid[keep]) ** 2)
        results[v] = slope
        assert slope == pytest.approx(2 * BETA * v, rel=0.08)
    assert results[10.0] / results[5.0] == pytest.approx(2.0, rel=0.1)


def test_chase_car_at_ego_speed_shows_no_zigzag_while_static_targets_do():
    v = 10.0
    ego = straight_ego(v)
    sc, seg = car_body(np.random.default_rng(5))
    chase = Agent(
        name="chase",
        trajectory=VehicleMotion(path=ego.path, profile=ego.profile.shifted(-15.0)),
        scatterers=sc,
        segments=seg,
        radius_m=2.5,
    )
    b = WorldBuilder(np.random.default_rng(6))
    b.add_surface([-15.0, -8.0], [-15.0, -5.0], Surface(rcs_per_m=1.0), facing=[0, 0])
    scan = first_scan(b, ego, agents=[chase])
    a = np.angle(np.exp(1j * scan.azimuths))
    behind = [
        j
        for j in range(CFG.num_azimuths - 1)
        if abs(abs(a[j]) - np.pi) < np.radians(3.5) and abs(abs(a[j + 1]) - np.pi) < np.radians(3.5)
    ]
    lo, hi = int(to_bin(10.0)), int(to_bin(15.0))  # the car's front face is 12.7 m behind
    car = _alternating_shift(scan, behind, lo, hi) * BIN
    assert len(car) >= 2
    assert abs(np.mean(car)) < 0.5 * BIN  # no zig-zag: co-moving, u = 0
    # The static wall beside it, seen backwards (u = −v cos 160° > 0 receding … sign aside)
    # zig-zags by 2βv|cos α| ≈ 0.9 m.
    side = [
        j
        for j in range(CFG.num_azimuths - 1)
        if np.radians(-161) < a[j] < np.radians(-152)
        and np.radians(-161) < a[j + 1] < np.radians(-152)
    ]
    wall = _alternating_shift(scan, side, int(to_bin(15.0)), int(to_bin(19.0))) * BIN
    expected = np.mean([2 * BETA * v * np.cos(a[j]) for j in side])  # receding: u < 0
    assert len(side) >= 2 and abs(expected) > 20 * BIN
    assert abs(np.mean(wall) - expected) < 0.25 * abs(expected)


# --------------------------------------------------------------------- occlusion
def test_wall_hides_a_reflector_behind_it():
    def scene(with_wall: bool):
        b = WorldBuilder(np.random.default_rng(7))
        b.add_points(np.array([[30.0, 0.0]]), 20.0)
        if with_wall:
            wall = Surface(rcs_per_m=0.3, specular=0.0)
            b.add_surface([20.0, -3.0], [20.0, 3.0], wall, facing=[0, 0])
        return first_scan(b, straight_ego(0.0))

    open_scan, hidden_scan = scene(False), scene(True)
    rows = [0, 1, CFG.num_azimuths - 1]  # azimuths within a row of straight ahead
    near = to_bin(30.0)
    seen = max(peak_bin(open_scan.power[j], near, 10)[1] for j in rows)
    hidden = max(peak_bin(hidden_scan.power[j], near, 10)[1] for j in rows)
    wall = max(peak_bin(hidden_scan.power[j], to_bin(20.0), 10)[1] for j in rows)
    floor = noise_level(hidden_scan)
    assert seen > floor + 80  # 40 dB above the noise in the open …
    assert hidden < floor + 30  # … and at most noise behind the wall
    assert wall > floor + 60  # the wall itself is seen


def test_foliage_attenuates_two_way_by_its_depth():
    from fusionodom.sim.scatterers import FOLIAGE  # noqa: F401  (documented material)

    def level(depth: float) -> float:
        b = WorldBuilder(np.random.default_rng(8))
        b.add_points(np.array([[30.0, 0.0]]), 1.0)
        if depth:
            b.add_foliage_volume(
                np.array([[20.0, -5.0], [20.0 + depth, -5.0], [20.0 + depth, 5.0], [20.0, 5.0]])
            )
        scan = first_scan(b, straight_ego(0.0))
        return max(peak_bin(scan.power[j], to_bin(30.0), 6)[1] for j in (0, CFG.num_azimuths - 1))

    clear, through = level(0.0), level(3.0)
    # 3 dB/m one way over 3 m, both ways: 18 dB = 36 counts at 2 counts/dB.
    assert (clear - through) / CFG.counts_per_db == pytest.approx(18.0, abs=1.5)


def test_vegetation_decorrelates_between_scans_but_walls_do_not():
    b = WorldBuilder(np.random.default_rng(9))
    # A bank of foliage 10–14 m ahead, its face an arc around the sensor (so its mean
    # range profile is the same on every row), made of thin convex sector pieces.
    for a0 in np.radians(np.arange(-30.0, 30.0, 2.0)):
        a1 = a0 + np.radians(2.0)
        piece = np.array(
            [
                [10 * np.cos(a0), 10 * np.sin(a0)],
                [14 * np.cos(a0), 14 * np.sin(a0)],
                [14 * np.cos(a1), 14 * np.sin(a1)],
                [10 * np.cos(a1), 10 * np.sin(a1)],
            ]
        )
        b.add_polygon_foliage(piece, Leaves(density_per_m2=25.0, rcs_m2=0.01))
    b.add_surface([-12.0, -6.0], [-12.0, 6.0], Surface(rcs_per_m=0.3, specular=0.0), facing=[0, 0])
    ego = straight_ego(0.0)
    scene = Scene(name="veg", world=b.build(), ego=ego, clutter=QUIET, duration_s=0.5)
    s0, s1 = (it.scan.power_float for it in simulate(scene, sensor=CFG, seed=10))
    a = np.angle(np.exp(1j * CFG.azimuths()))

    def corr(mask_rows, lo, hi):
        # Speckle only: remove the mean range profile (the hedge is there every scan).
        x = s0[mask_rows, lo:hi]
        y = s1[mask_rows, lo:hi]
        x = (x - x.mean(axis=0)).ravel()
        y = (y - y.mean(axis=0)).ravel()
        return float(np.corrcoef(x, y)[0, 1])

    ahead = np.abs(a) < np.radians(20)
    behind = np.abs(np.abs(a) - np.pi) < np.radians(20)
    veg = corr(ahead, int(to_bin(10.0)), int(to_bin(13.0)))
    wall = corr(behind, int(to_bin(11.0)), int(to_bin(13.5)))
    assert wall > 0.9  # a static surface and a static sensor: the same speckle
    assert veg < 0.3  # leaves move: a fresh speckle pattern every scan


# ----------------------------------------------------------- radar equation, response
def _boresight_target(r: float, rcs: float, cfg: SensorConfig):
    j = 50
    az = cfg.azimuths()[j]
    b = WorldBuilder(np.random.default_rng(11))
    b.add_points(r * np.array([[np.cos(az), np.sin(az)]]), rcs)
    return first_scan(b, straight_ego(0.0), cfg=cfg), j


def test_radar_equation_snr_at_100m_and_range_law():
    cfg = SensorConfig(artefacts=False, num_azimuths=200, num_bins=2400)  # 105 m
    out = {}
    for r in (50.0, 100.0):
        scan, j = _boresight_target(r, 1.0, cfg)
        pos, h = peak_bin(scan.power[j], r / cfg.bin_size_m - 0.5, 8)
        out[r] = (h - cfg.noise_offset_counts) / cfg.counts_per_db  # dB over mean noise
    # 1 m² at 100 m on boresight: 40 dB (±1 dB: 0.5 dB steps and range-bin scalloping).
    assert out[100.0] == pytest.approx(cfg.snr_db_1m2_at_100m, abs=1.0)
    # r⁻⁴ spreading, the receiver's r² / (r² + r_c²) compensation, 0.8 dB/km two way.
    rc = cfg.stc_corner_m

    def law(r):
        return -40 * np.log10(r) + 10 * np.log10(r * r / (r * r + rc * rc)) - 0.8 * r / 1000

    assert out[50.0] - out[100.0] == pytest.approx(law(50.0) - law(100.0), abs=1.0)


def test_range_response_width_and_sidelobes():
    cfg = SensorConfig(artefacts=False, num_azimuths=200, num_bins=1024, leakage_db=-100.0)
    scan, j = _boresight_target(20.0, 10.0, cfg)  # ~80 dB SNR
    row = scan.power[j].astype(float)
    k = int(np.argmax(row))
    db = (row - row[k]) / cfg.counts_per_db
    # Hann window over the chirp: −3 dB full width 1.44 · c / 2B = 24 cm ≈ 5.5 bins.
    above = np.flatnonzero(db[k - 20 : k + 21] >= -3.0)
    width = above[-1] - above[0] + 1
    res_bins = cfg.range_resolution_m / cfg.bin_size_m
    assert width == pytest.approx(1.44 * res_bins, abs=1.5)
    # First sidelobes −31.5 dB, 2.5 resolution cells (~9.5 bins) either side, beyond
    # the main lobe's first null at 2 cells.
    for side in (-1, 1):
        window = db[k + side * int(2.2 * res_bins) : k + side * int(3.0 * res_bins) : side]
        assert np.max(window) == pytest.approx(-31.5, abs=3.0)


def test_beam_pattern_half_power_width():
    cfg = SensorConfig(artefacts=False, num_azimuths=400, num_bins=600)  # 0.9° rows
    scan, j = _boresight_target(20.0, 1.0, cfg)
    k = int(round(20.0 / cfg.bin_size_m - 0.5))
    prof = np.array([scan.power[i, k - 6 : k + 7].max() for i in range(j - 8, j + 9)], float)
    db = (prof - prof.max()) / cfg.counts_per_db
    # Two-way pattern of a 1.8° one-way beam, smeared by the 0.9° turned during a row:
    # half power over a total of ≈ 1.6°, i.e. two rows either side are below −3 dB.
    above = np.flatnonzero(db >= -3.0)
    assert 1 <= above.size <= 3
    assert np.all(db[np.abs(np.arange(-8, 9)) >= 3] < -6.0)


def test_noise_floor_is_complex_gaussian_in_log_power():
    b = WorldBuilder(np.random.default_rng(12))
    cfg = SensorConfig(artefacts=False, num_azimuths=200, num_bins=1024, leakage_db=-100.0)
    scan = first_scan(b, straight_ego(0.0), cfg=cfg)
    q = scan.power[:, 50:].astype(float)
    # |z|² of unit-power circular Gaussian noise is exponential, X ~ Exp(1); the stored
    # value is floor(clip(offset + 2 · 10 log10 X, 0, 255)). Its mean and spread, by
    # quadrature over the exponential density:
    x = np.logspace(-9, 2, 400001)
    qx = np.floor(np.clip(cfg.noise_offset_counts + 2 * 10 * np.log10(x), 0, 255))
    dens = np.exp(-x)
    mean = np.trapezoid(qx * dens, x)
    std = np.sqrt(np.trapezoid((qx - mean) ** 2 * dens, x))
    assert q.mean() == pytest.approx(mean, abs=0.3)
    assert q.std() == pytest.approx(std, abs=0.3)
    # Neighbouring bins are correlated by the range window (as in real Navtech data).
    z = q - q.mean()
    lag1 = np.mean(z[:, 1:] * z[:, :-1]) / np.mean(z * z)
    assert 0.5 < lag1 < 0.99


def test_receiver_saturates_instead_of_wrapping():
    b = WorldBuilder(np.random.default_rng(13))
    b.add_points(np.array([[3.0, 0.0]]), 1e7)  # absurdly strong, 3 m ahead
    scan = first_scan(b, straight_ego(0.0))
    row = scan.power[0].astype(int)
    k = int(round(to_bin(3.0)))
    # Near full scale across the main lobe (soft limiting), not a value that wrapped
    # round to something small; even its −31 dB sidelobes are limited.
    assert np.all(row[k - 3 : k + 4] >= 250) and row.max() <= 255
    assert np.sum(row >= 250) > 7


# --------------------------------------------------------------------- multipath
def test_mirror_wall_ghost_appears_at_the_mirror_image():
    b = WorldBuilder(np.random.default_rng(14))
    mirror = Surface(rcs_per_m=0.05, specular=0.0, mirror=0.3)
    b.add_surface([-40.0, 10.0], [40.0, 10.0], mirror, facing=[0, 0])
    b.add_points(np.array([[20.0, 5.0]]), 30.0)
    scan = first_scan(b, straight_ego(0.0))
    image = np.array([20.0, 15.0])  # the pole mirrored across y = 10
    r_g = float(np.hypot(*image))
    az = np.arctan2(image[1], image[0])
    j = int(np.argmin(np.abs(np.angle(np.exp(1j * (scan.azimuths - az))))))
    pos, h = peak_bin(scan.power[j], to_bin(r_g), 10)
    assert abs(pos - to_bin(r_g)) < 1.0
    # Two bounces off a wall of power reflectivity 0.3: 2 · 10 log10(0.3) = −10.5 dB
    # relative to a real target there (same RCS, same range).
    ref = WorldBuilder(np.random.default_rng(14))
    ref.add_points(image[None, :], 30.0)
    scan_ref = first_scan(ref, straight_ego(0.0))
    _, h_ref = peak_bin(scan_ref.power[j], to_bin(r_g), 10)
    assert (h_ref - h) / CFG.counts_per_db == pytest.approx(-20 * np.log10(0.3), abs=1.5)
    # The ghost is only seen through its wall: none at the image without the mirror.
    plain = WorldBuilder(np.random.default_rng(14))
    plain.add_points(np.array([[20.0, 5.0]]), 30.0)
    _, h_plain = peak_bin(first_scan(plain, straight_ego(0.0)).power[j], to_bin(r_g), 10)
    assert h_plain < noise_level(scan_ref) + 30


def test_chase_car_double_bounce_ghost_at_twice_the_range():
    ego = straight_ego(8.0)
    sc, seg = car_body(np.random.default_rng(15))
    chase = Agent(
        name="chase",
        trajectory=VehicleMotion(path=ego.path, profile=ego.profile.shifted(-12.0)),
        scatterers=sc,
        segments=seg,
        radius_m=2.5,
    )
    scan = first_scan(WorldBuilder(np.random.default_rng(16)), ego, agents=[chase])
    a = np.angle(np.exp(1j * scan.azimuths))
    rows = np.argsort(np.abs(np.abs(a) - np.pi))[:4]  # looking straight back
    face = 12.0 - 2.3  # the car's front face
    direct = max(peak_bin(scan.power[j], to_bin(face), 8)[1] for j in rows)
    best = max(rows, key=lambda j: peak_bin(scan.power[j], to_bin(2 * face), 8)[1])
    pos, ghost = peak_bin(scan.power[best], to_bin(2 * face), 8)
    assert ghost > noise_level(scan) + 20
    assert abs(pos - to_bin(2 * face)) < 3.0
    # σ_ego / 4πr² below the direct return: 22 dB at 10 m (speckle of the face: ±8 dB).
    expected = -22.0 - 20 * np.log10(face / 10.0)
    assert (ghost - direct) / CFG.counts_per_db == pytest.approx(expected, abs=8.0)


def test_world_built_directly_answers_range_queries_like_brute_force():
    """A World made with its constructor indexes itself (no private fields to fill in)."""
    rng = np.random.default_rng(4)
    b = WorldBuilder(rng)
    b.add_points(rng.uniform(-300.0, 300.0, (2000, 2)), 1.0)
    for _ in range(40):
        p0 = rng.uniform(-300.0, 300.0, 2)
        b.add_segment(p0, p0 + rng.uniform(-20.0, 20.0, 2))
    from fusionodom.sim import World

    world = World(scatterers=b.scatterers(), segments=b.segments(), foliage=b.foliage())
    centre, radius = np.array([17.0, -42.0]), 120.0
    # The tile query is a superset of the disc, and returns each scatterer once.
    idx = world.query(centre, radius)
    assert np.unique(idx).size == idx.size
    d = np.hypot(*(world.scatterers.xy - centre).T)
    assert set(np.flatnonzero(d <= radius)) <= set(idx.tolist())
    assert np.all(d[idx] <= radius + 32.0 * np.sqrt(2.0))  # no tile farther than a diagonal
    # Segments: exactly those whose bounding disc meets the query disc.
    seg = world.segments
    mid = 0.5 * (seg.p0 + seg.p1)
    half = 0.5 * np.hypot(*(seg.p1 - seg.p0).T)
    expect = np.flatnonzero(np.hypot(*(mid - centre).T) <= radius + half)
    np.testing.assert_array_equal(world.segments_near(centre, radius), expect)
    assert world.leaves_near(centre, radius).size == 0  # no leaves in this world
