"""Issue 13: every fault of docs/reliability.md, reproduced, with the outcome it must have.

Each test builds the fault (a log, a file, an option) and checks what the user sees: the
exit status, the ``WARNING:`` lines and the files left behind. Small logs only.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from fusionodom.cli import main
from fusionodom.core import Estimate, invalid_estimate
from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.errors import (
    ConfigError,
    EstimatorError,
    LogFormatError,
    ScanOrderError,
)
from fusionodom.io import LogWriter, RadarConfig, RadarLog, read_odometry_csv
from fusionodom.io.log import INCOMPLETE_MARKER
from fusionodom.pipeline import Pipeline, PipelineConfig
from fusionodom.registry import register_estimator

T0 = 1_600_000_000_000_000
DT = 250_000
FAST = ["--no-progress", "--no-plots"]
# Scan matching alone, sized for the 64 x 128 test scans (the defaults are for 400 x 3600).
_CFG = Path(tempfile.mkdtemp(prefix="reliability-")) / "correlative.json"
_CFG.write_text(
    json.dumps(
        {
            "estimators": ["correlative"],
            "fuser": "none",
            "estimator_options": {"correlative": {"cart_pixels": 64, "n_angles": 180}},
        }
    )
)
CORR = ["--config", str(_CFG)]
_SMALL = PipelineConfig.from_file(_CFG)


def tiny_log(path, scan_factory, *, n=6, zero=False, gt=True, config=None, bins=None):
    """``n`` random 64 × 128 scans (or all-zero ones), 1 m forward per scan as ground truth."""
    power = np.zeros((64, 128), np.uint8) if zero else None
    bins = bins or {}
    scans = [
        scan_factory(t0=T0 + k * DT, seed=k, power=power, bins=bins.get(k, 128)) for k in range(n)
    ]
    ts = np.array([s.timestamp for s in scans])
    with LogWriter(path, config=config or RadarConfig(bin_size_m=0.25)) as w:
        for s in scans:
            w.write(s)
        if gt:
            w.write_odometry(ts[:-1], ts[1:], np.tile([1.0, 0.0, 0.0], (n - 1, 1)))
    return path, ts


def copy_log(src, dst, **config):
    shutil.copytree(src, dst)
    if config:
        p = dst / "radar_config.json"
        p.write_text(json.dumps({**json.loads(p.read_text()), **config}))
    return dst


def warnings_of(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith("WARNING: ")]


# ---------------------------------------------------------------- 1. runs that only coasted
def test_1_a_run_that_only_coasted_says_so_in_a_warning_and_in_its_outputs(
    tmp_path, scan_factory, capsys
):
    log, _ = tiny_log(tmp_path / "zero", scan_factory, zero=True)
    out = tmp_path / "out"
    args = ["run", str(log), "--out", str(out), *FAST, *CORR]
    assert main(args) == 0
    err = capsys.readouterr().err
    summary = [line for line in err.splitlines() if line.startswith("summary: ")]
    assert summary == [
        "summary: 5 frames: 0 estimated, 5 coasted, 0 bridged; 0 scans skipped; correlative "
        "invalid 5 (commonest: scan 1600000000000000 is empty after masking)"
    ]
    w = warnings_of(err)
    assert any("'correlative' gave no estimate for 5 of 5 frames (100 %)" in x for x in w)
    assert any("5 of 5 frames (100 %) coasted" in x for x in w)
    run = json.loads((out / "run.json").read_text())
    metrics = json.loads((out / "metrics.json").read_text())
    assert run["degraded"] is True and metrics["degraded"] is True
    assert metrics["degraded_reasons"] == run["health"]["reasons"] == [x[9:] for x in w]
    assert run["health"]["coasted"] == 5 and run["health"]["estimated"] == 0
    # --strict turns the degraded run into exit status 3.
    assert main([*args, "--strict", "--force"]) == 3


def test_1_a_healthy_run_has_a_summary_and_no_warning(sim_log, tmp_path, capsys):
    out = tmp_path / "out"
    assert (
        main(["run", str(sim_log), "--out", str(out), *FAST, "--strict", "--max-scans", "6"]) == 0
    )
    err = capsys.readouterr().err
    assert "summary: 5 frames: 5 estimated, 0 coasted, 0 bridged; 0 scans skipped" in err
    assert warnings_of(err) == []
    assert json.loads((out / "run.json").read_text())["degraded"] is False


def test_1_the_only_estimator_needing_modulation_is_refused_before_the_run(
    sim_log, tmp_path, capsys
):
    log = copy_log(sim_log, tmp_path / "oxford_like", chirp="none")
    out = tmp_path / "out"
    rc = main(
        ["run", str(log), "--out", str(out), *FAST, "--estimators", "doppler", "--fuser", "none"]
    )
    assert rc == 2 and not out.exists()
    assert "['doppler'] need alternating up/down chirps" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="need alternating"):
        Pipeline.from_config(estimators=("doppler",), fuser="none").run(str(log), progress=False)


def test_1_a_second_estimator_without_answers_degrades_the_fused_run(sim_log, tmp_path, capsys):
    log = copy_log(sim_log, tmp_path / "oxford_like", chirp="none")
    out = tmp_path / "out"
    # correlative + doppler, the default
    assert main(["run", str(log), "--out", str(out), *FAST, "--max-scans", "6"]) == 0
    w = warnings_of(capsys.readouterr().err)
    assert len(w) == 1 and "'doppler' gave no estimate for 5 of 5 frames" in w[0]
    assert "no up/down modulation" in w[0]


# ------------------------------------------------------------------- 2. chirp parity
def test_2_a_declared_parity_the_data_contradicts_is_named_and_refused_under_strict(
    sim_log, tmp_path, capsys
):
    log = copy_log(sim_log, tmp_path / "flipped", chirp="odd_up")  # the data is even_up
    out = tmp_path / "out"
    assert main(["run", str(log), "--out", str(out), *FAST, "--strict"]) == 3
    assert not out.exists()  # refused before the run
    w = warnings_of(capsys.readouterr().err)
    assert len(w) == 1 and "declares 'odd_up'" in w[0] and "says even_up" in w[0]
    assert main(["run", str(log), "--out", str(out), *FAST, "--max-scans", "4"]) == 0
    run = json.loads((out / "run.json").read_text())
    assert run["degraded"] is True and "chirp parity" in run["health"]["reasons"][0]
    good = copy_log(sim_log, tmp_path / "right", chirp="even_up")
    check = RadarLog(good).chirp_check
    assert check.agrees and check.detected == "even_up"


# ------------------------------------------------------------ 3. defaults and presets
def test_3_defaults_are_announced_and_presets_say_where_each_value_came_from(
    tmp_path, scan_factory, capsys
):
    log, _ = tiny_log(tmp_path / "log", scan_factory)
    (log / "radar_config.json").unlink()
    assert main(["info", str(log), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert len(info["warnings"]) == 1 and "using Navtech CTS350-X defaults" in info["warnings"][0]
    assert info["bin_size_m"] == 0.0438 and info["sources"]["bin_size_m"].startswith("default")
    assert main(["info", str(log), "--dataset", "oxford", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    # The Oxford SDK's 0.0432 m, not the CTS350-X's 0.0438 m (a 1.4 % scale error).
    assert info["bin_size_m"] == 0.0432 and info["warnings"] == []
    assert info["chirp_resolved"] == "none" and "SDK" in info["sources"]["bin_size_m"]
    # A key in radar_config.json wins over the preset, and says so.
    (log / "radar_config.json").write_text(json.dumps({"dataset": "oxford", "bin_size_m": 0.25}))
    assert main(["info", str(log), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["bin_size_m"] == 0.25 and info["encoder_size"] == 5600
    assert "overrides preset 'oxford': 0.0432" in info["sources"]["bin_size_m"]
    assert info["sources"]["encoder_size"].startswith("preset 'oxford'")
    # The run says it in one WARNING line too.
    (log / "radar_config.json").unlink()
    main(["run", str(log), "--out", str(tmp_path / "o"), *FAST, *CORR])
    w = warnings_of(capsys.readouterr().err)
    assert sum("no radar_config.json and no --dataset" in x for x in w) == 1
    # "dataset" in the pipeline config does what --dataset does.
    cfg = tmp_path / "cfg.json"
    cfg.write_text(json.dumps({"estimators": ["correlative"], "fuser": "none", "dataset": "rdd"}))
    out = tmp_path / "o2"
    assert main(["run", str(log), "--out", str(out), *FAST, "--config", str(cfg)]) == 0
    assert not any("defaults" in x for x in warnings_of(capsys.readouterr().err))
    assert json.loads((out / "run.json").read_text())["config"]["dataset"] == "rdd"


# ------------------------------------------------------------------ 4. scan shape
def test_4_an_odd_first_scan_is_skipped_not_every_good_one(tmp_path, scan_factory):
    log_dir, ts = tiny_log(tmp_path / "log", scan_factory, bins={0: 100})
    log = RadarLog(log_dir)
    assert log.shape == (64, 128)
    traj = Pipeline.from_config(_SMALL).run(log, progress=False)
    assert [i for i, _ in traj.skipped] == [0] and "64 × 100" not in traj.skipped[0][1]
    assert "64 azimuths × 100 bins" in traj.skipped[0][1]
    np.testing.assert_array_equal(traj.timestamps, ts[1:])
    assert np.all(np.isfinite(traj.estimates["correlative"]))
    # A truncated first scan neither decides the shape nor breaks the chirp detection.
    p = log.scan_path(0)
    p.write_bytes(p.read_bytes()[:60])
    (log_dir / "radar_config.json").write_text(json.dumps({"bin_size_m": 0.25}))  # chirp auto
    log = RadarLog(log_dir)
    assert log.shape == (64, 128) and log.chirp.resolved in ("none", "even_up", "odd_up")
    traj = Pipeline.from_config(_SMALL).run(log, progress=False)
    assert [i for i, _ in traj.skipped] == [0] and len(traj) == 5


# ------------------------------------------------------------ 5. atomic outputs
def test_5_force_replaces_the_whole_output_never_a_mix(tmp_path, scan_factory):
    with_gt, _ = tiny_log(tmp_path / "a", scan_factory)
    without_gt, _ = tiny_log(tmp_path / "b", scan_factory, gt=False)
    out = tmp_path / "out"
    est = CORR
    assert main(["run", str(with_gt), "--out", str(out), *FAST, *est]) == 0
    assert (out / "metrics.json").exists()
    assert main(["run", str(without_gt), "--out", str(out), *FAST, *est, "--force"]) == 0
    assert not (out / "metrics.json").exists()  # the first log's metrics are gone
    assert json.loads((out / "run.json").read_text())["log"] == str(without_gt)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b", "out"]  # no leftovers
    # An earlier run's directory (it has run.json) goes whole, whatever else it holds ...
    (out / "extra.csv").write_text("from another version\n")
    assert main(["run", str(with_gt), "--out", str(out), *FAST, *CORR, "--force"]) == 0
    assert not (out / "extra.csv").exists() and (out / "metrics.json").exists()
    # ... but a directory that is not a run's output is never replaced, even with --force.
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    assert main(["run", str(with_gt), "--out", str(mine), *FAST, *CORR, "--force"]) == 2
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]


@register_estimator("reliability-test-interrupt")
class _Interrupts:
    """Interrupts the run on its third call, as a Ctrl-C would."""

    name = "reliability-test-interrupt"

    def __init__(self) -> None:
        self.calls = 0

    def estimate(self, previous, current):
        self.calls += 1
        if self.calls == 3:
            raise KeyboardInterrupt
        return Estimate(mean=np.zeros(3), cov=np.eye(3) * 0.01, name=self.name)


def test_5_an_interrupted_run_leaves_the_previous_output_untouched(tmp_path, scan_factory):
    log, _ = tiny_log(tmp_path / "log", scan_factory)
    out = tmp_path / "out"
    assert main(["run", str(log), "--out", str(out), *FAST, *CORR]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    rc = main(
        ["run", str(log), "--out", str(out), *FAST, "--force"]
        + ["--estimators", "reliability-test-interrupt", "--fuser", "none"]
    )
    assert rc == 130
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log", "out"]  # no partial, no lock


def test_5_a_second_run_into_the_same_out_refuses_while_the_first_holds_the_lock(
    tmp_path, scan_factory, capsys
):
    log, _ = tiny_log(tmp_path / "log", scan_factory)
    out = tmp_path / "out"
    lock = tmp_path / "out.lock"
    lock.write_text(f"{os.getpid()}\n")  # a live process holds it
    assert main(["run", str(log), "--out", str(out), *FAST]) == 2
    assert "another run is writing" in capsys.readouterr().err and not out.exists()
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    lock.write_text(dead.stdout)  # left by a process that no longer exists: taken over
    assert main(["run", str(log), "--out", str(out), *FAST, *CORR]) == 0
    assert not lock.exists() and (out / "odometry.csv").exists()


def test_5_an_interrupted_simulation_is_not_a_normal_log(tmp_path, capsys):
    from fusionodom.sim.sensor import SensorConfig
    from fusionodom.sim.simulate import write_log

    def stop(done, total):
        if done == 2:
            raise KeyboardInterrupt

    small = SensorConfig(num_azimuths=32, num_bins=128, bin_size_m=0.5)
    out = tmp_path / "sim"
    with pytest.raises(KeyboardInterrupt):
        write_log(out, route="wall", duration_s=2.0, progress=stop, sensor=small)
    assert (out / INCOMPLETE_MARKER).exists()
    with pytest.raises(LogFormatError, match="incomplete log"):
        RadarLog(out)
    assert main(["info", str(out)]) == 2
    assert "interrupted" in capsys.readouterr().err
    # Written again to the end, it is a normal log.
    write_log(out, route="wall", duration_s=1.0, force=True, sensor=small)
    assert len(RadarLog(out)) == 4 and not (out / INCOMPLETE_MARKER).exists()


# --------------------------------------------------------- 6. errors before the work
def test_6_bad_out_paths_are_refused_before_the_first_scan(tmp_path, scan_factory, capsys):
    log, _ = tiny_log(tmp_path / "log", scan_factory)
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    for out, why in ((a_file, "is an existing file"), (a_file / "sub", "which is a file")):
        assert main(["run", str(log), "--out", str(out), *FAST]) == 2
        err = capsys.readouterr().err
        assert why in err and "Traceback" not in err
    if os.geteuid() != 0:  # root writes anywhere
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o500)
        assert main(["run", str(log), "--out", str(ro / "out"), *FAST]) == 2
        assert "not writable" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("row", "message"),
    [
        ("nan", "column x is not finite"),
        ("short", "fields, the header has"),
        ("text", "column y is not a number"),
    ],
)
def test_6_a_bad_ground_truth_row_is_an_error_naming_file_and_line_before_the_run(
    tmp_path, scan_factory, capsys, row, message
):
    log, _ = tiny_log(tmp_path / "log", scan_factory)
    gt = log / "gt" / "radar_odometry.csv"
    lines = gt.read_text().splitlines()
    f = lines[3].split(",")
    if row == "nan":
        f[2] = "nan"
    elif row == "short":
        f = f[:5]
    else:
        f[3] = "left"
    lines[3] = ",".join(f)
    gt.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    assert main(["run", str(log), "--out", str(out), *FAST]) == 2
    err = capsys.readouterr().err
    assert "radar_odometry.csv:4: " in err and message in err
    assert not out.exists()  # no orphan odometry.csv
    assert main(["run", str(log), "--out", str(out), *FAST, *CORR, "--skip-bad-gt"]) == 0
    w = warnings_of(capsys.readouterr().err)
    assert len(w) == 1 and "1 ground-truth rows" in w[0] and "radar_odometry.csv:4" in w[0]
    assert json.loads((out / "metrics.json").read_text())["matched_frames"] == 4


# -------------------------------------------------------------------- 7. smaller ones
def test_7_ground_truth_with_a_byte_order_mark(tmp_path, scan_factory):
    log, ts = tiny_log(tmp_path / "log", scan_factory)
    gt = log / "gt" / "radar_odometry.csv"
    plain = read_odometry_csv(gt)
    gt.write_bytes(b"\xef\xbb\xbf" + gt.read_bytes())
    bom = read_odometry_csv(gt)
    np.testing.assert_array_equal(bom.poses, plain.poses)
    np.testing.assert_array_equal(bom.source, ts[1:])


def test_7_conflicting_duplicate_ground_truth_rows(tmp_path, scan_factory):
    log, _ = tiny_log(tmp_path / "log", scan_factory)
    gt = log / "gt" / "radar_odometry.csv"
    lines = gt.read_text().splitlines()
    gt.write_text("\n".join([*lines, lines[2]]) + "\n")  # an identical repeat is harmless
    assert len(read_odometry_csv(gt)) == 5
    changed = lines[2].split(",")
    changed[2] = "1.5"
    gt.write_text("\n".join([*lines, ",".join(changed)]) + "\n")
    with pytest.raises(LogFormatError, match=r"radar_odometry.csv:7: .* different pose on line 3"):
        read_odometry_csv(gt)
    t = read_odometry_csv(gt, skip_bad=True)  # both rows of the contested pair are dropped
    assert len(t) == 4 and [line for line, _ in t.skipped_rows] == [3, 7]


def test_7_ground_truth_that_joins_nothing_names_the_columns_it_found(
    tmp_path, scan_factory, capsys
):
    log, ts = tiny_log(tmp_path / "log", scan_factory, gt=False)
    # Oxford's first two columns are not the scan names; without the radar columns
    # nothing joins.
    rows = [
        f"{s + 7},{d + 7},1.0,0.0,0.0,0.0,0.0,0.0" for d, s in zip(ts[:-1], ts[1:], strict=True)
    ]
    (log / "gt").mkdir()
    (log / "gt" / "radar_odometry.csv").write_text(
        "source_timestamp,destination_timestamp,x,y,z,roll,pitch,yaw\n" + "\n".join(rows) + "\n"
    )
    out = tmp_path / "out"
    assert main(["run", str(log), "--out", str(out), *FAST, *CORR]) == 0
    w = warnings_of(capsys.readouterr().err)
    assert len(w) == 1 and "none joins two consecutive scans" in w[0]
    assert "destination_timestamp -> source_timestamp" in w[0] and "'pitch', 'yaw']" in w[0]


def test_7_bad_options_get_errors_that_name_them(sim_log, tmp_path, capsys):
    out = str(tmp_path / "out")
    with pytest.raises(ConfigError, match=r"option accel_noise = -1 "):
        Pipeline.from_config(fuser="kalman", fuser_options={"accel_noise": -1})
    assert main(["run", str(sim_log), "--out", out, *FAST, "--estimators", ""]) == 2
    assert "at least one estimator" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="passes one estimator through"):
        PipelineConfig(estimators=("correlative", "doppler"), fuser="none")
    with pytest.raises(SystemExit) as exc:
        main(["run", str(sim_log), "--out", out, "--max-scans", "0"])
    assert exc.value.code == 2 and "--max-scans" in capsys.readouterr().err
    # One scan is not "timestamps do not match": it is one scan, without a pair to score.
    assert main(["run", str(sim_log), "--out", out, *FAST, "--max-scans", "1"]) == 0
    assert "only 1 scan: no scan pair to score" in capsys.readouterr().out


def test_7_pipeline_api_accepts_a_path_and_the_single_estimator_none_fuser(sim_log):
    pipe = Pipeline.from_config(estimators=("doppler",), fuser="none")
    assert pipe.fuser.inputs == ("doppler",)
    by_path = pipe.run(str(sim_log), progress=False, max_scans=4)
    by_log = pipe.run(RadarLog(sim_log), progress=False, max_scans=4)
    np.testing.assert_array_equal(by_path.relative, by_log.relative)
    assert by_path.relative.shape == (3, 3) and np.all(by_path.relative[:, 0] > 0.5)


def test_7_env_step_with_an_absurd_action_is_refused_and_the_episode_stays_finite(
    tmp_path, scan_factory
):
    from fusionodom.envs import InvalidActionError, RadarReplayEnv

    log, _ = tiny_log(tmp_path / "log", scan_factory)
    env = RadarReplayEnv(logs=[log])
    env.reset(options={"start": 0})
    with pytest.raises(InvalidActionError, match="exceeds"):
        env.step([1e308, 0.0, 0.0])
    rewards = []
    while True:
        _, r, term, trunc, info = env.step([0.0, 0.0, 0.0])
        rewards.append(r)
        if term or trunc:
            break
    assert np.all(np.isfinite(rewards)) and np.isfinite(info["drift_pct"])


def test_7_help_states_every_default_and_prints_no_literal_percent(capsys):
    import argparse

    from fusionodom.cli.main import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    missing = []
    for name, parser in sub.choices.items():
        for a in parser._actions:
            flag = a.nargs == 0  # store_true / help / count
            if flag or not a.option_strings or a.required:
                continue
            if "default" not in (a.help or ""):
                missing.append(f"{name} {a.option_strings[0]}")
        with pytest.raises(SystemExit):
            main([name, "--help"])
        assert "%%" not in capsys.readouterr().out, name
    assert missing == []


def test_7_demo_does_not_overwrite_without_force(tmp_path, scan_factory, capsys):
    log, _ = tiny_log(tmp_path / "log", scan_factory, n=3)
    out = tmp_path / "demo"
    args = ["demo", "--log", str(log), "--out", str(out), "--no-progress"]
    assert main(args) == 0
    assert main(args) == 2 and "--force" in capsys.readouterr().err
    assert main([*args, "--force"]) == 0


# ------------------------------------------------ issue 15.3: one time-order rule
def test_non_increasing_timestamps_are_one_error_everywhere(tmp_path, scan_factory):
    import fusionodom

    a = scan_factory(t0=T0)
    b = scan_factory(t0=T0 + DT, seed=1)
    pipe = Pipeline.from_config(_SMALL)
    pipe.step(b)
    with pytest.raises(ScanOrderError, match="not later than the previous scan"):
        pipe.step(a)
    with pytest.raises(ScanOrderError, match="dt = 0"):
        fusionodom.create_fuser("kalman").update({}, 0.0)
    with pytest.raises(ScanOrderError, match="dt = -1"):
        fusionodom.create_fuser("pose-graph").update({}, -1.0)
    with pytest.raises(ScanOrderError, match="estimator 'doppler'"):
        fusionodom.create_estimator("doppler").estimate(b, a)  # was an invalid estimate
    # Callers written against the old behaviours still catch it.
    assert issubclass(ScanOrderError, ConfigError) and issubclass(ScanOrderError, EstimatorError)
    with pytest.raises(fusionodom.EstimateError, match="positive definite"):
        Estimate(mean=np.zeros(3), cov=np.zeros((3, 3)), name="broken")


def test_running_a_log_changes_nothing_on_it(tmp_path, scan_factory):
    log_dir, _ = tiny_log(tmp_path / "log", scan_factory)
    p = RadarLog(log_dir).scan_path(2)
    p.write_bytes(p.read_bytes()[:50])
    log = RadarLog(log_dir)

    class Oracle:
        name = "oracle"

        def estimate(self, previous, current):
            if previous is None:
                return invalid_estimate(self.name, "first")
            return Estimate(
                mean=[1.0, 0, 0], cov=np.diag([1e-2, 1e-2, UNOBSERVED_VARIANCE]), name=self.name
            )

    pipe = Pipeline(estimators={"oracle": Oracle()}, fuser=fusionodom_none("oracle"))
    traj = pipe.run(log, progress=False)
    again = pipe.run(log, progress=False)
    assert log.skipped == [] and [i for i, _ in traj.skipped] == [2]
    np.testing.assert_array_equal(traj.relative, again.relative)
    assert traj.bridged.tolist() == [False, True, False, False, False]


def fusionodom_none(source):
    import fusionodom

    return fusionodom.create_fuser("none", source=source)


# ------------------------------------------------------ evaluate on a partial estimate
def test_evaluate_scores_a_partial_estimate_and_says_how_much_it_matched(tmp_path, capsys):
    from fusionodom.io import write_odometry_csv

    ts = T0 + DT * np.arange(11)
    rel = np.stack([np.full(10, 1.0), np.zeros(10), np.full(10, 0.01)], 1)
    write_odometry_csv(tmp_path / "gt.csv", ts[:-1], ts[1:], rel)
    est = rel.copy()
    est[:, 0] *= 1.02  # 2 % too long
    keep = np.r_[0:3, 5:10]  # a gap: pairs 3 and 4 are missing from the estimate
    write_odometry_csv(tmp_path / "est.csv", ts[:-1][keep], ts[1:][keep], est[keep])
    args = ["evaluate", "--gt", str(tmp_path / "gt.csv"), "--est", str(tmp_path / "est.csv")]
    assert main([*args, "--json"]) == 0
    m = json.loads(capsys.readouterr().out)
    assert (m["matched_frames"], m["ground_truth_frames"], m["scored_frames"]) == (8, 10, 5)
    assert m["frames"] == 5 and "longest" in m["note"]
    # Pure scale error on a gently curving path: 2 % translational error (closed form
    # for a constant-curvature path; the segments' chords are slightly shorter).
    assert m["translation_error_pct"] == pytest.approx(2.0, rel=1e-2)
