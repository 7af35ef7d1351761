"""``fusionodom train dave|mask`` and ``fusionodom run ... --checkpoint`` end to end."""

from __future__ import annotations

import csv

import pytest
from learned_fixtures import tiny_log

from fusionodom.cli.main import main


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    root = tmp_path_factory.mktemp("cli_learned")
    tr = tiny_log(root / "train", seed=41, seconds=1.5)
    va = tiny_log(root / "val", seed=42, seconds=1.5)
    common = ["--logs", str(tr), "--val", str(va), "--profile", "cpu", "--epochs", "1",
              "--batch-size", "4", "--workers", "0", "--device", "cpu", "--no-progress"]
    assert main(["train", "dave", *common, "--out", str(root / "dave.pt")]) == 0
    assert main(["train", "mask", "--input", "2-channel-doppler", *common,
                 "--out", str(root / "mask.pt")]) == 0
    return root, tr, va


def test_train_writes_best_last_and_the_loss_curve(trained):
    root, _, _ = trained
    for name in ("dave", "mask"):
        for f in (f"{name}.pt", f"{name}.last.pt", f"{name}.loss.png"):
            assert (root / f).stat().st_size > 0, f


def test_existing_out_is_not_overwritten(trained, capsys):
    root, tr, va = trained
    rc = main(["train", "dave", "--logs", str(tr), "--val", str(va), "--out",
               str(root / "dave.pt"), "--no-progress"])
    assert rc == 2 and "exists" in capsys.readouterr().err


def test_run_correlative_with_mask_and_dave_under_softmax(trained, tmp_path):
    root, _, va = trained
    out = tmp_path / "run"
    rc = main(["run", str(va), "--out", str(out), "--estimators", "correlative,dave",
               "--fuser", "softmax", "--checkpoint", f"dave={root / 'dave.pt'}",
               "--checkpoint", f"correlative={root / 'mask.pt'}", "--no-plots",
               "--no-progress"])
    assert rc == 0
    with open(out / "odometry.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 5  # 6 scans → 5 pairs


def test_checkpoint_for_an_estimator_not_in_the_pipeline_is_refused(trained, tmp_path, capsys):
    root, _, va = trained
    rc = main(["run", str(va), "--out", str(tmp_path / "x"), "--estimators", "doppler",
               "--fuser", "none", "--checkpoint", f"dave={root / 'dave.pt'}", "--no-plots"])
    assert rc == 2 and "not among the estimators" in capsys.readouterr().err
    rc = main(["run", str(va), "--out", str(tmp_path / "x"), "--estimators", "doppler",
               "--fuser", "none", "--checkpoint", "dave", "--no-plots"])
    assert rc == 2 and "NAME=PATH" in capsys.readouterr().err
