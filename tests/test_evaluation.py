import json

import numpy as np
import pytest

from fusionodom.cli import main
from fusionodom.errors import ConfigError
from fusionodom.pipeline import Trajectory
from fusionodom.pipeline.evaluation import evaluate

TS = 1_600_000_000_000_000 + 250_000 * np.arange(801)
STRAIGHT = np.tile([1.0, 0.0, 0.0], (800, 1))


def test_scale_error_straight_line():
    gt = Trajectory(timestamps=TS, relative=STRAIGHT)
    est = Trajectory(timestamps=TS, relative=STRAIGHT * [1.02, 1, 1])
    m = evaluate(gt, est)
    # Devkit segments end at the first frame *beyond* the nominal length (strict >), so a
    # segment of nominal L spans L or L + 1 frames of 1 m: 2 % · (L or L + 1) / L.
    assert 2.0 <= m["translation_error_pct"] <= 2.0 * 101 / 100
    assert m["frames"] == 800 and m["catastrophic_frames"] == 0


def test_partial_ground_truth_scores_longest_run():
    rel = STRAIGHT.copy()
    rel[300] = np.nan  # one pair without ground truth
    gt = Trajectory(timestamps=TS, relative=rel)
    est_rel = STRAIGHT * [1.01, 1, 1]
    est_rel[100] = [3.0, 0, 0]  # a catastrophic frame in the shorter run: not scored
    m = evaluate(gt, Trajectory(timestamps=TS, relative=est_rel))
    assert m["frames"] == 499
    assert m["catastrophic_frames"] == 0
    assert 1.0 <= m["translation_error_pct"] <= 1.01
    assert "unbroken runs" in m["note"]


def test_no_shared_pairs_is_error():
    gt = Trajectory(timestamps=TS, relative=STRAIGHT)
    est = Trajectory(timestamps=TS + 1, relative=STRAIGHT)
    with pytest.raises(ConfigError, match="same log"):
        evaluate(gt, est)


def test_evaluate_command(tmp_path, capsys):
    Trajectory(timestamps=TS, relative=STRAIGHT).to_csv(tmp_path / "gt.csv")
    est = STRAIGHT * [1.02, 1, 1]
    est[5, 0] += 1.5
    Trajectory(timestamps=TS, relative=est).to_csv(tmp_path / "est.csv")
    assert (
        main(
            [
                "evaluate",
                "--gt",
                str(tmp_path / "gt.csv"),
                "--est",
                str(tmp_path / "est.csv"),
                "--json",
            ]
        )
        == 0
    )
    m = json.loads(capsys.readouterr().out)
    assert m["catastrophic_frames"] == 1 and m["frames"] == 800
    assert (
        main(["evaluate", "--gt", str(tmp_path / "gt.csv"), "--est", str(tmp_path / "x.csv")]) == 2
    )
    assert "cannot read" in capsys.readouterr().err
