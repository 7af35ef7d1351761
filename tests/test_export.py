"""Exported trajectories load in evo (GPL, a test-time reference only) with our path length."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fusionodom.cli import main
from fusionodom.io import write_odometry_csv
from fusionodom.pipeline import Trajectory

EVO_TRAJ = Path(sys.executable).with_name("evo_traj")
if not EVO_TRAJ.exists() and shutil.which("evo_traj"):
    EVO_TRAJ = Path(shutil.which("evo_traj"))
needs_evo = pytest.mark.skipif(not EVO_TRAJ.exists(), reason="evo (dev extra) not installed")

T0 = 1_600_000_000_123_456


def _odometry(tmp_path, n=40):
    """A drive with turns both ways and some sideslip; 40 scans at 4 Hz."""
    k = np.arange(n - 1)
    rel = np.stack([1.0 + 0.3 * np.sin(k / 5), 0.05 * np.cos(k / 3), 0.08 * np.sin(k / 7)], 1)
    ts = T0 + 250_000 * np.arange(n)
    path = tmp_path / "odometry.csv"
    write_odometry_csv(path, ts[:-1], ts[1:], rel)
    return path


def _evo_path_length(fmt: str, path: Path, home: Path) -> tuple[int, float]:
    res = subprocess.run(
        [str(EVO_TRAJ), fmt, str(path)],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "HOME": str(home), "MPLBACKEND": "Agg"},
    )
    m = re.search(r"infos:\s+(\d+) poses, ([0-9.]+)m path length", res.stdout)
    assert m, res.stdout + res.stderr
    return int(m.group(1)), float(m.group(2))


@needs_evo
@pytest.mark.parametrize("fmt", ["tum", "kitti"])
def test_exported_trajectory_has_our_path_length_in_evo(tmp_path, fmt, capsys):
    odo = _odometry(tmp_path)
    ours = Trajectory.from_csv(odo)
    out = tmp_path / f"traj.{fmt}"
    assert main(["export", str(odo), "--format", fmt, "--out", str(out)]) == 0
    poses, length = _evo_path_length(fmt, out, tmp_path)
    assert poses == len(ours) == 40
    assert length == pytest.approx(ours.path_length_m, abs=1e-3)  # evo prints 3 decimals
    # evo's own reader, at full precision: positions, headings and times are ours.
    from evo.tools import file_interface

    if fmt == "tum":
        t = file_interface.read_tum_trajectory_file(str(out))
        np.testing.assert_allclose(t.timestamps, ours.timestamps / 1e6, rtol=0, atol=1e-6)
        quat = np.asarray(t.orientations_quat_wxyz)
        yaw = 2 * np.arctan2(quat[:, 3], quat[:, 0])
    else:
        t = file_interface.read_kitti_poses_file(str(out))
        se3 = np.asarray(t.poses_se3)
        yaw = np.arctan2(se3[:, 1, 0], se3[:, 0, 0])
    assert t.path_length == pytest.approx(ours.path_length_m, rel=1e-12)
    np.testing.assert_allclose(t.positions_xyz[:, :2], ours.poses[:, :2], atol=1e-9)
    np.testing.assert_allclose(np.angle(np.exp(1j * (yaw - ours.poses[:, 2]))), 0, atol=1e-12)


def test_run_export_writes_the_same_files_as_the_export_command(sim_log, tmp_path):
    out = tmp_path / "run"
    args = [
        "run",
        str(sim_log),
        "--out",
        str(out),
        "--no-progress",
        "--no-plots",
        "--max-scans",
        "6",
    ]
    assert main([*args, "--export", "tum,kitti"]) == 0
    for fmt, name in (("tum", "trajectory_tum.txt"), ("kitti", "trajectory_kitti.txt")):
        again = tmp_path / f"again.{fmt}"
        cmd = ["export", str(out / "odometry.csv"), "--format", fmt, "--out", str(again)]
        assert main(cmd) == 0
        assert (out / name).read_text() == again.read_text()
        assert len(again.read_text().splitlines()) == 6


def test_export_refuses_gaps_and_existing_files(tmp_path, capsys):
    odo = _odometry(tmp_path, n=6)
    lines = odo.read_text().splitlines()
    odo.write_text("\n".join(lines[:3] + lines[4:]) + "\n")  # one pair missing
    out = tmp_path / "t.txt"
    assert main(["export", str(odo), "--format", "tum", "--out", str(out)]) == 2
    assert "gap" in capsys.readouterr().err and not out.exists()
    out.write_text("mine")
    odo = _odometry(tmp_path, n=6)
    assert main(["export", str(odo), "--format", "kitti", "--out", str(out)]) == 2
    assert out.read_text() == "mine"
    assert main(["export", str(odo), "--format", "kitti", "--out", str(out), "--force"]) == 0
    assert len(out.read_text().splitlines()) == 6
    assert main(["run", str(tmp_path), "--out", str(tmp_path / "o"), "--export", "ply"]) == 2
    err = capsys.readouterr().err
    assert "--export format must be one of: tum, kitti, oxford (got 'ply')" in err
