"""Named routes: logs in the real layout, determinism, bad input, and route character."""

from __future__ import annotations

import hashlib
import json
import os

import numpy as np
import pytest

from fusionodom.cli.main import main as cli_main
from fusionodom.errors import ConfigError, OutputExistsError, SimulationError
from fusionodom.io import RadarLog
from fusionodom.radar import CartesianGeometry, detect_chirp, polar_to_cartesian
from fusionodom.radar.zigzag import neighbour_shifts
from fusionodom.sim import (
    RouteOptions,
    SensorConfig,
    build_route,
    route_names,
    simulate_route,
    write_log,
)

TINY = SensorConfig(num_azimuths=64, num_bins=256, bin_size_m=0.4)


def digest(path) -> dict[str, str]:
    out = {}
    for root, _, files in os.walk(path):
        for f in files:
            p = os.path.join(root, f)
            out[os.path.relpath(p, path)] = hashlib.sha256(open(p, "rb").read()).hexdigest()
    return out


@pytest.mark.parametrize("route", ["wall", "tunnel", "campus", "mixed"])
def test_every_route_writes_a_log_the_reader_and_info_load(route, tmp_path, capsys):
    out = tmp_path / route
    summary = write_log(out, route=route, duration_s=1.5, seed=2, sensor=TINY)
    assert summary.scans == 6
    log = RadarLog(out)  # no special case for simulated data
    assert len(log) == 6 and log.gt_count == 5 and log.velocity is not None
    assert log.chirp.resolved == "even_up"
    for i, scan in log.scans(skip_corrupt=False):
        assert scan.power.shape == (64, 256) and scan.has_doppler
        assert scan.bin_size_m == 0.4 and scan.doppler_beta_s == 0.049
        assert np.all(np.diff(scan.timestamps) > 0)
        assert scan.timestamp == int(log.timestamps[i])
    assert cli_main(["info", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["scans"] == 6 and info["azimuths"] == 64 and info["bins"] == 256
    assert info["gt_pairs"] == 5 and info["has_velocity_gt"] and info["chirp_resolved"] == "even_up"


def test_same_seed_gives_a_bit_identical_log_and_another_seed_does_not(tmp_path):
    a = write_log(tmp_path / "a", route="mixed", duration_s=2.0, seed=11, sensor=TINY)
    b = write_log(tmp_path / "b", route="mixed", duration_s=2.0, seed=11, sensor=TINY)
    c = write_log(tmp_path / "c", route="mixed", duration_s=2.0, seed=12, sensor=TINY)
    da, db, dc = digest(a.path), digest(b.path), digest(c.path)
    assert da == db and len(da) == 8 + 4  # 8 scans, timestamps, config, two gt files
    assert any(da[k] != dc[k] for k in da if k.startswith("radar/"))
    # In memory too: the same scans as on disk.
    mem = [it.scan.power for it in simulate_route("mixed", duration_s=2.0, seed=11, sensor=TINY)]
    log = RadarLog(a.path)
    for i, p in enumerate(mem):
        assert np.array_equal(p, log[i].power)


def test_starting_at_a_later_scan_gives_the_same_scans():
    from fusionodom.sim import build_route, simulate

    scene = build_route("campus", duration_s=2.0, seed=5)
    full = list(simulate(scene, sensor=TINY, seed=5))
    tail = list(simulate(scene, sensor=TINY, seed=5, first_scan=5))
    assert len(tail) == 3
    for a, b in zip(full[5:], tail, strict=True):
        assert np.array_equal(a.scan.power, b.scan.power)
        np.testing.assert_allclose(a.truth.relative, b.truth.relative, atol=1e-12)


def test_in_memory_generation_touches_no_disk(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    items = list(simulate_route("wall", duration_s=1.0, seed=0, sensor=TINY))
    assert len(items) == 4 and all(it.scan.source is None for it in items)
    assert list(tmp_path.iterdir()) == []
    scan, truth = items[1]  # (RadarScan, ground truth) pairs
    assert scan is items[1].scan and truth.index == 1 and truth.relative is not None


def test_byte10_chirp_flag_mode_and_odd_parity(tmp_path):
    cfg = SensorConfig(
        num_azimuths=64, num_bins=256, bin_size_m=0.4, chirp="odd_up", byte10="chirp"
    )
    write_log(tmp_path / "l", route="wall", duration_s=1.0, seed=0, sensor=cfg)
    conf = json.loads((tmp_path / "l" / "radar_config.json").read_text())
    assert conf["chirp"] == "byte10" and conf["doppler_beta_s"] == 0.049
    scan = RadarLog(tmp_path / "l")[0]
    assert np.array_equal(scan.flags, np.where(np.arange(64) % 2 == 1, 255, 0))
    assert np.array_equal(scan.chirp, np.where(np.arange(64) % 2 == 1, 1, -1))


# ------------------------------------------------------------------ bad input
def test_unknown_route_lists_the_valid_names(tmp_path):
    with pytest.raises(ConfigError) as err:
        write_log(tmp_path / "x", route="motorway", duration_s=2.0)
    for name in route_names():
        assert name in str(err.value)
    assert not (tmp_path / "x").exists()
    with pytest.raises(ConfigError):
        build_route("motorway", duration_s=2.0)


@pytest.mark.parametrize("duration", [0.0, -3.0, float("nan"), 0.1])
def test_bad_durations_are_rejected_before_anything_is_written(tmp_path, duration):
    with pytest.raises(SimulationError):
        write_log(tmp_path / "x", route="wall", duration_s=duration, sensor=TINY)
    assert not (tmp_path / "x").exists()
    with pytest.raises(SimulationError):
        list(simulate_route("wall", duration_s=duration, sensor=TINY))


@pytest.mark.parametrize("seed", [-1, 1.5, "3"])
def test_bad_seeds_are_rejected_before_anything_is_written(tmp_path, seed):
    # numpy raises a bare ValueError for a negative seed deep inside the world builder.
    with pytest.raises(SimulationError, match="seed"):
        write_log(tmp_path / "x", route="wall", duration_s=1.0, seed=seed, sensor=TINY)
    assert not (tmp_path / "x").exists()
    with pytest.raises(SimulationError, match="seed"):
        build_route("wall", duration_s=1.0, seed=seed)
    assert (
        cli_main(
            [
                "simulate",
                "--route",
                "wall",
                "--duration",
                "1",
                "--seed",
                "-1",
                "--out",
                str(tmp_path / "y"),
            ]
        )
        == 2
    )


def test_existing_log_is_not_overwritten_without_force(tmp_path):
    out = tmp_path / "log"
    write_log(out, route="wall", duration_s=1.0, seed=1, sensor=TINY)
    (out / "notes.txt").write_text("mine")
    before = digest(out)
    mtimes = {p: os.stat(out / p).st_mtime_ns for p in before}
    with pytest.raises(OutputExistsError):
        write_log(out, route="tunnel", duration_s=1.0, seed=2, sensor=TINY)
    assert digest(out) == before
    assert {p: os.stat(out / p).st_mtime_ns for p in before} == mtimes
    write_log(out, route="tunnel", duration_s=1.5, seed=2, sensor=TINY, force=True)
    assert len(RadarLog(out)) == 6
    assert (out / "notes.txt").read_text() == "mine"  # only the log's own entries replaced


def test_bad_sensor_options_raise_config_errors():
    for kwargs in (
        {"num_azimuths": 65},
        {"num_bins": 4},
        {"bin_size_m": -1.0},
        {"chirp": "up"},
        {"byte10": "x"},
        {"doppler_beta_s": float("inf")},
    ):
        with pytest.raises(ConfigError):
            SensorConfig(**kwargs)
    with pytest.raises(ConfigError):
        RouteOptions(chase_gap_m=1.0)


# ------------------------------------------------------------------ route character
def test_routes_have_their_sections_chase_car_and_speeds():
    mixed = build_route("mixed", duration_s=90.0, seed=4)
    kinds = [k for _, k in mixed.sections]
    assert kinds == ["campus", "link", "tunnel", "link", "wall"]
    t = np.arange(0.0, 90.0, 0.25)
    s = mixed.ego.profile.s_at(t)
    starts = {k: a for a, k in mixed.sections}
    assert s[-1] > starts["wall"]  # all of it is driven within 90 s
    for route in route_names():
        scene = build_route(route, duration_s=20.0, seed=1)
        chase = [a for a in scene.agents if a.name == "chase"]
        assert len(chase) == 1
        tt = np.linspace(0.0, 20.0, 41)
        np.testing.assert_allclose(
            chase[0].trajectory.body_velocity(tt)[:, 0],
            scene.ego.body_velocity(tt)[:, 0],
            atol=1e-9,
        )
    wall = build_route("wall", duration_s=30.0, seed=1)
    v = wall.ego.body_velocity(np.linspace(0.0, 30.0, 301))[:, 0]
    assert np.all(v[:20] == 0.0)  # 2 s standing still
    assert np.max(v) == pytest.approx(4.4704)  # 10 mph
    tunnel = build_route("tunnel", duration_s=90.0, seed=1)
    vt = tunnel.ego.body_velocity(np.linspace(0.0, 90.0, 901))[:, 0]
    assert np.ptp(vt) > 4.0  # the speed varies inside the tunnel
    assert len(tunnel.world.scatterers) == 0  # no fixed point features: foliage only
    assert len(tunnel.world.leaves) > 0


def _along_track_contrast(items, geometry):
    """How much better scan k matches scan k−1 at the best forward shift than at others."""
    out = []
    for k in range(1, len(items)):
        a = polar_to_cartesian(items[k - 1].scan.power_float, items[k - 1].scan, geometry)
        b = polar_to_cartesian(items[k].scan.power_float, items[k].scan, geometry)
        a, b = a - a.mean(), b - b.mean()
        tx = items[k].truth.relative[0]
        scores = []
        for sh in range(-20, 21):
            bb = np.roll(b, -sh, axis=0)
            scores.append(
                np.sum(a[25:-25] * bb[25:-25])
                / np.sqrt(np.sum(a[25:-25] ** 2) * np.sum(bb[25:-25] ** 2))
            )
        scores = np.array(scores)
        best = np.argmax(scores)
        out.append((scores[best] - np.median(scores), abs((best - 20) * geometry.resolution - tx)))
    return np.array(out)


def _zigzag_speed(scan) -> float:
    """Forward speed from the alternating neighbour shifts: g_i = −2β v cos α_i.

    Uses the foundation's NCC shift measurement (fusionodom.radar.zigzag), pairs with
    a clear correlation peak, and the median of g / (−2β cos α).
    """
    sc = scan.with_chirp(np.zeros(scan.num_azimuths, np.int8))
    sh, pk = neighbour_shifts(sc, min_range_m=2.0)
    i = np.arange(sh.size)
    g = sh * np.where(i % 2 == 0, 1.0, -1.0)
    c = np.cos(0.5 * (sc.azimuths[:-1] + sc.azimuths[1:]))
    good = (pk > 0.5) & (np.abs(c) > 0.3)
    assert good.sum() > 100
    return float(np.median(g[good] / c[good]) / (-2 * scan.doppler_beta_s))


def test_tunnel_is_ambiguous_along_track_while_campus_is_not_and_both_zigzag():
    cfg = SensorConfig(num_azimuths=400, num_bins=1000, bin_size_m=0.0876)  # 88 m
    g = CartesianGeometry(size=300, resolution=0.4)
    res = {}
    for route in ("tunnel", "campus"):
        items = list(simulate_route(route, duration_s=2.5, seed=7, sensor=cfg))
        res[route] = _along_track_contrast(items, g)
        for it in items[2::3]:
            det = detect_chirp(it.scan.with_chirp(np.zeros(400, np.int8)))
            assert det.convention == "even_up"  # a clear zig-zag (forward driving)
            assert _zigzag_speed(it.scan) == pytest.approx(it.truth.velocity[0], rel=0.12)
    # Campus: a sharp correlation peak at the true forward shift (±0.4 m).
    assert np.all(res["campus"][:, 0] > 0.2) and np.all(res["campus"][:, 1] <= 0.41)
    # Tunnel: the correlation hardly changes with the shift (no along-track structure).
    assert np.all(res["tunnel"][:, 0] < 0.08)
