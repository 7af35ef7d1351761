"""The train / validation / test recipe."""

from __future__ import annotations

import json

import pytest

from fusionodom.cli.main import main
from fusionodom.errors import ConfigError, OutputExistsError
from fusionodom.io import RadarLog
from fusionodom.sim import SensorConfig
from fusionodom.sim.splits import SplitRecipe, SplitSpec, make_splits, plan_splits

TINY = SensorConfig(num_azimuths=64, num_bins=256, bin_size_m=0.4)


def test_default_recipe_has_disjoint_seeds_and_the_tunnel_everywhere():
    plan = plan_splits(SplitRecipe())
    seeds = {s: {p.seed for p in plan if p.split == s} for s in ("train", "val", "test")}
    assert not (seeds["train"] & seeds["val"]) and not (seeds["train"] & seeds["test"])
    assert not (seeds["val"] & seeds["test"])
    for split, minutes in (("train", 10), ("val", 2), ("test", 3)):
        logs = [p for p in plan if p.split == split]
        assert sum(p.duration_s for p in logs) == pytest.approx(60 * minutes)
        assert "tunnel" in {p.route for p in logs} and "mixed" in {p.route for p in logs}
    assert len({p.path for p in plan}) == len(plan)
    other = plan_splits(SplitRecipe(seed_base=50_000))
    assert not {p.seed for p in plan} & {p.seed for p in other}


def test_bad_recipes_are_rejected():
    with pytest.raises(ConfigError):
        SplitSpec(name="train", routes=("motorway",), minutes=1.0)
    with pytest.raises(ConfigError):
        SplitSpec(name="holdout", routes=("wall",), minutes=1.0)
    with pytest.raises(ConfigError):
        plan_splits(
            SplitRecipe(
                train=SplitSpec(name="train", routes=("wall",), minutes=2000.0, log_seconds=1.0)
            )
        )


def test_make_splits_writes_loadable_logs_and_a_manifest(tmp_path):
    recipe = SplitRecipe(
        train=SplitSpec(name="train", routes=("tunnel", "campus"), minutes=2 / 60, log_seconds=1.0),
        val=SplitSpec(name="val", routes=("mixed",), minutes=1 / 60, log_seconds=1.0),
        test=SplitSpec(name="test", routes=("wall",), minutes=1 / 60, log_seconds=1.0),
    )
    entries = make_splits(tmp_path / "ds", recipe=recipe, sensor=TINY)
    assert [e["path"] for e in entries] == [
        "train/tunnel_s1000",
        "train/campus_s1001",
        "val/mixed_s2000",
        "test/wall_s3000",
    ]
    for e in entries:
        log = RadarLog(tmp_path / "ds" / e["path"])
        assert len(log) == e["scans"] == 4 and log.gt_count == 3
    manifest = json.loads((tmp_path / "ds" / "splits.json").read_text())
    assert manifest["sensor"]["num_azimuths"] == 64 and len(manifest["logs"]) == 4
    with pytest.raises(OutputExistsError):
        make_splits(tmp_path / "ds", recipe=recipe, sensor=TINY)
    before = (tmp_path / "ds" / "train/tunnel_s1000/radar.timestamps").stat().st_mtime_ns
    make_splits(tmp_path / "ds", recipe=recipe, sensor=TINY, resume=True)  # complete: kept
    assert (tmp_path / "ds" / "train/tunnel_s1000/radar.timestamps").stat().st_mtime_ns == before


def test_make_splits_command(tmp_path, capsys):
    args = [
        "make-splits",
        "--out",
        str(tmp_path / "ds"),
        "--train-minutes",
        "0.05",
        "--val-minutes",
        "0.02",
        "--test-minutes",
        "0.02",
        "--log-seconds",
        "1.5",
        "--azimuths",
        "64",
        "--bins",
        "256",
        "--bin-size",
        "0.4",
        "--quiet",
    ]
    assert main([*args, "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "train/mixed_s1000" in out and not (tmp_path / "ds").exists()
    assert main(args) == 0
    assert "wrote" in capsys.readouterr().out
    manifest = json.loads((tmp_path / "ds" / "splits.json").read_text())
    assert {e["split"] for e in manifest["logs"]} == {"train", "val", "test"}
