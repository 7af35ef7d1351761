"""The estimator contract, checked for every registered estimator.

Each estimator is built by name with its defaults and fed small scans built here:
a feature-rich static scene rendered from two known sensor poses, with alternating
modulation and a Doppler zig-zag for the motion.
"""

from __future__ import annotations

import numpy as np
import pytest
from synthetic_radar import render_scan, rich_scene

import fusionodom
from fusionodom.core import Estimate, ScoreGrid1D, ScoreGrid2D
from fusionodom.estimators.base import Estimator

V = (8.0, 0.5)  # body velocity (m/s)
DT_US = 250_000


@pytest.fixture(scope="module")
def scans():
    sc = rich_scene(7, radius=40.0, n_points=250)
    t0 = 1_700_000_000_000_000
    kw = dict(body_velocity=V, chirp="even_up", bins=900, bin_size=0.0438 * 1.0, azimuths=400)
    p1 = np.array([V[0] * DT_US * 1e-6, V[1] * DT_US * 1e-6, 0.0])
    a = render_scan(sc, [0.0, 0.0, 0.0], t0=t0, seed=1, **kw)
    b = render_scan(sc, p1, t0=t0 + DT_US, seed=2, **kw)
    return a, b


#: Estimators built here with untrained weights (contract checks only, not accuracy).
UNTRAINED = ("dave",)


@pytest.fixture(scope="module")
def estimator_options(tmp_path_factory):
    """Options an estimator needs beyond its defaults: DAVE-NN needs trained weights
    (here a tiny network with its initial weights: the contract, not the accuracy)."""
    from learned_fixtures import tiny_dave

    from fusionodom.estimators.learned import DaveNet, save_checkpoint
    from fusionodom.estimators.learned.checkpoint import as_plain

    cfg = tiny_dave()
    path = tmp_path_factory.mktemp("contract") / "dave.pt"
    save_checkpoint(path, {"kind": "dave", "state_dict": DaveNet(cfg.net).state_dict(),
                           "model": {"net": as_plain(cfg.net), "input": as_plain(cfg.input)}})
    return {"dave": {"checkpoint": str(path)}}


@pytest.fixture(params=fusionodom.list_estimators())
def name(request, estimator_options, monkeypatch):
    opts = estimator_options.get(request.param, {})
    create = fusionodom.create_estimator
    monkeypatch.setattr(fusionodom, "create_estimator",
                        lambda n, **kw: create(n, **{**opts, **kw}))
    return request.param


def _check_estimate(e: Estimate, name: str) -> None:
    assert isinstance(e, Estimate)
    assert e.mean.shape == (3,) and e.cov.shape == (3, 3)
    assert e.name == name
    if e.valid:
        assert np.all(np.isfinite(e.mean)) and np.all(np.isfinite(e.cov))
        np.testing.assert_allclose(e.cov, e.cov.T, rtol=0, atol=1e-12)
        assert np.linalg.eigvalsh(e.cov).min() > 0
    for key, g in e.grids.items():
        assert key in ("tx", "ty", "theta", "txy", "cx", "cy")
        if key == "txy":
            assert isinstance(g, ScoreGrid2D)
            assert g.scores.shape == (g.support_x.size, g.support_y.size)
            assert np.all(np.isfinite(g.scores))
        else:
            assert isinstance(g, ScoreGrid1D)
            assert g.logits.shape == g.support.shape and np.all(np.isfinite(g.logits))


def test_registered_and_protocol(name):
    est = fusionodom.create_estimator(name)
    assert isinstance(est, Estimator)
    assert est.name == name


def test_none_previous_is_invalid_not_a_crash(name, scans):
    est = fusionodom.create_estimator(name)
    e = est.estimate(None, scans[0])
    _check_estimate(e, name)
    assert not e.valid and e.info.get("reason")


def test_valid_shapes_covariance_and_determinism(name, scans):
    a, b = scans
    e1 = fusionodom.create_estimator(name).estimate(a, b)
    _check_estimate(e1, name)
    assert e1.valid, e1.info
    # Deterministic: a fresh instance and a repeated call (now served from caches) agree.
    e2 = fusionodom.create_estimator(name).estimate(a, b)
    est = fusionodom.create_estimator(name)
    est.estimate(a, b)
    e3 = est.estimate(a, b)
    for e in (e2, e3):
        np.testing.assert_array_equal(e.mean, e1.mean)
        np.testing.assert_array_equal(e.cov, e1.cov)
        assert e.grids.keys() == e1.grids.keys()


def test_observed_components_match_the_known_motion(name, scans):
    """Both scans see the same static world; the later one is 2 m forward, 0.125 m right.

    Every estimator observes the translation in this feature-rich, modulated scene, and
    whatever it claims to observe (σ < 1) is within 3σ plus a small floor of the truth.
    """
    if name in UNTRAINED:
        pytest.skip(f"{name} runs here with untrained weights: its accuracy is measured on "
                    "held-out logs (docs/estimators.md, learned estimators)")
    a, b = scans
    e = fusionodom.create_estimator(name).estimate(a, b)
    assert e.valid
    truth = np.array([V[0] * DT_US * 1e-6, V[1] * DT_US * 1e-6, 0.0])
    sd = np.sqrt(np.diag(e.cov))
    assert sd[0] < 0.5 and sd[1] < 0.5, sd
    floor = np.array([0.05, 0.05, 0.005])  # m, m, rad
    observed = sd < 1.0
    err = np.abs(e.mean - truth)
    assert np.all(err[observed] < 3 * sd[observed] + floor[observed]), (e.mean, sd)


def test_unknown_option_is_a_config_error(name):
    with pytest.raises(fusionodom.ConfigError):
        fusionodom.create_estimator(name, no_such_option=1)
