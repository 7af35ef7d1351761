"""DAVE-NN's validation calibration: the fits, the checkpoint, the estimator, training."""

from __future__ import annotations

import logging

import numpy as np
import pytest
import torch
from learned_fixtures import save_random_dave, tiny_dave, tiny_log
from scipy.optimize import minimize

import fusionodom
from fusionodom.core import softmax
from fusionodom.errors import ConfigError
from fusionodom.estimators.dave import sweep_period_us
from fusionodom.estimators.learned import load_dave
from fusionodom.estimators.learned.calibration import (
    AxisCalibration,
    DaveCalibration,
    calibration_stats,
    fit_dave_calibration,
    fit_temperature,
    fit_variance,
)
from fusionodom.fusers.softmax import confidence
from fusionodom.io import RadarLog
from fusionodom.train import calibrate_checkpoint, fit


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    root = tmp_path_factory.mktemp("cal_logs")
    return tiny_log(root / "train", seed=21), tiny_log(root / "val", seed=22)


def _save_random(path, cfg, seed=0):
    save_random_dave(path, cfg, seed)
    return path


def test_temperature_fit_recovers_the_temperature_the_targets_were_drawn_with():
    rng = np.random.default_rng(0)
    support = np.linspace(-1.0, 5.0, 127)
    logits = rng.normal(0.0, 4.0, (6000, 127))
    # Targets on bin centres drawn from softmax(logits / 2.5): the NLL's minimum is there.
    def draw(temperature):  # inverse-CDF sampling of one bin per row
        cdf = np.cumsum(softmax(logits / temperature, axis=-1), axis=-1)
        return support[np.minimum((cdf < rng.random((len(cdf), 1))).sum(-1), 126)]

    assert fit_temperature(logits, support, draw(2.5)) == pytest.approx(2.5, rel=0.04)
    # The same logits with targets drawn at T = 1 give T ≈ 1.
    assert fit_temperature(logits, support, draw(1.0)) == pytest.approx(1.0, rel=0.04)


def test_variance_fit_reaches_the_closed_forms_and_a_known_mixture():
    rng = np.random.default_rng(1)
    v = rng.uniform(0.01, 1.0, 20000)
    # |err| the same in every frame: the floor alone, var_floor = err², var_scale = 0.
    scale, floor = fit_variance(v, np.full(v.size, 0.04))
    assert scale < 1e-6 and floor == pytest.approx(0.04, rel=1e-4)
    # err² proportional to the spread: the scale alone, var_scale = 3, no floor.
    scale, floor = fit_variance(v, 3.0 * v)
    assert scale == pytest.approx(3.0, rel=1e-4) and floor < 1e-4
    # Gaussian errors of variance 2·v + 0.1: the maximum likelihood (an independent
    # optimiser agrees), near the truth within the sampling error (floor ≈ 12 %).
    e2 = (rng.normal(size=v.size) * np.sqrt(2.0 * v + 0.1)) ** 2
    scale, floor = fit_variance(v, e2)
    assert scale == pytest.approx(2.0, rel=0.08) and floor == pytest.approx(0.1, rel=0.3)

    def nll(q):
        var = q[0] * v + q[1]
        return np.mean(0.5 * np.log(var) + 0.5 * e2 / var)

    best = minimize(nll, [2.0, 0.1], method="Nelder-Mead",
                    options={"xatol": 1e-9, "fatol": 1e-13})
    assert nll([scale, floor]) <= best.fun + 1e-9


def test_the_fit_makes_validation_nees_one_and_keeps_the_mean():
    rng = np.random.default_rng(2)
    sup = np.stack([np.linspace(-1, 5, 31), np.linspace(-1, 1, 31), np.linspace(-0.5, 0.5, 31)])
    logits = rng.normal(0.0, 3.0, (500, 3, 31))
    targets = rng.normal(0.0, 0.2, (500, 3)) + np.array([2.0, 0.0, 0.0])
    cal = fit_dave_calibration(logits, sup, targets, ["val"])
    assert cal.calibrated and cal.report["fitted_on"] == ["val"]
    for axis in ("tx", "ty", "theta"):
        after = cal.report[axis]["after"]
        assert after["nees"] == pytest.approx(1.0, abs=0.02)  # the Gaussian NLL's optimum
        assert after["rms"] == cal.report[axis]["before"]["rms"]  # the mean is unchanged
    with pytest.raises(ConfigError, match="calibration needs"):
        fit_dave_calibration(logits[:, :2], sup, targets)


def test_stats_of_a_calibrated_gaussian():
    rng = np.random.default_rng(3)
    y = rng.normal(size=20000) * 0.3
    s = calibration_stats(np.zeros_like(y), np.full_like(y, 0.09), y)
    assert s["nees"] == pytest.approx(1.0, abs=0.03)
    assert s["in_2sigma"] == pytest.approx(0.954, abs=0.005)


def test_an_old_checkpoint_loads_uncalibrated_with_a_warning(tmp_path, caplog):
    path = _save_random(tmp_path / "old.pt", tiny_dave())
    with caplog.at_level(logging.WARNING):
        _, _, cal = load_dave(path)
    assert not cal.calibrated
    assert any(r.getMessage().startswith("WARNING:") and "uncalibrated" in r.getMessage()
               for r in caplog.records)
    assert cal.axis(0) == AxisCalibration(temperature=1.0, var_scale=1.0, var_floor=0.0)


def test_calibration_round_trips_through_the_checkpoint_and_reaches_the_estimate(
    tmp_path, logs, caplog
):
    raw = _save_random(tmp_path / "raw.pt", tiny_dave(), seed=5)
    cal = calibrate_checkpoint(raw, [logs[1]], tmp_path / "cal.pt")
    with caplog.at_level(logging.WARNING):
        _, _, back = load_dave(tmp_path / "cal.pt")
    assert not [r for r in caplog.records if "uncalibrated" in r.getMessage()]
    assert back == DaveCalibration.from_plain(cal.to_plain())
    assert back.axes == cal.axes and back.report["samples"] == 9  # 10 scans → 9 targets

    lg = RadarLog(logs[0])
    a, b = lg[2], lg[3]
    e_raw = fusionodom.create_estimator("dave", checkpoint=str(raw)).estimate(a, b)
    est = fusionodom.create_estimator("dave", checkpoint=str(tmp_path / "cal.pt"),
                                      rotation="network")
    e_cal = est.estimate(a, b)
    # The mean is the network's; the variance the calibrated one, scaled to Δt (λ ≈ 0).
    np.testing.assert_array_equal(e_cal.mean, e_raw.mean)
    lam, dt = e_cal.info["weight_current"], b.timestamp - a.timestamp
    raw_var = fusionodom.create_estimator("dave", checkpoint=str(raw)).motion(a).var
    for i in range(3):
        want = cal.axis(i).variance(raw_var[i]) * (dt / sweep_period_us(a)) ** 2
        assert e_cal.cov[i, i] == pytest.approx((1 - lam) ** 2 * want, rel=0.02)
    # The grids are tempered: the paper's softmax confidence (standardised logits)
    # does not see the temperature; probabilities sharpen or flatten with it.
    for axis in ("tx", "ty", "theta"):
        assert confidence(e_cal.grids[axis].logits, 1.2) == pytest.approx(
            confidence(e_raw.grids[axis].logits, 1.2), abs=1e-9)
    i = 0
    t = cal.axis(i).temperature
    assert t != pytest.approx(1.0)
    np.testing.assert_allclose(est.motion(a).logits[i] * t,
                               fusionodom.create_estimator("dave", checkpoint=str(raw))
                               .motion(a).logits[i], atol=1e-9)
    assert "validation" in e_cal.info["calibration"]


def test_training_ends_with_a_calibrated_best_checkpoint(tmp_path, logs):
    result = fit(tiny_dave(epochs=1), [logs[0]], [logs[1]], tmp_path / "d.pt", progress=False)
    assert result.calibration is not None and result.calibration["method"] == "validation"
    assert result.calibration["report"]["fitted_on"] == [str(logs[1])]
    _, _, cal = load_dave(result.best)
    assert cal.to_plain() == result.calibration
    # calibration="none": the checkpoint stays raw.
    import dataclasses
    cfg = dataclasses.replace(tiny_dave(epochs=1), calibration="none")
    off = fit(cfg, [logs[0]], [logs[1]], tmp_path / "n.pt", progress=False)
    assert off.calibration is None
    assert "calibration" not in torch.load(off.best, weights_only=True)
