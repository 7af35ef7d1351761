import json

from fusionodom.cli import main


def test_help_lists_commands(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert "info" in out


def test_info_on_boreas(boreas_log_dir, capsys):
    assert main(["info", str(boreas_log_dir), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["scans"] == 1 and s["azimuths"] == 400 and s["bins"] == 6848
    assert s["chirp_resolved"] == "byte10" and s["gt_pairs"] == 0
    assert main(["info", str(boreas_log_dir)]) == 0
    text = capsys.readouterr().out
    assert "400 azimuths x 6848 bins" in text and "byte10" in text


def test_info_on_missing_dir_is_clean_error(tmp_path, capsys):
    assert main(["info", str(tmp_path / "nope")]) == 2
    assert "does not exist" in capsys.readouterr().err
