"""Every registered fuser keeps the Fuser contract (fusionodom/fusers/base.py)."""

import numpy as np
import pytest

from fusionodom import create_fuser, list_fusers
from fusionodom.core import Estimate, ScoreGrid2D, gaussian_grid, invalid_estimate
from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.errors import ConfigError
from fusionodom.fusers import Fuser

TX = np.linspace(-1.0, 5.0, 127)
TY = np.linspace(-1.0, 1.0, 127)


def correlative(tx, ty, theta):
    sx, sy = np.linspace(-1.0, 6.0, 57), np.linspace(-1.5, 1.5, 25)
    scores = -((sx[:, None] - tx) ** 2) / 0.02 - (sy[None, :] - ty) ** 2 / 0.02
    cov = np.array([[4e-3, 1e-4, 0.0], [1e-4, 4e-3, 0.0], [0.0, 0.0, 1e-5]])
    return Estimate(mean=[tx, ty, theta], cov=cov, name="correlative",
                    grids={"txy": ScoreGrid2D(sx, sy, scores)})


def doppler(tx, ty):
    cov = np.diag([2e-3, 5e-3, UNOBSERVED_VARIANCE])
    return Estimate(mean=[tx, ty, 0.0], cov=cov, name="doppler",
                    grids={"tx": gaussian_grid(tx, 2e-3, TX), "ty": gaussian_grid(ty, 5e-3, TY)})


FAILURE_STEP = 6  # the scan matcher is 3 m off here


def sequence(n=12, seed=0, with_truth=False):
    """Steps of a drive at ~10 m/s with 4 Hz scans, one scan-matcher failure at step 6."""
    rng = np.random.default_rng(seed)
    steps, truth = [], []
    for k in range(n):
        tx, ty, th = 2.5 + rng.normal(0, 0.05), rng.normal(0, 0.02), 0.01 + rng.normal(0, 0.002)
        sm_tx = tx + (3.0 if k == FAILURE_STEP else 0.0)
        steps.append({"correlative": correlative(sm_tx, ty, th),
                      "doppler": doppler(tx + rng.normal(0, 0.03), ty)})
        truth.append((tx, ty, th))
    return (steps, np.array(truth)) if with_truth else steps


@pytest.fixture(params=list_fusers())
def name(request):
    return request.param


def test_all_four_are_registered():
    assert {"softmax", "kalman", "pose-graph", "none"} <= set(list_fusers())


def test_satisfies_the_protocol(name):
    f = create_fuser(name)
    assert isinstance(f, Fuser)
    assert f.name == name and type(f).registered_name == name


def test_update_shapes_covariance_and_agreement_with_the_truth(name):
    f = create_fuser(name)
    f.reset()
    steps, truth = sequence(with_truth=True)
    for k, (step, true) in enumerate(zip(steps, truth, strict=True)):
        out = f.update(step, 0.25)
        assert isinstance(out, Estimate) and out.valid
        assert out.mean.shape == (3,) and out.cov.shape == (3, 3)
        assert np.all(np.isfinite(out.mean)) and np.all(np.isfinite(out.cov))
        np.testing.assert_allclose(out.cov, out.cov.T, atol=0)
        assert np.linalg.eigvalsh(out.cov).min() > 0
        if k != FAILURE_STEP:
            # The inputs agree to a few cm (Doppler noise 3 cm); so must the fused pose.
            assert np.all(np.abs(out.mean - true) < [0.1, 0.05, 0.005]), (k, out.mean, true)


def test_all_invalid_or_nothing_gives_an_invalid_estimate(name):
    f = create_fuser(name)
    f.update(sequence(1)[0], 0.25)
    bad = {"correlative": invalid_estimate("correlative", "first scan"),
           "doppler": invalid_estimate("doppler", "no modulation")}
    for estimates in (bad, {}):
        out = f.update(estimates, 0.25)
        assert not out.valid and out.name == name and "reason" in out.info


def test_missing_estimator_is_skipped_like_an_invalid_one(name):
    # Dropping an estimator from the mapping and marking it invalid must be the same.
    for dropped in ("correlative", "doppler"):
        missing, invalid = create_fuser(name), create_fuser(name)
        for step in sequence(8, seed=1):
            a = missing.update({k: v for k, v in step.items() if k != dropped}, 0.25)
            b = invalid.update({**step, dropped: invalid_estimate(dropped, "off")}, 0.25)
            assert a.valid == b.valid
            if a.valid:
                np.testing.assert_array_equal(a.mean, b.mean)
                np.testing.assert_array_equal(a.cov, b.cov)
    # With the other estimator still there, every fuser but a passthrough of the dropped
    # one still answers.
    out = create_fuser(name).update({"doppler": sequence(1)[0]["doppler"]}, 0.25)
    assert out.valid == (name != "none")


def test_deterministic_after_reset(name):
    f = create_fuser(name)
    first = [f.update(s, 0.25) for s in sequence(10, seed=2)]
    f.reset()
    second = [f.update(s, 0.25) for s in sequence(10, seed=2)]
    fresh = create_fuser(name)
    third = [fresh.update(s, 0.25) for s in sequence(10, seed=2)]
    for a, b, c in zip(first, second, third, strict=True):
        np.testing.assert_array_equal(a.mean, b.mean)
        np.testing.assert_array_equal(a.cov, b.cov)
        np.testing.assert_array_equal(a.mean, c.mean)


def test_insertion_order_of_estimates_does_not_matter(name):
    f, g = create_fuser(name), create_fuser(name)
    for s in sequence(6, seed=3):
        a = f.update(s, 0.25)
        b = g.update(dict(reversed(list(s.items()))), 0.25)
        np.testing.assert_array_equal(a.mean, b.mean)


def test_unknown_option_is_a_config_error_naming_the_valid_ones(name):
    with pytest.raises(ConfigError, match="valid options"):
        create_fuser(name, no_such_option=1)


def test_package_import_registers_them():
    """A bare ``import fusionodom`` in a fresh interpreter lists the four fusers."""
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-c", "import fusionodom; print(','.join(fusionodom.list_fusers()))"],
        capture_output=True, text=True, check=True,
    ).stdout.strip().split(",")
    assert set(out) == {"softmax", "kalman", "pose-graph", "none"}
