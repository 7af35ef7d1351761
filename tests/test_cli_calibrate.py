"""fusionodom calibrate: recovers a Doppler constant perturbed by 3 % in a simulated log."""

import json

import numpy as np
import pytest

from fusionodom.cli import main
from fusionodom.estimators.doppler import linear_correction, speed_scale
from fusionodom.sim.sensor import SensorConfig
from fusionodom.sim.simulate import write_log

TRUE_BETA = 0.049


@pytest.fixture(scope="module")
def perturbed_log(tmp_path_factory):
    out = tmp_path_factory.mktemp("cal") / "log"
    write_log(
        out,
        route="campus",
        duration_s=4.0,
        seed=2,
        sensor=SensorConfig(num_azimuths=400, num_bins=1600, doppler_beta_s=TRUE_BETA),
    )
    cfg = json.loads((out / "radar_config.json").read_text())
    cfg["doppler_beta_s"] = TRUE_BETA * 1.03  # the log's config is 3 % off
    (out / "radar_config.json").write_text(json.dumps(cfg))
    return out, cfg


def test_calibrate_recovers_beta_and_keeps_the_other_keys(perturbed_log, tmp_path, capsys):
    log, cfg = perturbed_log
    out = tmp_path / "radar_config.json"
    corr = tmp_path / "correction.json"
    argv = ["calibrate", str(log), "--out", str(out), "--correction-out", str(corr)]
    assert main([*argv, "--no-progress"]) == 0
    written = json.loads(out.read_text())
    assert written["doppler_beta_s"] == pytest.approx(TRUE_BETA, rel=3e-3)
    assert {k: v for k, v in written.items() if k != "doppler_beta_s"} == {
        k: v for k, v in cfg.items() if k != "doppler_beta_s"
    }
    text = capsys.readouterr().out
    assert "Doppler constant beta" in text and "±" in text
    slope, intercept = json.loads(corr.read_text())["estimator_options"]["doppler"][
        "velocity_correction"
    ]
    # After the fitted beta the remaining correction is nearly the identity.
    assert slope == pytest.approx(1.0, abs=0.02) and abs(intercept) < 0.2
    # A second run refuses to overwrite without --force.
    assert main([*argv, "--no-progress"]) == 2


def test_scale_and_correction_fits_against_known_lines():
    rng = np.random.default_rng(0)
    v = rng.uniform(2.0, 15.0, 300)
    est = 1.03 * v + rng.normal(0.0, 0.02, v.size)
    est[:10] += 3.0  # outliers (moving objects) the robust fit must ignore
    k = speed_scale(est, v)
    assert k.slope == pytest.approx(1.03, abs=5e-4) and k.used >= 285
    fix = linear_correction(0.98 * v - 0.1, v)
    assert fix.slope == pytest.approx(1 / 0.98, rel=1e-9)
    assert fix.intercept == pytest.approx(0.1 / 0.98, rel=1e-9)


@pytest.mark.parametrize("bad", ["0", "-3", "many"])
def test_max_scans_must_be_a_positive_integer_before_any_work(tmp_path, capsys, bad):
    # The same --max-scans as `fusionodom run` (cli.options): refused by the parser.
    with pytest.raises(SystemExit) as exc:
        main(["calibrate", str(tmp_path / "no_log"), "--out", str(tmp_path / "c.json"),
              "--max-scans", bad])
    assert exc.value.code == 2
    assert "--max-scans: must be a positive integer" in capsys.readouterr().err
    assert not (tmp_path / "c.json").exists()
