import json
import shutil

import numpy as np
import pytest

from fusionodom.errors import LogFormatError, OutputExistsError
from fusionodom.geometry import integrate
from fusionodom.io import LogWriter, RadarConfig, RadarLog, read_odometry_csv


def _write_log(path, scan_factory, n=5, gt=True, **cfg):
    config = RadarConfig(bin_size_m=0.25, chirp=cfg.pop("chirp", "even_up"), **cfg)
    rel = np.array([[1.0 + 0.1 * k, 0.05 * k, 0.01 * k] for k in range(n - 1)])
    scans = [scan_factory(t0=1_600_000_000_000_000 + k * 250_000, seed=k) for k in range(n)]
    with LogWriter(path, config=config) as w:
        for s in scans:
            w.write(s)
        ts = np.array([s.timestamp for s in scans])
        if gt:
            w.write_odometry(ts[:-1], ts[1:], rel)
    return scans, rel


def test_written_log_reads_back(tmp_path, scan_factory):
    scans, rel = _write_log(tmp_path / "log", scan_factory)
    log = RadarLog(tmp_path / "log")
    assert len(log) == 5 and log.config.bin_size_m == 0.25
    for orig, back in zip(scans, log, strict=True):
        np.testing.assert_array_equal(orig.power, back.power)
        np.testing.assert_array_equal(orig.timestamps, back.timestamps)
        np.testing.assert_allclose(orig.azimuths, back.azimuths)
        np.testing.assert_array_equal(back.chirp[:4], [1, -1, 1, -1])
    assert log.gt_relative(0) is None
    for k in range(1, 5):
        np.testing.assert_allclose(log.gt_relative(k), rel[k - 1])
    assert log.gt_count == 4


def test_ground_truth_joins_on_radar_columns(tmp_path, scan_factory):
    """Real Oxford files: the first two columns are not the scan names."""
    scans, rel = _write_log(tmp_path / "log", scan_factory, gt=False)
    ts = [s.timestamp for s in scans]
    lines = [
        "source_timestamp,destination_timestamp,x,y,z,roll,pitch,yaw,"
        "source_radar_timestamp,destination_radar_timestamp"
    ]
    for k in range(1, 5):
        x, y, yaw = rel[k - 1]
        lines.append(f"{ts[k] + 7},{ts[k - 1] + 3},{x},{y},0,0,0,{yaw},{ts[k]},{ts[k - 1]}")
    (tmp_path / "log" / "gt").mkdir()
    (tmp_path / "log" / "gt" / "radar_odometry.csv").write_text("\n".join(lines) + "\n")
    log = RadarLog(tmp_path / "log")
    np.testing.assert_allclose(log.gt_relative(2), rel[1])


def test_partial_ground_truth_is_reported_not_invented(tmp_path, scan_factory):
    scans, rel = _write_log(tmp_path / "log", scan_factory, gt=False)
    ts = np.array([s.timestamp for s in scans])
    (tmp_path / "log" / "gt").mkdir()
    with open(tmp_path / "log" / "gt" / "radar_odometry.csv", "w") as fh:
        fh.write("source_timestamp,destination_timestamp,x,y,z,roll,pitch,yaw\n")
        fh.write(f"{ts[2]},{ts[1]},1,0,0,0,0,0\n")
    log = RadarLog(tmp_path / "log")
    assert log.gt_count == 1
    assert log.gt_relative(1) is None and log.gt_relative(3) is None
    np.testing.assert_allclose(log.gt_relative(2), [1, 0, 0])


def test_gt_missing_columns(tmp_path, scan_factory):
    _write_log(tmp_path / "log", scan_factory, gt=False)
    (tmp_path / "log" / "gt").mkdir()
    (tmp_path / "log" / "gt" / "radar_odometry.csv").write_text("source_timestamp,x,y\n1,2,3\n")
    with pytest.raises(LogFormatError, match="missing columns"):
        _ = RadarLog(tmp_path / "log").odometry


def test_gt_written_integrates(tmp_path, scan_factory):
    _, rel = _write_log(tmp_path / "log", scan_factory)
    t = read_odometry_csv(tmp_path / "log" / "gt" / "radar_odometry.csv")
    np.testing.assert_allclose(integrate(t.poses), integrate(rel), atol=1e-12)


def test_non_monotonic_timestamps(tmp_path, scan_factory):
    _write_log(tmp_path / "log", scan_factory)
    f = tmp_path / "log" / "radar.timestamps"
    lines = f.read_text().splitlines()
    lines[1], lines[2] = lines[2], lines[1]
    f.write_text("\n".join(lines) + "\n")
    with pytest.raises(LogFormatError, match="radar.timestamps:3: timestamps must increase"):
        RadarLog(tmp_path / "log")


def test_invalid_listed_scans_skipped(tmp_path, scan_factory):
    _write_log(tmp_path / "log", scan_factory)
    f = tmp_path / "log" / "radar.timestamps"
    lines = f.read_text().splitlines()
    lines[1] = lines[1].split()[0] + " 0"
    f.write_text("\n".join(lines) + "\n")
    log = RadarLog(tmp_path / "log")
    assert len(log) == 4 and log.invalid_listed == 1


def test_corrupt_and_mismatched_scans(tmp_path, scan_factory):
    scans, _ = _write_log(tmp_path / "log", scan_factory)
    log = RadarLog(tmp_path / "log")
    p = log.scan_path(2)
    p.write_bytes(p.read_bytes()[:100])
    wide = scan_factory(bins=64, t0=scans[3].timestamp)
    from fusionodom.io import rows_of_scan, write_polar_png

    write_polar_png(log.scan_path(3), rows_of_scan(wide))
    log = RadarLog(tmp_path / "log")
    with pytest.raises(LogFormatError, match=str(p.name)):
        log[2]
    got = [i for i, _ in log.scans()]
    assert got == [0, 1, 4]
    assert [i for i, _ in log.skipped] == [2, 3]
    assert "64 azimuths × 64 bins" in log.skipped[1][1] and "64 × 128" in log.skipped[1][1]


def test_missing_listed_file(tmp_path, scan_factory):
    _write_log(tmp_path / "log", scan_factory)
    log = RadarLog(tmp_path / "log")
    log.scan_path(1).unlink()
    with pytest.raises(LogFormatError, match="missing"):
        log[1]


def test_not_a_log(tmp_path):
    # A path that does not exist says so (it used to say "not a directory").
    with pytest.raises(LogFormatError, match="nothing: does not exist"):
        RadarLog(tmp_path / "nothing")
    (tmp_path / "file").write_text("x")
    with pytest.raises(LogFormatError, match="file: not a directory"):
        RadarLog(tmp_path / "file")
    (tmp_path / "empty").mkdir()
    with pytest.raises(LogFormatError, match="not a radar log"):
        RadarLog(tmp_path / "empty")


def test_bad_config(tmp_path, scan_factory):
    _write_log(tmp_path / "log", scan_factory)
    cfg = tmp_path / "log" / "radar_config.json"
    cfg.write_text(json.dumps({"bin_size_m": 0.04, "chirp": "sideways"}))
    with pytest.raises(LogFormatError, match="chirp must be one of"):
        RadarLog(tmp_path / "log")
    cfg.write_text(json.dumps({"bin_size": 0.04}))
    with pytest.raises(LogFormatError, match="unknown keys"):
        RadarLog(tmp_path / "log")
    cfg.write_text("{not json")
    with pytest.raises(LogFormatError, match="not valid JSON"):
        RadarLog(tmp_path / "log")
    cfg.unlink()
    log = RadarLog(tmp_path / "log")
    assert log.config.bin_size_m == 0.0438 and log.config.chirp == "auto"


def test_writer_refuses_to_overwrite(tmp_path, scan_factory):
    _write_log(tmp_path / "log", scan_factory)
    keep = tmp_path / "log" / "notes.txt"
    keep.write_text("mine")
    with pytest.raises(OutputExistsError, match="force"):
        LogWriter(tmp_path / "log", config=RadarConfig())
    assert len(RadarLog(tmp_path / "log")) == 5
    with LogWriter(tmp_path / "log", config=RadarConfig(), force=True) as w:
        w.write(scan_factory())
    assert len(RadarLog(tmp_path / "log")) == 1
    assert keep.read_text() == "mine"


def test_lazy_iteration_holds_one_scan(tmp_path, scan_factory):
    import gc
    import weakref

    _write_log(tmp_path / "log", scan_factory, n=6)
    log = RadarLog(tmp_path / "log")
    refs = []
    for s in log:
        refs.append(weakref.ref(s))
        del s
        gc.collect()
    assert sum(r() is not None for r in refs) == 0


def test_copy_of_boreas_log_without_config_autodetects_byte10(tmp_path, boreas_log_dir):
    d = tmp_path / "b"
    shutil.copytree(boreas_log_dir, d)
    (d / "radar_config.json").unlink()
    log = RadarLog(d)
    assert log.chirp.resolved == "byte10"
    s = log[0]
    assert (s.chirp > 0).sum() == 200 and np.all(s.chirp[1::2] == 1)
