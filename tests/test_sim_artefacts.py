"""The simulator's scan artefacts (fusionodom.sim.artefacts): switches, levels, fixing."""

from __future__ import annotations

import numpy as np
import pytest

from fusionodom.errors import ConfigError
from fusionodom.sim import SensorConfig, simulate_route
from fusionodom.sim.artefacts import ArtefactSettings, add_artefacts, clutter_texture_db

A, NB = 64, 400
RANGES = (np.arange(NB) + 0.5) * 0.1


def field_with(settings, seed=0, poses=None):
    f = np.zeros((A, 512), np.complex64)
    add_artefacts(
        f,
        settings=settings,
        ranges_m=RANGES,
        azimuths=(np.arange(A) + 0.5) * 2 * np.pi / A,
        row_poses=np.zeros((A, 3)) if poses is None else poses,
        range_gain=np.ones(NB),
        noise_gain=1.0,
        rng=np.random.default_rng(seed),
    )
    return np.abs(f[:, :NB]) ** 2


def only(**on):
    base = dict(interference=False, vehicle_returns=False, clutter=False)
    return ArtefactSettings(**{**base, **on})


def test_switches_and_coercion():
    assert not field_with(only()).any()
    assert SensorConfig(artefacts=False).artefacts == only()
    assert SensorConfig().artefacts == ArtefactSettings()
    cfg = SensorConfig(artefacts={"interference_db": [5, 9], "clutter": False})
    assert cfg.artefacts.interference_db == (5.0, 9.0) and not cfg.artefacts.clutter
    with pytest.raises(ConfigError):
        ArtefactSettings(interference_db=(20.0, 10.0))


def test_interference_raises_whole_rows_at_the_set_level():
    p = field_with(only(interference=True, interference_rate=6.0, interference_db=(15.0, 15.0)), 3)
    hit = p.mean(1) > 0
    assert 1 <= hit.sum() <= 20
    # Every bin of a hit row is raised (whole azimuth), by 15 dB ± the ±6 dB range drift.
    assert np.all((p[hit] > 0).mean(1) == 1.0)
    lvl = 10 * np.log10(p[hit].mean(1))
    assert np.all((lvl > 15 - 6 - 1.5) & (lvl < 15 + 6 + 1.5))


def test_vehicle_returns_are_fixed_to_the_vehicle_and_near():
    s = only(vehicle_returns=True)
    moved = np.tile([30.0, -4.0, 1.0], (A, 1))
    p1, p2 = field_with(s, 1), field_with(s, 2, poses=moved)
    assert np.array_equal(p1 > 0, p2 > 0)  # same cells wherever the vehicle is
    assert RANGES[np.flatnonzero((p1 > 0).any(0))].max() < 3.6
    assert 10 * np.log10(p1.max()) == pytest.approx(s.vehicle_db, abs=1.0)


def test_clutter_texture_is_world_fixed_with_the_set_spread():
    s = ArtefactSettings()
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-500, 500, 20000), rng.uniform(-500, 500, 20000)
    t = clutter_texture_db(x, y, s)
    assert np.std(t) == pytest.approx(s.clutter_sigma_db, rel=0.1)
    assert abs(np.median(t)) < 1.0
    np.testing.assert_array_equal(t, clutter_texture_db(x, y, s))
    # The texture moves with the world: a sensor displaced by (dx, 0) sees it shifted.
    a = clutter_texture_db(np.array([10.0]), np.array([3.0]), s)
    b = clutter_texture_db(np.array([10.0 + 0.01]), np.array([3.0]), s)
    assert abs(a - b)[0] < 0.5  # smooth at the cm scale


def test_campus_scans_gain_dense_clutter_and_keep_their_zero():
    """Denser clutter (Boreas: 20 % of 2–40 m cells 10 dB over their range's median)."""

    def frac(art):
        cfg = SensorConfig(num_azimuths=200, num_bins=1000, artefacts=art)
        scan = list(simulate_route("campus", duration_s=0.5, seed=3, sensor=cfg))[1].scan
        p = scan.power.astype(float)
        m = (scan.ranges > 2) & (scan.ranges < 40)
        return np.mean(p[:, m] > np.median(p[:, m], 0) + 20)  # 20 counts = 10 dB

    off, on = frac(False), frac(True)
    assert on > off + 0.03, (off, on)
