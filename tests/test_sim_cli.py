"""``fusionodom simulate`` on the command line."""

from __future__ import annotations

import json

import numpy as np

from fusionodom.cli.main import main
from fusionodom.io import RadarLog

SMALL = ["--azimuths", "64", "--bins", "256", "--bin-size", "0.4"]


def test_simulate_writes_a_log_that_info_reads(tmp_path, capsys):
    out = tmp_path / "log"
    rc = main(
        [
            "simulate",
            "--route",
            "tunnel",
            "--duration",
            "1.5",
            "--seed",
            "4",
            "--out",
            str(out),
            "--quiet",
            *SMALL,
        ]
    )
    assert rc == 0
    assert "wrote 6 scans" in capsys.readouterr().out
    assert main(["info", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert (info["scans"], info["azimuths"], info["bins"]) == (6, 64, 256)
    assert info["bin_size_m"] == 0.4 and info["chirp_resolved"] == "even_up"


def test_simulate_refuses_to_overwrite_without_force(tmp_path, capsys):
    out = tmp_path / "log"
    args = ["simulate", "--route", "wall", "--duration", "1", "--out", str(out), "--quiet", *SMALL]
    assert main(args) == 0
    first = RadarLog(out)[0].power.copy()
    capsys.readouterr()
    assert main([*args[: -len(SMALL)], "--seed", "9", *SMALL]) == 2
    assert "already holds a log" in capsys.readouterr().err
    assert np.array_equal(RadarLog(out)[0].power, first)
    assert main([*args, "--seed", "9", "--force"]) == 0
    assert not np.array_equal(RadarLog(out)[0].power, first)


def test_bad_arguments_give_clear_errors(tmp_path, capsys):
    out = str(tmp_path / "x")
    assert main(["simulate", "--route", "autobahn", "--duration", "2", "--out", out, *SMALL]) == 2
    err = capsys.readouterr().err
    assert "route (--route) must be one of: wall, tunnel, campus, mixed (got 'autobahn')" in err
    assert main(["simulate", "--route", "wall", "--duration", "-2", "--out", out, *SMALL]) == 2
    assert "duration must be positive" in capsys.readouterr().err
    assert (
        main(["simulate", "--route", "wall", "--duration", "2", "--out", out, "--azimuths", "63"])
        == 2
    )
    assert "num_azimuths (--azimuths)" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def _parser():
    import argparse

    from fusionodom.cli.main import SUBCOMMANDS, add_subcommand

    p = argparse.ArgumentParser()
    sub = p.add_subparsers()
    for entry in SUBCOMMANDS:
        if entry.name in ("simulate", "make-splits"):
            add_subcommand(sub, entry)
    return p, sub


def test_sensor_and_split_options_come_from_the_dataclasses(capsys):
    import pytest

    from fusionodom.cli.fields import field_docs
    from fusionodom.cli.simulate import SENSOR_OPTIONS, sensor_from_args
    from fusionodom.sim import SensorConfig
    from fusionodom.sim.splits import SplitRecipe

    p, sub = _parser()
    args = p.parse_args(["simulate", "--route", "wall", "--duration", "1", "--out", "x"])
    assert sensor_from_args(args) == SensorConfig()  # every default is the dataclass's
    args = p.parse_args(["simulate", "--route", "wall", "--duration", "1", "--out", "x",
                         "--beta", "0.05", "--chirp", "odd_up", "--bins", "512"])
    assert sensor_from_args(args) == SensorConfig(doppler_beta_s=0.05, chirp="odd_up",
                                                  num_bins=512)
    text = " ".join(sub.choices["simulate"].format_help().split())
    docs = field_docs(SensorConfig)
    for opt in SENSOR_OPTIONS:
        value = getattr(SensorConfig(), opt.field)
        shown = f"{value:g}" if isinstance(value, float) else str(value)
        doc = " ".join(docs[opt.field].rstrip(".").replace("``", "").split())
        assert f"{opt.flag} {opt.metavar} {doc} (default {shown}" in text
    # The range the sensor checks is said too, from the same declaration.
    assert "--bins B range bins per row (default 3600; an integer >= 16)" in text
    with pytest.raises(SystemExit):  # choices come from the sensor's own list
        p.parse_args(["simulate", "--route", "wall", "--duration", "1", "--out", "x",
                      "--chirp", "sideways"])
    assert "invalid choice" in capsys.readouterr().err
    from fusionodom.cli.splits import recipe_from_args

    args = p.parse_args(["make-splits", "--out", "x"])
    assert recipe_from_args(args) == SplitRecipe()
    args = p.parse_args(["make-splits", "--out", "x", "--val-minutes", "4", "--seed-base", "7"])
    r = recipe_from_args(args)
    assert (r.val.minutes, r.seed_base, r.train.minutes) == (4.0, 7, SplitRecipe().train.minutes)
