"""Dataset presets against their sources, and Boreas ground truth against a closed form."""

from __future__ import annotations

import json
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from fusionodom.errors import ConfigError, LogFormatError
from fusionodom.io import LogWriter, RadarConfig, RadarLog
from fusionodom.io.boreas_poses import BOREAS_POSE_COLUMNS, frame_rotation, read_boreas_radar_poses
from fusionodom.io.datasets import PRESETS, resolve_radar_config

DOCS = Path(__file__).parent.parent / "docs" / "datasets.md"


def test_sim_preset_is_what_the_simulator_writes():
    from fusionodom.sim.sensor import SensorConfig
    from fusionodom.sim.simulate import radar_config_for

    assert dict(PRESETS["sim"].values) == {
        f.name: getattr(radar_config_for(SensorConfig()), f.name) for f in fields(RadarConfig)
    }


def test_presets_hold_the_documented_facts_and_docs_list_them():
    # reference-notes.md: Oxford SDK 0.0432 m; Boreas 0.04381 m (0.0596 m before
    # 2021-09-21) and -0.31 m; RDD 0.0438 m; encoder 5600 everywhere.
    assert PRESETS["oxford"].values["bin_size_m"] == 0.0432
    assert PRESETS["oxford"].values["chirp"] == "none"
    assert PRESETS["boreas"].values["range_offset_m"] == -0.31
    assert PRESETS["rdd"].values["bin_size_m"] == 0.0438
    assert all(p.values["encoder_size"] == 5600 for p in PRESETS.values())
    text = DOCS.read_text()
    for name, preset in PRESETS.items():
        row = next(line for line in text.splitlines() if line.startswith(f"| `{name}`"))
        cells = [c.strip().split(" ")[0] for c in row.split("|")]
        for key in ("bin_size_m", "range_offset_m", "encoder_size", "doppler_beta_s"):
            assert str(preset.values[key]) in cells, (name, key, row)
        assert f"`{preset.values['chirp']}`" in cells


def test_boreas_bin_size_follows_the_log_date(tmp_path):
    (tmp_path / "radar_config.json").write_text(json.dumps({"dataset": "boreas"}))
    before = int(1_609_459_200e6)  # 2021-01-01
    after = int(1_640_995_200e6)  # 2022-01-01
    assert resolve_radar_config(tmp_path, first_timestamp_us=before).config.bin_size_m == 0.0596
    assert resolve_radar_config(tmp_path, first_timestamp_us=after).config.bin_size_m == 0.04381
    with pytest.raises(ConfigError, match=r"dataset must be one of: .*boreas.* \(got 'kitti'\)"):
        resolve_radar_config(tmp_path, dataset="kitti")


def test_frame_rotation_maps_the_heading_direction_to_forward():
    psi = 0.7
    np.testing.assert_allclose(
        frame_rotation(0.0, 0.0, psi) @ [np.cos(psi), np.sin(psi), 0.0], [1, 0, 0], atol=1e-15
    )


def _left_circle(ts_us, *, radius=20.0, speed=8.0, psi0=0.4, centre=(6.0e5, 4.9e6)):
    """Rows of radar_poses.csv for a car on a left (counter-clockwise) circle in ENU."""
    t = (np.asarray(ts_us) - ts_us[0]) / 1e6
    psi = psi0 + speed / radius * t
    e = centre[0] + radius * np.sin(psi)
    n = centre[1] - radius * np.cos(psi)
    rows = []
    for k in range(t.size):
        v = (speed * np.cos(psi[k]), speed * np.sin(psi[k]), 0.0)
        rows.append([int(ts_us[k]), e[k], n[k], 110.0, *v, 0.0, 0.0, psi[k], speed / radius, 0, 0])
    return rows


def _write_poses(path, rows, header=BOREAS_POSE_COLUMNS):
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = [",".join(header)] + [
        ",".join(str(float(v)) if not isinstance(v, int) else str(v) for v in r) for r in rows
    ]
    path.write_text("\n".join(lines) + "\n")


def test_boreas_radar_poses_become_relative_poses_in_our_convention(tmp_path, scan_factory):
    ts = 1_700_000_000_000_000 + 250_000 * np.arange(6)
    # A Boreas-layout sequence: radar/<t>.png without radar.timestamps, applanix/ poses.
    with LogWriter(tmp_path / "seq", config=RadarConfig(bin_size_m=0.25)) as w:
        for t in ts:
            w.write(scan_factory(t0=int(t)))
    (tmp_path / "seq" / "radar.timestamps").unlink()
    rows = _left_circle(ts)
    _write_poses(tmp_path / "seq" / "applanix" / "radar_poses.csv", rows[::-1])  # any order
    log = RadarLog(tmp_path / "seq")
    assert log.gt_count == 5
    # Closed form of an arc: heading change d = v dt / R; in a y-left frame the motion is
    # (R sin d, R (1 − cos d), +d); ours is y right, yaw clockwise: (R sin d, −R (1 − cos d), −d).
    d = 8.0 * 0.25 / 20.0
    expected = [20.0 * np.sin(d), -20.0 * (1 - np.cos(d)), -d]
    for i in range(1, 6):
        np.testing.assert_allclose(log.gt_relative(i), expected, atol=1e-9)


def test_boreas_poses_bad_rows(tmp_path):
    ts = 1_700_000_000_000_000 + 250_000 * np.arange(4)
    rows = _left_circle(ts)
    path = tmp_path / "applanix" / "radar_poses.csv"
    rows[2][9] = float("nan")
    _write_poses(path, rows)
    with pytest.raises(LogFormatError, match=r"radar_poses.csv:4: column heading is not finite"):
        read_boreas_radar_poses(path)
    table = read_boreas_radar_poses(path, skip_bad=True)
    assert len(table) == 2 and [line for line, _ in table.skipped_rows] == [4]
    _write_poses(path, [rows[0], rows[0]])
    with pytest.raises(LogFormatError, match="repeats line 2"):
        read_boreas_radar_poses(path)
    _write_poses(path, rows, header=BOREAS_POSE_COLUMNS[:5] + ("x",) * 8)
    with pytest.raises(LogFormatError, match="missing columns"):
        read_boreas_radar_poses(path)


def test_the_defaults_warning_guesses_the_dataset_from_the_layout(tmp_path, scan_factory):
    oxford = tmp_path / "oxford"
    with LogWriter(oxford, config=RadarConfig()) as w:
        w.write(scan_factory(azimuths=400, bins=3768))
    (oxford / "radar_config.json").unlink()
    (w_,) = RadarLog(oxford).warnings
    assert "defaults" in w_ and w_.endswith(
        "Oxford Radar RobotCar (Navtech CTS350-X): --dataset oxford?)"
    )
    boreas = tmp_path / "boreas"
    with LogWriter(boreas, config=RadarConfig()) as w:
        w.write(scan_factory())
    (boreas / "radar_config.json").unlink()
    (boreas / "applanix").mkdir()
    (boreas / "applanix" / "radar_poses.csv").write_text(",".join(BOREAS_POSE_COLUMNS) + "\n")
    assert RadarLog(boreas).warnings[0].endswith("--dataset boreas)")
