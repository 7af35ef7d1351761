"""The softmax fuser against the paper's formulas computed by hand with plain math."""

import math

import numpy as np
import pytest

from fusionodom import create_fuser
from fusionodom.core import Estimate, ScoreGrid1D, ScoreGrid2D, invalid_estimate
from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.errors import ConfigError
from fusionodom.fusers import SoftmaxConfig, SoftmaxFuser


def plain_standardise(v):
    m = sum(v) / len(v)
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / len(v))
    return [(x - m) / sd for x in v]


def plain_max_softmax(v, tau):
    e = [math.exp(x / tau) for x in v]
    return max(e) / sum(e)


def plain_weights(c_s, c_d, tau_w):
    # softmax([c_S, c_D] / τ_w), shifted by the max so small τ_w does not overflow.
    m = max(c_s, c_d)
    a, b = math.exp((c_s - m) / tau_w), math.exp((c_d - m) / tau_w)
    return a / (a + b), b / (a + b)


# A 3 × 2 correlation volume on t_x ∈ {0, 1, 2} m, t_y ∈ {−0.5, 0.5} m, and the
# velocity estimator's logits on five t_x bins {0, 0.5, 1, 1.5, 2} m.
VOLUME = ScoreGrid2D([0.0, 1.0, 2.0], [-0.5, 0.5], [[1.0, 2.0], [5.0, 3.0], [0.0, 4.0]])
TX_SUPPORT = [0.0, 0.5, 1.0, 1.5, 2.0]
LX = [0.0, 1.0, 3.0, 1.0, 0.0]
# C_x = max over y = [2, 5, 4] at t_x = 0, 1, 2. The paper's Eq. 4 resizes its 3 bins to
# the 5 of l_x: output bin j reads input position (j + 0.5)·3/5 − 0.5 = −0.2, 0.4, 1, 1.6,
# 2.2 (clamped at the ends): 2, 2 + 0.4·3, 5, 5 − 0.6·1, 4.
C_X = [2.0, 3.2, 5.0, 4.4, 4.0]
# resample="metric": linear interpolation in metres onto TX_SUPPORT's values.
C_X_METRIC = [2.0, 3.5, 5.0, 4.5, 4.0]

COV_S = np.array([[0.04, 0.01, 0.001], [0.01, 0.09, 0.0], [0.001, 0.0, 1e-4]])
COV_D = np.array([[0.02, 0.005, 0.0], [0.005, 0.03, 0.0], [0.0, 0.0, UNOBSERVED_VARIANCE]])


def scan(tx=1.1, ty=0.2, theta=0.03, volume=VOLUME, name="correlative"):
    grids = {"txy": volume} if volume is not None else {}
    return Estimate(mean=[tx, ty, theta], cov=COV_S, name=name, grids=grids)


def velocity(tx=0.9, ty=-0.1, logits=LX, ty_logits=None, name="doppler"):
    grids = {}
    if logits is not None:
        grids["tx"] = ScoreGrid1D(TX_SUPPORT, logits)
    if ty_logits is not None:
        grids["ty"] = ScoreGrid1D([-1.0, -0.5, 0.0, 0.5, 1.0], ty_logits)
    return Estimate(mean=[tx, ty, 0.0], cov=COV_D, name=name, grids=grids)


@pytest.mark.parametrize("tau_w", [1e-4, 0.01, 0.05, 1.0])
def test_weights_match_hand_computation(tau_w):
    c_s = plain_max_softmax(plain_standardise(C_X), 1.0)
    c_d = plain_max_softmax(plain_standardise(LX), 1.2)
    w_s, w_d = plain_weights(c_s, c_d, tau_w)
    out = SoftmaxFuser(tau_w=tau_w).update({"correlative": scan(), "doppler": velocity()}, 0.25)
    assert out.valid and out.name == "softmax"
    assert out.info["c_S"] == pytest.approx(c_s, rel=1e-12)
    assert out.info["c_D"] == pytest.approx(c_d, rel=1e-12)
    assert out.info["w_S"] == pytest.approx(w_s, rel=1e-9, abs=1e-300)
    assert out.info["w_D"] == pytest.approx(w_d, rel=1e-9, abs=1e-300)
    assert out.mean[0] == pytest.approx(w_s * 1.1 + w_d * 0.9, rel=1e-12)
    # t_y and θ are the scan matcher's.
    assert out.mean[1] == 0.2 and out.mean[2] == 0.03


def test_metric_resampling_reads_the_volume_in_metres():
    c_s = plain_max_softmax(plain_standardise(C_X_METRIC), 1.0)
    out = SoftmaxFuser(resample="metric", tau_w=0.05).update(
        {"correlative": scan(), "doppler": velocity()}, 0.25
    )
    assert out.info["c_S"] == pytest.approx(c_s, rel=1e-12)
    assert out.info["c_correlative"] == out.info["c_S"]
    assert out.info["w_doppler"] == out.info["w_D"]


def test_paper_resize_matches_torch_linear_interpolation():
    import torch

    from fusionodom.core import resize_linear

    v = np.array([0.3, 2.0, -1.0, 4.0, 0.5, 0.0, 1.5])
    for bins in (3, 7, 20, 127):
        ref = torch.nn.functional.interpolate(
            torch.tensor(v)[None, None], size=bins, mode="linear", align_corners=False
        )[0, 0].numpy()
        np.testing.assert_allclose(resize_linear(v, bins), ref, rtol=1e-12, atol=1e-12)


def test_hand_numbers_are_what_they_claim():
    # Spelled out once so the expectation itself is checked: C_x has mean 3.72 and
    # population variance 1.0816; l_x has mean 1 and variance 1.2.
    z = plain_standardise(C_X)
    assert z[2] == pytest.approx(1.28 / math.sqrt(1.0816))
    zl = plain_standardise(LX)
    assert zl[2] == pytest.approx(2.0 / math.sqrt(1.2))
    # By hand: e^z = 0.191, 0.607, 3.424, 1.923, 1.309 → c_S = 3.424 / 7.453 = 0.4594;
    # e^(z_l/1.2) = 0.467, 1, 4.579, 1, 0.467 → c_D = 4.579 / 7.513 = 0.6094. So the
    # Doppler estimate is the more confident one and, with τ_w = 1e-4, takes all weight.
    c_s = plain_max_softmax(z, 1.0)
    c_d = plain_max_softmax(zl, 1.2)
    assert c_s == pytest.approx(0.4594, abs=1e-4) and c_d == pytest.approx(0.6094, abs=1e-4)
    out = SoftmaxFuser().update({"correlative": scan(), "doppler": velocity()}, 0.25)
    assert out.info["w_D"] == pytest.approx(1.0) and out.mean[0] == pytest.approx(0.9)


def test_paper_temperatures_are_the_defaults():
    cfg = SoftmaxConfig()
    assert (cfg.tau_s, cfg.tau_d, cfg.tau_w) == (1.0, 1.2, 1e-4)
    assert (cfg.scan_matcher, cfg.velocity, cfg.fuse_ty) == ("correlative", "doppler", False)


def test_tunnel_ridge_hands_over_to_the_velocity_estimator():
    # In a tunnel the volume is a ridge along t_x: flat C_x, confidence 1/b; the sharp
    # Doppler logits win and τ_w = 1e-4 makes it a hard switch.
    sx = np.linspace(-1, 5, 25)
    ridge = ScoreGrid2D(sx, [-0.5, 0.0, 0.5], np.tile([0.0, 1.0, 0.0], (25, 1)))
    sharp = [0.0] * 2 + [4.0] + [0.0] * 2
    out = SoftmaxFuser().update(
        {"correlative": scan(tx=4.7, volume=ridge), "doppler": velocity(tx=1.0, logits=sharp)}, 0.25
    )
    assert out.info["c_S"] == pytest.approx(1 / 5)
    assert out.info["w_D"] == pytest.approx(1.0)
    assert out.mean[0] == pytest.approx(1.0)
    # ... and the other way round with a sharp volume and flat Doppler logits.
    out = SoftmaxFuser().update(
        {"correlative": scan(tx=1.1), "doppler": velocity(tx=3.0, logits=[1.0] * 5)}, 0.25
    )
    assert out.info["c_D"] == pytest.approx(1 / 5)
    assert out.mean[0] == pytest.approx(1.1)


def test_covariance_is_the_weighted_sum_plus_spread():
    fuser = SoftmaxFuser(tau_w=0.05)
    out = fuser.update({"correlative": scan(), "doppler": velocity()}, 0.25)
    w_s, w_d = out.info["w_S"], out.info["w_D"]
    A, B = np.diag([w_s, 1, 1]), np.diag([w_d, 0, 0])
    expected = A @ COV_S @ A + B @ COV_D @ B
    expected[0, 0] += w_s * w_d * (1.1 - 0.9) ** 2
    np.testing.assert_allclose(out.cov, expected, rtol=1e-12)
    assert np.linalg.eigvalsh(out.cov).min() > 0


def test_fuse_ty_uses_max_over_x_and_the_ty_logits():
    ly = [0.0, 2.0, 1.0, 0.0, 0.0]
    out = SoftmaxFuser(fuse_ty=True, tau_w=0.05).update(
        {"correlative": scan(), "doppler": velocity(ty_logits=ly)}, 0.25
    )
    # C_y = max over x = [5, 4]; resized to 5 bins it reads positions −0.3, 0.1, 0.5, 0.9,
    # 1.3 (clamped):
    c_y = [5.0, 4.9, 4.5, 4.1, 4.0]
    c_s = plain_max_softmax(plain_standardise(c_y), 1.0)
    c_d = plain_max_softmax(plain_standardise(ly), 1.2)
    w_s, w_d = plain_weights(c_s, c_d, 0.05)
    assert out.info["c_S_y"] == pytest.approx(c_s, rel=1e-12)
    assert out.info["w_S_y"] == pytest.approx(w_s, rel=1e-9)
    assert out.mean[1] == pytest.approx(w_s * 0.2 + w_d * -0.1, rel=1e-12)


def test_missing_grids_fall_back_to_gaussian_logits():
    out = SoftmaxFuser(tau_w=0.05).update(
        {"correlative": scan(volume=None), "doppler": velocity(logits=None)}, 0.25
    )
    assert out.info["grid_S"] == "gaussian" and out.info["grid_D"] == "gaussian"
    support = np.linspace(-1.0, 5.0, 127)  # the default tx_support
    gs = [math.exp(-((s - 1.1) ** 2) / (2 * 0.04)) for s in support]  # a density profile
    gd = [-((s - 0.9) ** 2) / (2 * 0.02) for s in support]  # logits
    assert out.info["c_S"] == pytest.approx(plain_max_softmax(plain_standardise(gs), 1.0))
    assert out.info["c_D"] == pytest.approx(plain_max_softmax(plain_standardise(gd), 1.2))


def gaussian_logits(mu, var):
    support = np.linspace(-1.0, 5.0, 127)
    return [-((t - mu) ** 2) / (2 * var) for t in support]


def doppler_gaussian(mu, var):
    support = np.linspace(-1.0, 5.0, 127)
    return Estimate(mean=[mu, 0.0, 0.0], cov=np.diag([var, 0.01, UNOBSERVED_VARIANCE]),
                    name="doppler", grids={"tx": ScoreGrid1D(support, gaussian_logits(mu, var))})


def test_gaussian_logits_carry_no_confidence_but_probabilities_do():
    # Standardising is affine: every parabola −(t − μ)²/2σ² has the same standardised
    # shape, so with the paper's "logits" input c_D does not depend on σ.
    f = SoftmaxFuser(tau_w=0.05)
    c = [f.update({"correlative": scan(), "doppler": doppler_gaussian(2.0, v)}, 0.25).info["c_D"]
         for v in (1e-4, 1e-2, 1.0)]
    assert c[0] == pytest.approx(c[1], rel=1e-12) and c[1] == pytest.approx(c[2], rel=1e-12)
    # With "probabilities" the sharper Gaussian is the more confident one, and c_D is
    # max softmax(standardise(softmax(l_x)) / τ_D), computed here by hand.
    g = SoftmaxFuser(tau_w=0.05, velocity_input="probabilities")
    got = [g.update({"correlative": scan(), "doppler": doppler_gaussian(2.0, v)}, 0.25).info["c_D"]
           for v in (1e-4, 1e-2, 1.0)]
    for v, c_d in zip((1e-4, 1e-2, 1.0), got, strict=True):
        logits = gaussian_logits(2.0, v)
        m = max(logits)
        e = [math.exp(x - m) for x in logits]
        p = [x / sum(e) for x in e]
        assert c_d == pytest.approx(plain_max_softmax(plain_standardise(p), 1.2), rel=1e-9)
    assert got[0] > got[1] > got[2]


def test_probabilities_input_hands_a_tunnel_to_a_sharp_gaussian_doppler():
    # A tunnel-like volume: a broad false peak at 4.7 m (as the simulated tunnel gives,
    # c_S ≈ 0.03) against a sharp Doppler Gaussian at 2.0 m (σ ≈ 3 cm).
    sx = np.linspace(-1, 5, 25)
    bump = np.exp(-((sx[:, None] - 4.7) ** 2) / 2.0) * np.array([0.5, 1.0, 0.5])[None, :]
    ridge = ScoreGrid2D(sx, [-0.5, 0.0, 0.5], bump)
    estimates = {"correlative": scan(tx=4.7, volume=ridge), "doppler": doppler_gaussian(2.0, 1e-3)}
    assert SoftmaxFuser().update(estimates, 0.25).mean[0] == pytest.approx(4.7)  # paper: stuck
    out = SoftmaxFuser(velocity_input="probabilities").update(estimates, 0.25)
    assert out.info["w_D"] == pytest.approx(1.0) and out.mean[0] == pytest.approx(2.0)


def test_one_valid_estimate():
    f = SoftmaxFuser()
    only_s = f.update({"correlative": scan(), "doppler": invalid_estimate("doppler", "x")}, 0.25)
    np.testing.assert_array_equal(only_s.mean, scan().mean)
    np.testing.assert_array_equal(only_s.cov, COV_S)
    assert only_s.info == {
        "w_S": 1.0, "w_D": 0.0, "w_correlative": 1.0, "w_doppler": 0.0, "used": "correlative"
    }
    only_d = f.update({"doppler": velocity()}, 0.25)
    np.testing.assert_array_equal(only_d.mean[:2], [0.9, -0.1])
    assert only_d.cov[2, 2] == UNOBSERVED_VARIANCE
    assert only_d.info == {
        "w_S": 0.0, "w_D": 1.0, "w_correlative": 0.0, "w_doppler": 1.0, "used": "doppler"
    }
    np.testing.assert_array_equal(only_d.cov[:2, :2], COV_D[:2, :2])
    none = f.update({"other": scan(name="other")}, 0.25)
    assert not none.valid and "correlative" in none.info["reason"]


def test_configured_names_are_used():
    f = create_fuser("softmax", scan_matcher="sm", velocity="dave", tau_w=0.05)
    out = f.update({"sm": scan(name="sm"), "dave": velocity(name="dave")}, 0.25)
    assert out.info["used"] == "sm+dave" and 0 < out.info["w_S"] < 1


def test_bad_options():
    with pytest.raises(ConfigError, match="tau_w"):
        SoftmaxFuser(tau_w=0)
    with pytest.raises(ConfigError, match="velocity_input"):
        SoftmaxFuser(velocity_input="scores")
    with pytest.raises(ConfigError, match="same estimator"):
        SoftmaxFuser(scan_matcher="a", velocity="a")
    with pytest.raises(ConfigError, match="valid options: scan_matcher"):
        create_fuser("softmax", tau=1.0)


def test_whole_image_profile_is_read_when_the_estimate_has_one():
    # Eq. 4 on the whole image's C_x (grids["cx"], seven shifts here) rather than the
    # search window's volume: resized 7 → 5 bins, standardised, max softmax.
    cx = [0.1, 0.2, 0.3, 0.9, 0.2, 0.1, 0.0]
    grids = {"txy": VOLUME, "cx": ScoreGrid1D(np.arange(7) - 3.0, cx)}
    s = Estimate(mean=[1.1, 0.2, 0.03], cov=COV_S, name="correlative", grids=grids)
    pos = [(j + 0.5) * 7 / 5 - 0.5 for j in range(5)]
    resized = [np.interp(min(max(p, 0), 6), range(7), cx) for p in pos]
    out = SoftmaxFuser().update({"correlative": s, "doppler": velocity()}, 0.25)
    assert out.info["grid_S"] == "cx"
    assert out.info["c_S"] == pytest.approx(plain_max_softmax(plain_standardise(resized), 1.0))
    window = SoftmaxFuser(profile="window").update({"correlative": s, "doppler": velocity()}, 0.25)
    assert window.info["grid_S"] == "txy"
    assert window.info["c_S"] == pytest.approx(plain_max_softmax(plain_standardise(C_X), 1.0))
    with pytest.raises(ConfigError, match="profile"):
        SoftmaxFuser(profile="crop")
