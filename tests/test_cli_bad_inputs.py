"""No subcommand prints a Python traceback for bad input: a clear error and status 2."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from fusionodom.cli import main
from fusionodom.cli.main import build_parser
from fusionodom.io import LogWriter, RadarConfig


@pytest.fixture(scope="module")
def paths(tmp_path_factory):
    from conftest import make_scan

    root = tmp_path_factory.mktemp("bad")
    a_file = root / "file.txt"
    a_file.write_text("not a log\n")
    (root / "empty").mkdir()
    binary = root / "binary.csv"
    binary.write_bytes(bytes(range(256)) * 4)
    log = root / "log"
    scans = [make_scan(t0=1_600_000_000_000_000 + k * 250_000, seed=k) for k in range(3)]
    ts = np.array([s.timestamp for s in scans])
    with LogWriter(log, config=RadarConfig(bin_size_m=0.25)) as w:
        for s in scans:
            w.write(s)
        w.write_odometry(ts[:-1], ts[1:], np.ones((2, 3)))
    bad_ts = root / "bad_ts"
    bad_ts.mkdir()
    (bad_ts / "radar").mkdir()
    (bad_ts / "radar.timestamps").write_text("12 1\n11 1\n")
    bad_cfg = root / "bad_cfg"
    bad_cfg.mkdir()
    (bad_cfg / "radar.timestamps").write_text("12 1\n")
    (bad_cfg / "radar_config.json").write_text('{"bin_size_m": "wide"}')
    gt_other = root / "other.csv"
    gt_other.write_text(
        "source_timestamp,destination_timestamp,x,y,z,roll,pitch,yaw\n5,4,1,0,0,0,0,0\n"
    )
    cfg_bad = root / "cfg.json"
    cfg_bad.write_text(
        json.dumps(
            {
                "estimators": ["correlative"],
                "fuser": "kalman",
                "fuser_options": {"accel_noise": "loud"},
            }
        )
    )
    return {
        "file": a_file,
        "empty": root / "empty",
        "missing": root / "missing",
        "log": log,
        "bad_ts": bad_ts,
        "bad_cfg": bad_cfg,
        "binary": binary,
        "gt": log / "gt" / "radar_odometry.csv",
        "gt_other": gt_other,
        "cfg_bad": cfg_bad,
        "root": root,
    }


BAD = {
    "info": [
        ["info", "{missing}"],
        ["info", "{file}"],
        ["info", "{empty}"],
        ["info", "{bad_ts}"],
        ["info", "{bad_cfg}"],
        ["info", "{log}", "--dataset", "kitti"],
    ],
    "simulate": [
        ["simulate", "--route", "moon", "--duration", "1", "--out", "{root}/s1"],
        ["simulate", "--route", "wall", "--duration", "-1", "--out", "{root}/s2"],
        ["simulate", "--route", "wall", "--duration", "soon", "--out", "{root}/s3"],
        ["simulate", "--route", "wall", "--duration", "1", "--out", "{file}"],
        ["simulate", "--route", "wall", "--duration", "1", "--out", "{log}"],
        ["simulate", "--route", "wall", "--duration", "1", "--out", "{root}/s4", "--azimuths", "3"],
        ["simulate", "--route", "wall", "--duration", "1", "--out", "{root}/s5", "--chirp", "up"],
    ],
    "make-splits": [
        ["make-splits", "--out", "{file}", "--dry-run"],
        ["make-splits", "--out", "{root}/m1", "--train-minutes", "-1", "--dry-run"],
        ["make-splits", "--out", "{root}/m2", "--log-seconds", "x"],
    ],
    "run": [
        ["run", "{missing}", "--out", "{root}/r1"],
        ["run", "{file}", "--out", "{root}/r2"],
        ["run", "{log}", "--out", "{file}"],
        ["run", "{log}", "--out", "{file}/sub"],
        ["run", "{log}", "--out", "{root}/r3", "--config", "{missing}"],
        ["run", "{log}", "--out", "{root}/r4", "--config", "{binary}"],
        ["run", "{log}", "--out", "{root}/r5", "--config", "{cfg_bad}"],
        ["run", "{log}", "--out", "{root}/r6", "--estimators", "magic"],
        ["run", "{log}", "--out", "{root}/r7", "--fuser", "magic"],
        ["run", "{log}", "--out", "{root}/r8", "--estimators", ""],
        ["run", "{log}", "--out", "{root}/r9", "--max-scans", "many"],
        ["run", "{log}", "--out", "{root}/r10", "--export", "ply"],
        ["run", "{log}", "--out", "{root}/r11", "--dataset", "kitti"],
        ["run", "{bad_cfg}", "--out", "{root}/r12"],
    ],
    "evaluate": [
        ["evaluate", "--gt", "{missing}", "--est", "{gt}"],
        ["evaluate", "--gt", "{gt}", "--est", "{binary}"],
        ["evaluate", "--gt", "{gt}", "--est", "{gt_other}"],
        ["evaluate", "--gt", "{log}", "--est", "{gt}"],
        ["evaluate", "--gt", "{gt}", "--est", "{gt}", "--catastrophic-m", "far"],
    ],
    "export": [
        ["export", "{missing}", "--format", "tum", "--out", "{root}/e1"],
        ["export", "{binary}", "--format", "tum", "--out", "{root}/e2"],
        ["export", "{gt}", "--format", "ply", "--out", "{root}/e3"],
        ["export", "{gt}", "--format", "tum", "--out", "{empty}"],
        ["export", "{gt}", "--format", "tum", "--out", "{missing}/deeper/e4"],
        ["export", "{gt}", "--format", "kitti", "--out", "{file}"],
    ],
    "benchmark": [
        ["benchmark", "--out", "{root}/b1", "--seeds", "0"],
        ["benchmark", "--out", "{root}/b2", "--workers", "none"],
        ["benchmark", "--out", "{root}/b3", "--train-minutes", "-1"],
        ["benchmark", "--out", "{root}/b4", "--logs-train", "{log}"],
        ["benchmark", "--out", "{root}/b5", "--logs-test", "{missing}", "--no-learned"],
        ["benchmark", "--out", "{file}", "--logs-test", "{log}", "--no-learned"],
    ],
    "demo": [
        ["demo", "--log", "{missing}", "--out", "{root}/d1"],
        ["demo", "--log", "{log}", "--out", "{file}"],
        ["demo", "--route", "moon", "--out", "{root}/d2"],
        ["demo", "--duration", "-5", "--out", "{root}/d3"],
    ],
}


def test_every_subcommand_is_covered():
    import argparse

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    known = set(sub.choices) - {"train", "calibrate"}  # owned and tested elsewhere
    assert known <= set(BAD)


@pytest.mark.parametrize(
    "argv", [a for cases in BAD.values() for a in cases], ids=lambda a: " ".join(a)[:60]
)
def test_bad_input_is_a_clear_error_without_traceback(paths, argv, capsys):
    args = [a.format(**paths) for a in argv]
    try:
        rc = main(args)
    except SystemExit as exc:  # argparse's own usage errors
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err and "error" in err
    assert len(err.strip().splitlines()[-1]) > 20  # says what is wrong


def test_a_real_process_prints_one_error_line(paths):
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "fusionodom",
            "run",
            str(paths["missing"]),
            "--out",
            str(paths["root"] / "p"),
        ],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.strip().endswith("does not exist; give the path of a radar log")
