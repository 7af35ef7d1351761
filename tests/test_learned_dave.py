"""DAVE-NN: its input front ends, training through the loop, checkpoints and the estimator."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
from conftest import make_scan
from learned_fixtures import save_random_dave as _save_random
from learned_fixtures import tiny_dave, tiny_log

import fusionodom
from fusionodom.core import ScoreGrid1D
from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.errors import ConfigError, EstimatorError
from fusionodom.estimators.dave import sweep_period_us
from fusionodom.estimators.learned import DaveInputConfig, DaveNet, dave_input, save_checkpoint
from fusionodom.estimators.learned.checkpoint import as_plain
from fusionodom.io import RadarLog
from fusionodom.train import DaveScanDataset, fit


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    root = tmp_path_factory.mktemp("dave_logs")
    return tiny_log(root / "train", seed=11), tiny_log(root / "val", seed=12)


def test_ncc_front_end_finds_a_known_up_down_shift():
    """Up rows are the down rows moved 7 bins (0.7 m at 0.1 m bins) to larger ranges."""
    rng = np.random.default_rng(0)
    prof = rng.integers(0, 200, size=(32, 600)).astype(np.uint8)
    power = np.zeros((64, 600), np.uint8)
    power[1::2] = prof  # down rows (odd, even_up)
    power[0::2, 7:] = prof[:, :-7]  # up rows: r + 0.7 m
    scan = make_scan(azimuths=64, bins=600, bin_size=0.1, power=power)
    cfg = DaveInputConfig(kind="ncc", n_rows=32, min_range_m=2.0, max_range_m=55.0,
                          range_step_m=0.1, max_lag=20)
    x = dave_input(scan, cfg)
    assert x.shape == cfg.shape == (1, 32, 41)
    lags = np.arange(-20, 21)
    assert np.all(lags[x[0].argmax(axis=1)] == 7)
    assert x.max() <= 1.0 + 1e-6


def test_polar_window_is_metric_whatever_the_bin_size():
    """The same returns logged at 0.1 m and at 0.05 m bins give the same polar input."""
    rng = np.random.default_rng(1)
    coarse = rng.integers(0, 255, size=(64, 400)).astype(np.uint8)
    fine = np.repeat(coarse, 2, axis=1)
    cfg = DaveInputConfig(kind="polar", n_rows=32, min_range_m=1.0, max_range_m=30.0,
                          range_step_m=0.1, max_lag=5)
    a = dave_input(make_scan(azimuths=64, bins=400, bin_size=0.1, power=coarse), cfg)
    b = dave_input(make_scan(azimuths=64, bins=800, bin_size=0.05, power=fine), cfg)
    assert a.shape == b.shape == (2, 32, 290)
    assert np.abs(a - b).mean() < 0.02


def test_a_scan_without_modulation_is_refused():
    with pytest.raises(EstimatorError, match="no up/down chirp modulation"):
        dave_input(make_scan(chirp="none"), DaveInputConfig(kind="cartesian", cart_pixels=32))


def test_mirror_augmentation_flips_azimuth_and_the_lateral_labels(logs):
    cfg = tiny_dave()
    plain = DaveScanDataset([logs[0]], cfg.input, mirror_prob=0.0)
    mirrored = DaveScanDataset([logs[0]], cfg.input, mirror_prob=1.0)
    (x0, y0), (x1, y1) = plain[3], mirrored[3]
    np.testing.assert_array_equal(x1.numpy(), np.flip(x0.numpy(), axis=-2))
    np.testing.assert_allclose(y1.numpy(), y0.numpy() * [1, -1, -1])
    # The target is the motion over the scan's own sweep: scan 4 in scan 3's frame.
    lg = RadarLog(logs[0])
    np.testing.assert_allclose(y0.numpy(), lg.gt_relative(4), atol=1e-6)


def test_a_few_dozen_steps_lower_the_loss_on_a_fixed_batch(logs):
    cfg = tiny_dave()
    ds = DaveScanDataset([logs[0]], cfg.input)
    x = torch.stack([ds[i][0] for i in range(6)])
    y = torch.stack([ds[i][1] for i in range(6)])
    torch.manual_seed(0)
    net = DaveNet(cfg.net)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    losses = []
    for _ in range(30):
        opt.zero_grad()
        loss = (net.expectation(net(x)) - y).abs().sum(-1).mean()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert losses[-1] < 0.3 * losses[0], losses[::8]


def test_save_then_load_gives_identical_outputs(tmp_path, logs):
    cfg = tiny_dave()
    net = _save_random(tmp_path / "d.pt", cfg, seed=3)
    est = fusionodom.create_estimator("dave", checkpoint=str(tmp_path / "d.pt"))
    scan = RadarLog(logs[0])[2]
    with torch.no_grad():
        want = net(torch.from_numpy(dave_input(scan, cfg.input))[None])[0].double().numpy()
    np.testing.assert_allclose(est.motion(scan).logits, want, rtol=0, atol=1e-6)


def test_estimate_integrates_the_previous_sweep_and_carries_its_logits(tmp_path, logs):
    cfg = tiny_dave()
    _save_random(tmp_path / "d.pt", cfg, seed=4)
    est = fusionodom.create_estimator("dave", checkpoint=str(tmp_path / "d.pt"))
    lg = RadarLog(logs[0])
    a, b = lg[2], lg[3]
    e = est.estimate(a, b)
    assert e.valid and set(e.grids) == {"tx", "ty", "theta"}
    assert all(isinstance(g, ScoreGrid1D) and g.support.size == 31 for g in e.grids.values())
    # At a steady rate the pair's interval is the previous scan's sweep (λ ≈ 0).
    lam = e.info["weight_current"]
    assert abs(lam) < 0.01
    logits = est.motion(a).logits
    p = np.exp(logits - logits.max(-1, keepdims=True))
    p /= p.sum(-1, keepdims=True)
    sup = np.stack([np.linspace(-1, 5, 31), np.linspace(-1, 1, 31), np.linspace(-0.5, 0.5, 31)])
    dt = b.timestamp - a.timestamp
    rate_prev = (p * sup).sum(-1) / sweep_period_us(a)
    rate_cur = (est.motion(b).mean) / sweep_period_us(b)
    np.testing.assert_allclose(e.mean, dt * ((1 - lam) * rate_prev + lam * rate_cur), atol=1e-9)
    # The t_x grid is the previous scan's log-probabilities (rescaled by Δt / P ≈ 1).
    lp = logits[0] - np.log(np.exp(logits[0] - logits[0].max()).sum()) - logits[0].max()
    assert np.abs(e.grids["tx"].logits - lp).max() < 0.05


def test_theta_is_unobserved_by_default_and_the_network_variance_on_request(tmp_path, logs):
    cfg = tiny_dave()
    _save_random(tmp_path / "d.pt", cfg, seed=4)
    lg = RadarLog(logs[0])
    a, b = lg[2], lg[3]
    default = fusionodom.create_estimator("dave", checkpoint=str(tmp_path / "d.pt"))
    network = fusionodom.create_estimator(
        "dave", checkpoint=str(tmp_path / "d.pt"), rotation="network"
    )
    e, n = default.estimate(a, b), network.estimate(a, b)
    assert e.cov[2, 2] == UNOBSERVED_VARIANCE
    # The means and the translation variances do not depend on the option.
    np.testing.assert_array_equal(e.mean, n.mean)
    np.testing.assert_array_equal(e.cov[:2, :2], n.cov[:2, :2])
    # "network": the θ bin distributions' variances over the sweep, scaled to Δt (λ ≈ 0).
    lam = n.info["weight_current"]
    dt = b.timestamp - a.timestamp
    var_prev = network.motion(a).var[2] * (dt / sweep_period_us(a)) ** 2
    var_cur = network.motion(b).var[2] * (dt / sweep_period_us(b)) ** 2
    np.testing.assert_allclose(
        n.cov[2, 2], (1 - lam) ** 2 * var_prev + lam**2 * var_cur, rtol=1e-9
    )
    with pytest.raises(ConfigError, match="rotation"):
        fusionodom.create_estimator("dave", checkpoint=str(tmp_path / "d.pt"), rotation="x")


def test_dave_needs_a_checkpoint_and_refuses_others(tmp_path):
    with pytest.raises(ConfigError, match="fusionodom train dave"):
        fusionodom.create_estimator("dave")
    save_checkpoint(tmp_path / "m.pt", {"kind": "mask", "model": {}, "state_dict": {}})
    with pytest.raises(ConfigError, match="a 'mask' checkpoint"):
        fusionodom.create_estimator("dave", checkpoint=str(tmp_path / "m.pt"))
    # Weights of another architecture under this config: the mismatch is named.
    cfg = tiny_dave()
    other = dataclasses.replace(cfg, net=dataclasses.replace(cfg.net, hidden=(32, 48)))
    net = DaveNet(other.net)
    save_checkpoint(tmp_path / "x.pt", {"kind": "dave", "model": {"net": as_plain(cfg.net),
                                                                   "input": as_plain(cfg.input)},
                                        "state_dict": net.state_dict()})
    with pytest.raises(ConfigError, match="do not fit the architecture.*other shape"):
        fusionodom.create_estimator("dave", checkpoint=str(tmp_path / "x.pt"))


def test_resume_continues_the_same_loss_curve_and_mismatch_is_refused(tmp_path, logs):
    cfg = tiny_dave(epochs=2)
    straight = fit(cfg, [logs[0]], [logs[1]], tmp_path / "a.pt", progress=False)
    first = fit(dataclasses.replace(cfg, optim=dataclasses.replace(cfg.optim, epochs=1)),
                [logs[0]], [logs[1]], tmp_path / "b.pt", progress=False)
    resumed = fit(cfg, [logs[0]], [logs[1]], tmp_path / "b.pt", resume=first.last,
                  progress=False)
    a = [v for h in straight.history for v in h["step_losses"]]
    b = [v for h in resumed.history for v in h["step_losses"]]
    assert len(a) == len(b) == 2 * 2  # 10 scans → 9 samples → 2 full batches of 4 an epoch
    np.testing.assert_allclose(b, a, rtol=1e-6)
    assert (tmp_path / "a.loss.png").stat().st_size > 1000
    ck = torch.load(straight.best, weights_only=True)
    assert ck["epoch"] in (1, 2) and ck["package_version"] and ck["optimizer"]["state"]
    other = dataclasses.replace(cfg, optim=dataclasses.replace(cfg.optim, lr=1e-2))
    with pytest.raises(ConfigError, match=r"optim\.lr: checkpoint 0\.003, given 0\.01"):
        fit(other, [logs[0]], [logs[1]], tmp_path / "c.pt", resume=first.last, progress=False)
