"""The run / demo commands as a new user meets them, on simulated and real logs."""

import csv
import json
import shutil

import numpy as np
import pytest

from fusionodom.cli import main
from fusionodom.io import RadarLog


@pytest.fixture(scope="module")
def small_log(sim_log):
    return sim_log  # conftest: 3 s of campus, 12 scans of 128 x 512


def _rows(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def test_run_writes_odometry_metrics_and_plots(small_log, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(small_log), "--out", str(out), "--no-progress"]) == 0
    log = RadarLog(small_log)
    rows = _rows(out / "odometry.csv")
    assert len(rows) == len(log) - 1
    assert [int(r["source_radar_timestamp"]) for r in rows] == log.timestamps[1:].tolist()
    m = json.loads((out / "metrics.json").read_text())
    assert {
        "translation_error_pct",
        "rotation_error_deg_per_km",
        "catastrophic_frames",
        "frames",
    } <= set(m)
    assert m["frames"] == len(log) - 1 and m["catastrophic_frames"] == 0
    assert (out / "trajectory.png").stat().st_size > 0
    assert (out / "forward_signal.png").stat().st_size > 0
    run = json.loads((out / "run.json").read_text())
    assert run["config"]["fuser"] == "softmax"
    # A second run refuses to overwrite, and --force allows it.
    assert main(["run", str(small_log), "--out", str(out), "--no-progress"]) == 2
    assert "--force" in capsys.readouterr().err
    # The single-estimator baseline needs no option: 'none' passes the one estimator through.
    base = ["run", str(small_log), "--out", str(out), "--no-progress", "--force", "--no-plots"]
    assert main([*base, "--estimators", "doppler", "--fuser", "none"]) == 0
    run = json.loads((out / "run.json").read_text())
    assert run["config"]["fuser_options"] == {"source": "doppler"}
    # With two estimators, 'none' used to pass a default source silently: now it is refused.
    capsys.readouterr()
    assert main([*base, "--estimators", "doppler,correlative", "--fuser", "none"]) == 2
    assert "passes one estimator through" in capsys.readouterr().err


@pytest.mark.parametrize("est", ["correlative", "doppler"])
def test_single_estimator_baselines(small_log, tmp_path, est):
    cfg = tmp_path / "cfg.json"
    cfg.write_text(
        json.dumps({"estimators": [est], "fuser": "none", "fuser_options": {"source": est}})
    )
    out = tmp_path / est
    assert (
        main(
            [
                "run",
                str(small_log),
                "--out",
                str(out),
                "--config",
                str(cfg),
                "--no-progress",
                "--no-plots",
            ]
        )
        == 0
    )
    m = json.loads((out / "metrics.json").read_text())
    assert m["frames"] == len(RadarLog(small_log)) - 1


def test_log_without_ground_truth_and_with_a_corrupt_scan(small_log, tmp_path, capsys):
    log_dir = tmp_path / "log"
    shutil.copytree(small_log, log_dir)
    shutil.rmtree(log_dir / "gt")
    log = RadarLog(log_dir)
    bad = log.scan_path(5)
    bad.write_bytes(bad.read_bytes()[:200])
    out = tmp_path / "out"
    assert main(["run", str(log_dir), "--out", str(out), "--no-progress", "--no-plots"]) == 0
    captured = capsys.readouterr()
    assert "skipped scan 5" in captured.err and "without metrics" in captured.out
    assert not (out / "metrics.json").exists()
    rows = _rows(out / "odometry.csv")
    # Every listed scan keeps its row: the corrupt one is bridged on the prior.
    assert [int(r["source_radar_timestamp"]) for r in rows] == log.timestamps[1:].tolist()
    x = np.array([float(r["x"]) for r in rows])
    assert np.all(np.isfinite(x)) and x[4] == pytest.approx(x[3], rel=0.2)


def test_run_on_the_real_boreas_scan(boreas_log_dir, tmp_path, capsys):
    out = tmp_path / "boreas"
    assert main(["run", str(boreas_log_dir), "--out", str(out), "--no-progress"]) == 0
    assert "1 scans" in capsys.readouterr().out
    assert _rows(out / "odometry.csv") == []


def test_demo_on_a_given_log(small_log, tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--log", str(small_log), "--out", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    for row in (
        "raw scan matching (Doppler-free, paper)",
        "raw scan matching (Doppler de-skew)",
        "doppler alone",
        "fused: softmax (paper)",
        "fused: kalman",
        "fused: pose-graph",
    ):
        assert row in text
    res = json.loads((out / "results.json").read_text())
    assert set(res["methods"]) >= {"fused: kalman", "fused: pose-graph"}
    assert (out / "trajectory.png").exists() and (out / "table.txt").exists()
    # The demo replaces only what it wrote itself.
    other = tmp_path / "mine"
    other.mkdir()
    (other / "notes.txt").write_text("keep")
    assert main(["demo", "--log", str(small_log), "--out", str(other), "--no-progress"]) == 2
    assert (other / "notes.txt").read_text() == "keep"


def test_every_command_explains_its_options(capsys):
    for cmd in ("info", "run", "evaluate", "demo", "simulate", "make-splits"):
        with pytest.raises(SystemExit) as exc:
            main([cmd, "--help"])
        assert exc.value.code == 0
        text = capsys.readouterr().out
        assert "usage: fusionodom " + cmd in text


@pytest.mark.parametrize("cmd", ["run", "evaluate", "demo"])
@pytest.mark.parametrize("step", ["0", "-3", "x"])
def test_bad_step_is_refused_before_any_work(cmd, step, tmp_path, capsys):
    # MetricsConfig refuses it too, but only after the whole log has been processed.
    args = {
        "run": ["run", str(tmp_path / "nolog"), "--out", str(tmp_path / "o")],
        "evaluate": ["evaluate", "--gt", "a.csv", "--est", "b.csv"],
        "demo": ["demo", "--out", str(tmp_path / "d")],
    }[cmd]
    with pytest.raises(SystemExit) as exc:
        main([*args, "--step", step])
    assert exc.value.code == 2
    assert "--step" in capsys.readouterr().err
    assert not (tmp_path / "o").exists() and not (tmp_path / "d").exists()
