"""Every example runs end to end with tiny settings (in-process, through runpy)."""

import ast
import re
from pathlib import Path

import cv2
import pytest

import fusionodom
from fusionodom.registry import ESTIMATORS

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
TINY_SENSOR = ["--azimuths", "128", "--bins", "512", "--bin-size", "0.25"]


def load(name):
    """The example's module namespace (its ``main`` takes argv)."""
    import runpy

    return runpy.run_path(str(EXAMPLES / name), run_name=f"example_{Path(name).stem}")


@pytest.fixture(scope="module")
def sim_log(tmp_path_factory):
    from fusionodom.sim import SensorConfig, write_log

    path = tmp_path_factory.mktemp("sim") / "log"
    write_log(path, route="campus", duration_s=2.0, seed=3,
              sensor=SensorConfig(num_azimuths=128, num_bins=512, bin_size_m=0.25))
    return path


def _rows(text, names):
    """Numeric columns of the table rows that start with one of ``names``."""
    out = {}
    for line in text.splitlines():
        for n in names:
            if line.startswith(n + " "):
                out[n] = [float(v) for v in re.findall(r"-?\d+\.\d+|-?\d+", line[len(n):])]
    return out


@pytest.mark.parametrize("source", ["fixture", "simulated"])
def test_replay_real_log(tmp_path, capsys, source, sim_log):
    args = ["--out", str(tmp_path), "--cartesian-size", "64", "--render-size", "128"]
    if source == "simulated":
        args = [str(sim_log), *args, "--max-steps", "3", "--estimators", "doppler",
                "--fuser", "kalman"]
    assert load("replay_real_log.py")["main"](args) == 0
    text = capsys.readouterr().out
    frame = cv2.imread(str(tmp_path / "replay_render.png"))
    assert frame is not None and frame.shape == (128, 128, 3)
    if source == "fixture":
        assert "400 azimuths × 6848 bins, 200 rows per Doppler channel" in text
        assert "chirp 'byte10'" in text and "Doppler modulation: True" in text
        assert "first scan of the episode" in text and "1 steps" in text
        assert "end of log" in text
    else:
        assert "128 azimuths × 512 bins" in text
        assert re.search(r"step 3: scored scan 2 answer \[.*\] reward -\d", text)
        assert "drift" in text and "--max-steps" in text


def test_compare_fusers(tmp_path, capsys):
    args = ["--route", "campus", "--duration", "2", *TINY_SENSOR, "--cart-pixels", "64",
            "--out", str(tmp_path)]
    assert load("compare_fusers.py")["main"](args) == 0
    text = capsys.readouterr().out
    rows = _rows(text, ["softmax", "kalman", "pose-graph"])
    assert set(rows) == {"softmax", "kalman", "pose-graph"}
    for trans, _rot, _catastrophic, frames, env_drift, reward in rows.values():
        assert frames == 7  # 2 s at 4 Hz: 8 scans, 7 scored pairs
        # The environment's running drift is the metrics module's KITTI number.
        assert env_drift == pytest.approx(trans, abs=0.011)
        assert reward < 0
    assert (tmp_path / "table.txt").read_text().strip() in text
    for png in ("compare_fusers_trajectories.png", "compare_fusers_forward.png"):
        assert cv2.imread(str(tmp_path / png)) is not None


def test_custom_estimator(capsys, sim_log):
    source = (EXAMPLES / "custom_estimator.py").read_text()
    cls = next(n for n in ast.parse(source).body
               if isinstance(n, ast.ClassDef) and n.name == "PhaseCorrelation")
    assert cls.end_lineno - cls.decorator_list[0].lineno + 1 < 40  # "under 40 lines"
    try:
        ns = load("custom_estimator.py")
        assert "phase-correlation" in fusionodom.list_estimators()
        assert ns["main"](["--log", str(sim_log), "--size", "64"]) == 0
    finally:
        ESTIMATORS.unregister("phase-correlation")
    text = capsys.readouterr().out
    rows = _rows(text, list(ns["METHODS"]))
    assert set(rows) == set(ns["METHODS"])
    assert all(len(v) == 3 for v in rows.values())


def test_compare_fusers_rows_equal_pipeline_run(tmp_path, capsys, sim_log):
    """Sharing the estimators between the lockstep agents changes no number."""
    from fusionodom import Pipeline, PipelineConfig, RadarLog
    from fusionodom.metrics import evaluate_relative
    from fusionodom.pipeline import ground_truth_trajectory

    args = ["--log", str(sim_log), "--cart-pixels", "64", "--out", str(tmp_path)]
    assert load("compare_fusers.py")["main"](args) == 0
    rows = _rows(capsys.readouterr().out, ["softmax", "kalman", "pose-graph"])
    gt = ground_truth_trajectory(RadarLog(sim_log))
    for fuser, (trans, rot, catastrophic, frames, _drift, _reward) in rows.items():
        # The example's agents stream: the causal matcher (lookahead 0), as set there.
        opts = {"correlative": {"cart_pixels": 64, "deskew": {"lookahead": 0}}}
        cfg = PipelineConfig(estimators=("correlative", "doppler"), fuser=fuser,
                             estimator_options=opts)
        traj = Pipeline.from_config(cfg).run(RadarLog(sim_log), progress=False)
        m = evaluate_relative(gt.relative, traj.relative)
        assert trans == pytest.approx(m.translation_error_pct, abs=0.006)
        assert rot == pytest.approx(m.rotation_error_deg_per_km, abs=0.006)
        assert (catastrophic, frames) == (m.catastrophic_frames, m.frames)
