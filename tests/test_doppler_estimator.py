"""``doppler`` on synthetic zig-zag scans with known motion, and on the real Boreas scan."""

from __future__ import annotations

import numpy as np
import pytest
from synthetic_radar import Scene, render_scan, rich_scene

import fusionodom
from fusionodom.core import gaussian_grid
from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.estimators.doppler import (
    DopplerConfig,
    DopplerEstimator,
    RadialSettings,
    VelocityFit,
    integrate_interval,
    neighbour_pairs,
    radial_velocities,
    scan_velocity,
)
from fusionodom.io import LogWriter, RadarConfig, RadarLog
from fusionodom.radar.zigzag import denoise_profiles

T0 = 1_700_000_000_000_000
KW = dict(bins=1000, bin_size=0.0438, distort=True)


def scene(seed):
    return rich_scene(seed, radius=42.0, n_points=300)


def car(centre, velocity, seed=0, n=40):
    rng = np.random.default_rng(seed)
    pts = np.asarray(centre, float) + rng.uniform([-2.25, -0.9], [2.25, 0.9], (n, 2))
    return Scene(pts, np.full(n, 1.0), np.tile(np.asarray(velocity, float), (n, 1)))


def test_neighbour_pairs_follow_the_chirp_array():
    s = render_scan(scene(0), (0, 0, 0), chirp="even_up", bins=64, azimuths=16)
    up, down = neighbour_pairs(s)
    assert up.size == 15  # every neighbouring pair of opposite modulation
    assert np.all(s.chirp[up] == 1) and np.all(s.chirp[down] == -1)
    assert np.all(np.abs(up - down) == 1)
    # An irregular pattern (byte 10 repeats a flag): the same-chirp pair is skipped.
    ch = s.chirp.copy()
    ch[5] = ch[4]
    up2, down2 = neighbour_pairs(s.with_chirp(ch))
    pairs = set(np.minimum(up2, down2).tolist())  # first row of each pair
    assert 4 not in pairs and 5 not in pairs and {3, 6} <= pairs and up2.size == 13
    # No modulation: no pairs.
    assert neighbour_pairs(s.with_chirp(np.zeros(16, np.int8)))[0].size == 0


def test_radial_velocity_sign_and_projection():
    v = np.array([10.0, 0.0])
    s = render_scan(scene(1), (0, 0, 0), body_velocity=v, chirp="odd_up", **KW)
    m = radial_velocities(s, DopplerConfig().radial)
    assert m.count > 200
    pred = v[0] * np.cos(m.azimuth)  # closing ahead (u > 0), opening behind
    assert np.median(np.abs(m.u - pred)) < 0.1
    assert np.mean(m.u[np.cos(m.azimuth) > 0.5]) > 5.0


def test_velocity_2_to_20_m_s_with_lateral_components():
    rng = np.random.default_rng(3)
    errs = []
    for k, conv in enumerate(["even_up", "odd_up"] * 4):
        v = np.array([rng.uniform(2, 20), rng.uniform(-2, 2)])
        s = render_scan(scene(10 + k), (0, 0, 0), body_velocity=v, chirp=conv, seed=k, **KW)
        fit = scan_velocity(s, DopplerConfig())
        assert fit.valid, fit.reason
        errs.append(fit.v - v)
    rms = np.sqrt(np.mean(np.square(errs), axis=0))
    assert rms[0] < 0.05 and rms[1] < 0.05, rms


def test_moving_distractors_do_not_bias_the_velocity():
    v = np.array([12.0, 0.4])
    base = scene(20)
    chase = base + car((-12.0, 0.0), v, 1) + car((-25.0, 3.5), v, 2)  # co-moving: u ≈ 0
    oncoming = base + car((20.0, -3.5), (-12.0, 0.0), 3) + car((-15.0, -3.5), (-12.0, 0.0), 4)
    out = {}
    for name, sc in (("clean", base), ("chase", chase), ("oncoming", oncoming)):
        s = render_scan(sc, (0, 0, 0), body_velocity=v, chirp="even_up", seed=5, **KW)
        fit = scan_velocity(s, DopplerConfig())
        assert fit.valid
        out[name] = fit.v
    for name in ("chase", "oncoming"):
        assert np.abs(out[name] - out["clean"]).max() < 0.1
        assert np.abs(out[name] - v).max() < 0.1


def test_boreas_fixture_is_stationary(boreas_log_dir):
    log = RadarLog(boreas_log_dir)
    s = log[0]
    assert s.has_doppler
    fit = scan_velocity(s, DopplerConfig())
    assert fit.valid, fit.reason
    assert np.hypot(*fit.v) < 0.5
    assert np.all(np.sqrt(np.diag(fit.cov)) < 0.3)


def test_no_modulation_or_no_previous_is_invalid():
    est = DopplerEstimator()
    s0 = render_scan(scene(2), (0, 0, 0), body_velocity=(5, 0), chirp="none", bins=400, t0=T0)
    s1 = render_scan(scene(2), (1, 0, 0), body_velocity=(5, 0), chirp="none", bins=400, t0=T0 + 1)
    e = est.estimate(s0, s1)
    assert not e.valid and "modulation" in e.info["reason"]
    assert not est.estimate(None, s1).valid


def fit_at(v, t_us, var=1e-4):
    return VelocityFit(
        True, np.asarray(v, float), np.eye(2) * var, float(t_us), 300, 399, 0.1, np.ones(3)
    )


def test_interval_integration_is_exact_for_linear_velocity():
    # v(t) = v0 + a (t − T0); the fits sit at the sweep mid-times.
    v0, a = np.array([10.0, 1.0]), np.array([3.0, -0.5])
    t0, t1 = 0, 260_000
    tau_p, tau_c = 125_000.0, 385_000.0
    vel = lambda t: v0 + a * (t - t0) * 1e-6  # noqa: E731
    m = integrate_interval(fit_at(vel(tau_p), tau_p), fit_at(vel(tau_c), tau_c), t0, t1)
    dt = (t1 - t0) * 1e-6
    truth = v0 * dt + 0.5 * a * dt * dt
    np.testing.assert_allclose(m.translation, truth, atol=1e-12)
    assert m.source == "both"
    # Using the current scan's velocity alone would be off by a·Δt·(τ_c − t_mid).
    only = integrate_interval(None, fit_at(vel(tau_c), tau_c), t0, t1)
    assert np.abs(only.translation - truth)[0] > 0.15
    assert only.cov[0, 0] > m.cov[0, 0]


def test_pose_over_the_interval_with_acceleration_end_to_end():
    """Scans rendered with the velocity at their own mid-sweep time; a = 4 m/s²."""
    sc = scene(30)
    a, v0 = 4.0, 8.0
    t_prev, t_cur = T0, T0 + 250_000
    mid = 0.5 * 399 * 625  # µs after the first azimuth
    vp = v0 + a * mid * 1e-6
    vc = v0 + a * (t_cur - t_prev + mid) * 1e-6
    s0 = render_scan(sc, (0, 0, 0), body_velocity=(vp, 0), chirp="even_up", t0=t_prev, seed=1, **KW)
    s1 = render_scan(sc, (2, 0, 0), body_velocity=(vc, 0), chirp="even_up", t0=t_cur, seed=2, **KW)
    e = DopplerEstimator().estimate(s0, s1)
    assert e.valid
    dt = 0.25
    truth = v0 * dt + 0.5 * a * dt * dt
    assert abs(e.mean[0] - truth) < 0.02
    assert abs(e.mean[1]) < 0.02
    assert e.info["velocity_source"] == "both"
    # θ is not observable: zero mean, unobserved variance, and said so.
    assert e.mean[2] == 0.0 and e.cov[2, 2] == UNOBSERVED_VARIANCE
    assert e.info["theta_observed"] is False and "unobserved" in e.info["theta"]
    assert e.info["vx"] == pytest.approx(vc, abs=0.05) and e.info["vx_prev"] == pytest.approx(
        vp, abs=0.05
    )


def test_grids_follow_the_fit_and_its_confidence():
    est = DopplerEstimator()
    sc = scene(31)
    s0 = render_scan(sc, (0, 0, 0), body_velocity=(10, 0.5), chirp="even_up", seed=1, t0=T0, **KW)
    s1 = render_scan(
        sc, (0, 0, 0), body_velocity=(10, 0.5), chirp="even_up", seed=2, t0=T0 + 250_000, **KW
    )
    e = est.estimate(s0, s1)
    tx, ty = e.grids["tx"], e.grids["ty"]
    assert tx.support.size == ty.support.size == 127
    assert (tx.support[0], tx.support[-1]) == (-1.0, 5.0) and (ty.support[0], ty.support[-1]) == (
        -1.0,
        1.0,
    )
    # The grid is (1 - eps) N(mean) + eps uniform: its mean is the mixture's.
    eps = e.info["grid_outlier_floor"]
    assert 0.01 <= eps <= 0.5
    for g, m in ((tx, e.mean[0]), (ty, e.mean[1])):
        expected = (1 - eps) * m + eps * g.support.mean()
        assert g.moments()[0] == pytest.approx(expected, abs=0.01)
        assert abs(g.support[np.argmax(g.logits)] - m) <= 0.5 * (g.support[1] - g.support[0])

    # A less confident fit stays flatter *after* the paper's standardisation (what the
    # softmax fuser reads): c = max softmax(z(l) / 1.2).
    def confidence(grid):
        z = (grid.logits - grid.logits.mean()) / grid.logits.std()
        return np.exp(z / 1.2).max() / np.exp(z / 1.2).sum()

    # The tx grid is the Gaussian of the fit (variance widened by half a bin's quantisation).
    half_bin2 = (0.5 * (tx.support[1] - tx.support[0])) ** 2
    ref = gaussian_grid(e.mean[0], e.cov[0, 0] + half_bin2, tx.support, outlier=eps)
    np.testing.assert_allclose(
        tx.logits - tx.logits.max(), ref.logits - ref.logits.max(), atol=1e-9
    )
    wide = gaussian_grid(e.mean[0], 0.25 + half_bin2, tx.support, outlier=eps)
    wider = gaussian_grid(e.mean[0], 1.0 + half_bin2, tx.support, outlier=eps)
    assert confidence(wider) < confidence(wide) < confidence(tx)


def test_previous_without_modulation_falls_back_to_the_current_velocity():
    sc = scene(32)
    s0 = render_scan(sc, (0, 0, 0), body_velocity=(6, 0), chirp="none", seed=1, t0=T0, **KW)
    s1 = render_scan(
        sc, (0, 0, 0), body_velocity=(6, 0), chirp="even_up", seed=2, t0=T0 + 250_000, **KW
    )
    e = DopplerEstimator().estimate(s0, s1)
    assert e.valid and e.info["velocity_source"] == "current"
    assert e.mean[0] == pytest.approx(1.5, abs=0.02)
    assert e.info["valid_prev"] is False and "modulation" in e.info["reason_prev"]


@pytest.mark.parametrize("conv", ["auto", "byte10", "odd_up"])
def test_every_chirp_convention_through_a_log(tmp_path, conv):
    v = (9.0, -0.5)
    s = render_scan(scene(33), (0, 0, 0), body_velocity=v, chirp="odd_up", seed=3, **KW)
    cfg = RadarConfig(bin_size_m=s.bin_size_m, chirp=conv)
    with LogWriter(tmp_path / "log", config=cfg) as w:
        w.write(s)
    scan = RadarLog(tmp_path / "log")[0]
    np.testing.assert_array_equal(scan.chirp, s.chirp)  # auto → odd_up, byte10 from flags
    fit = scan_velocity(scan, DopplerConfig())
    assert fit.valid and np.abs(fit.v - v).max() < 0.05


def test_velocity_is_cached_per_scan(monkeypatch):
    import fusionodom.estimators.doppler.estimator as doppler_module

    fitted = []

    def counting(scan, config):
        fitted.append(scan.timestamp)
        return scan_velocity(scan, config)

    monkeypatch.setattr(doppler_module, "scan_velocity", counting)
    est = DopplerEstimator()
    sc = scene(34)
    scans = [
        render_scan(
            sc,
            (0, 0, 0),
            body_velocity=(5, 0),
            chirp="even_up",
            t0=T0 + 250_000 * k,
            seed=k,
            bins=500,
        )
        for k in range(3)
    ]
    est.estimate(scans[0], scans[1])
    est.estimate(scans[1], scans[2])
    # Scan 1 is fitted once although both pairs use it.
    assert sorted(fitted) == [s.timestamp for s in scans]
    assert est.velocity(scans[2]) is est.velocity(scans[2])


def test_config_errors():
    with pytest.raises(fusionodom.ConfigError):
        DopplerEstimator(tx_support_m=(5.0, -1.0))
    with pytest.raises(fusionodom.ConfigError):
        DopplerEstimator(radial={"min_range_m": 50.0, "max_range_m": 10.0})


def test_radial_measurements_say_where_their_returns_are():
    # One point at a known range per azimuth (a ring of radius 25 m around the sensor):
    # each pair's energy-weighted range is that range, to within the return's width.
    az = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    ring = Scene(25.0 * np.stack([np.cos(az), np.sin(az)], 1), np.ones(az.size), np.zeros((720, 2)))
    # No motion distortion (the sensor would move 2 m during the sweep); the ±βu shifts
    # of the up and down rows (±0.4 m at 8 m/s) average out in the pair.
    kw = {**KW, "distort": False}
    s = render_scan(ring, (0, 0, 0), body_velocity=np.array([8.0, 0.0]), chirp="even_up", **kw)
    m = radial_velocities(s, DopplerConfig().radial)
    assert m.count > 100 and m.range_m.shape == m.u.shape
    np.testing.assert_allclose(m.range_m, 25.0, atol=0.5)


def test_measurements_are_attributed_to_where_the_beam_sees_the_returns():
    # Isolated point reflectors between row centres, on the Navtech log-power scale
    # (2 counts per dB): with a Gaussian two-way beam G(δ) = exp(−δ²/2σ²), the log power
    # at a point's range across rows is −(φ − α)²/2σ² + const, so σ² ∂ ln P/∂α (central
    # difference over the rows two away) is exactly φ − α. A measurement's bearing must
    # be the bearing of the point it sees, not the pair's mean azimuth (checked where
    # the rows two away still see the point: the renderer cuts the beam at 3.5σ).
    n_az, sigma_deg = 400, 1.0
    step = 2 * np.pi / n_az
    sigma = np.radians(sigma_deg)
    # The estimator's beam model (two one-way Gaussians and the row's dwell) set to σ².
    fwhm = np.degrees(2 * np.sqrt(2 * np.log(2)) * np.sqrt(2 * (sigma**2 - step**2 / 12)))
    bearings = np.radians(np.arange(12) * 30.0 + 7.3)  # 7.3°: not on a row centre
    ranges = 20.0 + 2.5 * np.arange(12)
    pts = ranges[:, None] * np.stack([np.cos(bearings), np.sin(bearings)], 1)
    sc = Scene(pts, np.full(12, 1e5), np.zeros((12, 2)))
    s = render_scan(
        sc, (0, 0, 0), body_velocity=(6.0, 0.0), chirp="even_up", bins=1000,
        bin_size=0.0438, noise=1.0, counts_per_db=2.0, azimuths=n_az, sigma_az_deg=sigma_deg,
    )  # fmt: skip
    errors = []
    for width in (fwhm, 0.0):
        m = radial_velocities(s, RadialSettings(beam_width_deg=width, counts_per_db=2.0))
        nominal = m.azimuth - m.bearing_offset_rad
        d = np.angle(np.exp(1j * (nominal[:, None] - bearings)))
        near = np.abs(d).min(1) <= 0.5 * step  # the pair's mean azimuth within half a row
        point = bearings[np.abs(d).argmin(1)]
        assert near.sum() >= 8
        err = np.abs(np.angle(np.exp(1j * (m.azimuth - point))))[near]
        errors.append(np.degrees(err))
        # The radial velocity is the point's: 6 cos φ (within the per-pair scatter).
        assert np.median(np.abs(m.u - 6.0 * np.cos(point))) < 0.1
    corrected, nominal_err = errors
    assert nominal_err.mean() > 0.15  # the mean azimuths: up to half a row off
    assert corrected.max() < 0.05, corrected.max()


def _reference_bearing_offsets(scan, settings, m):
    """The module docstring's bearing offset of each measurement of ``m``, in float64,
    one pair at a time: ``σ_b² Σ w (g_a(r) + g_b(r + s)) / (2 Σ w)`` with ``w = a(r) b(r + s)``
    over the bins where both exist, ``g`` the log-power difference of the rows two away
    per radian, and zero where a row lacks same-chirp rows two away at regular spacing."""
    lo = max(0, int(np.floor((settings.min_range_m - scan.range_offset_m) / scan.bin_size_m)))
    hi = min(scan.num_bins, int(np.ceil((settings.max_range_m - scan.range_offset_m)
                                        / scan.bin_size_m)))  # fmt: skip
    power = scan.power[:, lo:hi].astype(np.float64)
    prof = denoise_profiles(power.astype(np.float32), settings.denoise).astype(np.float64)
    az = np.unwrap(scan.azimuths.astype(np.float64))
    step = np.median(np.abs(np.diff(az)))
    s1 = np.radians(settings.beam_width_deg) / 2.354820045
    var = s1**2 / 2 + step**2 / 12
    nepers_per_count = np.log(10.0) / 10.0 / settings.counts_per_db

    def gradient(j):
        if j < 2 or j + 2 >= scan.num_azimuths:
            return None
        if scan.chirp[j - 2] != scan.chirp[j] or scan.chirp[j + 2] != scan.chirp[j]:
            return None
        span = az[j + 2] - az[j - 2]
        if abs(span - 4 * step) > 0.5 * step:
            return None
        return nepers_per_count * (power[j + 2] - power[j - 2]) / span

    up, down = neighbour_pairs(scan)
    t_pair = 0.5 * (scan.timestamps[up].astype(float) + scan.timestamps[down].astype(float))
    out, n = [], hi - lo
    for t, u in zip(m.time_us, m.u, strict=True):
        p = int(np.flatnonzero(t_pair == t)[0])
        gain = 2 * scan.doppler_beta_s + (scan.timestamps[down[p]] - scan.timestamps[up[p]]) * 1e-6
        down_vs_up = -u * gain / scan.bin_size_m  # the measured shift, bins
        i = min(up[p], down[p])
        s = int(np.round(down_vs_up if i == up[p] else -down_vs_up))  # row i + 1 vs row i
        ga, gb = gradient(i), gradient(i + 1)
        if ga is None or gb is None:
            out.append(0.0)
            continue
        r = np.arange(max(0, -s), min(n, n - s))
        w = prof[i, r] * prof[i + 1, r + s]
        out.append(var * np.sum(w * (ga[r] + gb[r + s])) / (2 * np.sum(w)))
    return np.array(out)


def test_bearing_offsets_follow_their_formula():
    # A feature-rich scene on the log-power scale with motion (shifts of both signs,
    # up to ~25 bins) and an irregular chirp labelling (rows whose rows two away have
    # the other chirp get no offset): every measurement's offset is the formula's.
    v = np.array([11.0, -2.0])
    s = render_scan(
        rich_scene(4, radius=42.0, n_points=300), (0, 0, 0), body_velocity=v, chirp="even_up",
        counts_per_db=2.0, noise=1e-3, sigma_az_deg=1.0, **KW,
    )  # fmt: skip
    ch = s.chirp.copy()
    ch[[101, 250]] = ch[[100, 249]]
    s = s.with_chirp(ch)
    settings = RadialSettings(counts_per_db=2.0)
    m = radial_velocities(s, settings)
    ref = _reference_bearing_offsets(s, settings, m)
    assert m.count > 200
    assert 0 < np.sum(ref == 0.0) < 20 and np.max(np.abs(ref)) > np.radians(0.2)
    np.testing.assert_allclose(m.bearing_offset_rad, ref, rtol=1e-4, atol=1e-6 * np.abs(ref).max())
    # ... and added to the pair's mean azimuth (rows at (i + ½) 2π/400, pairs at i 2π/400).
    rows = (m.azimuth - m.bearing_offset_rad) / (2 * np.pi / 400)
    np.testing.assert_allclose(rows, np.round(rows), atol=1e-6)
