import numpy as np
import pytest

from fusionodom.core import (
    Estimate,
    ScoreGrid1D,
    ScoreGrid2D,
    gaussian_grid,
    grid_moments,
    invalid_estimate,
    softmax,
)
from fusionodom.errors import ConfigError, EstimateError, LogFormatError


def test_scan_is_frozen_and_float_power(scan_factory):
    s = scan_factory()
    assert s.num_azimuths == 64 and s.num_bins == 128
    with pytest.raises(ValueError):
        s.power[0, 0] = 1
    with pytest.raises(AttributeError):
        s.timestamp = 3  # type: ignore[misc]
    pf = s.power_float
    assert pf.dtype == np.float32 and pf.max() <= 1.0
    np.testing.assert_array_equal(pf * 255, s.power.astype(np.float32))
    np.testing.assert_allclose(s.ranges[:2], [0.125, 0.375])
    assert s.has_doppler


def test_scan_validates_shapes(scan_factory):
    s = scan_factory()
    with pytest.raises(LogFormatError, match="azimuth"):
        type(s)(
            power=s.power,
            azimuths=s.azimuths[:-1],
            timestamps=s.timestamps,
            chirp=s.chirp,
            bin_size_m=1.0,
            range_offset_m=0.0,
            doppler_beta_s=0.049,
            timestamp=1,
        )
    with pytest.raises(LogFormatError, match="uint8"):
        type(s)(
            power=s.power.astype(float),
            azimuths=s.azimuths,
            timestamps=s.timestamps,
            chirp=s.chirp,
            bin_size_m=1.0,
            range_offset_m=0.0,
            doppler_beta_s=0.049,
            timestamp=1,
        )


def test_softmax_and_moments_closed_form():
    np.testing.assert_allclose(softmax([0.0, np.log(3.0)]), [0.25, 0.75])
    support = np.array([0.0, 1.0])
    m, v = grid_moments(support, [0.0, np.log(3.0)])
    assert m == pytest.approx(0.75)
    assert v == pytest.approx(0.75 * 0.25 + 1.0 / 12.0)


def test_gaussian_grid_round_trip():
    support = np.linspace(-1, 5, 127)
    g = gaussian_grid(1.7, 0.2**2, support)
    m, v = g.moments()
    step = support[1] - support[0]
    assert m == pytest.approx(1.7, abs=1e-6)
    assert v == pytest.approx(0.04 + step**2 / 12, rel=1e-3)


def test_grid_validation_and_2d_reductions():
    with pytest.raises(ConfigError):
        ScoreGrid1D(np.array([0.0, 0.0, 1.0]), np.zeros(3))
    with pytest.raises(ConfigError):
        ScoreGrid1D(np.arange(3.0), np.zeros(4))
    g = ScoreGrid2D(np.arange(3.0), np.arange(2.0), np.array([[0, 5], [1, 2], [7, 0.0]]))
    np.testing.assert_array_equal(g.max_over_y().logits, [5, 2, 7])
    np.testing.assert_array_equal(g.max_over_x().logits, [7, 5])
    r = ScoreGrid1D(np.array([0.0, 2.0]), np.array([0.0, 2.0])).resample([0.0, 1.0, 2.0])
    np.testing.assert_allclose(r.logits, [0, 1, 2])


def test_estimate_checks_and_freezes():
    e = Estimate(mean=[1, 2, 0.1], cov=np.diag([1.0, 2.0, 3.0]), name="x")
    np.testing.assert_allclose(e.std, np.sqrt([1, 2, 3]))
    with pytest.raises(ValueError):
        e.mean[0] = 5
    # A malformed Estimate is an estimator's bug: EstimateError, not a user ConfigError.
    with pytest.raises(EstimateError, match="positive definite"):
        Estimate(mean=[0, 0, 0], cov=np.diag([1.0, 0.0, 1.0]), name="x")
    with pytest.raises(EstimateError, match="non-finite"):
        Estimate(mean=[np.nan, 0, 0], cov=np.eye(3), name="x")
    bad = invalid_estimate("x", "first scan")
    assert not bad.valid and bad.info["reason"] == "first scan"


def test_estimate_from_gaussian_grids():
    e = Estimate.from_gaussian(
        [1.0, 0.1, 0.0], np.diag([0.01, 0.04, 1.0]), "g", supports={"tx": np.linspace(-1, 5, 127)}
    )
    m, _ = e.grid_1d("tx").moments()
    assert m == pytest.approx(1.0, abs=1e-6)
    assert e.grid_1d("ty") is None


def test_results_pickle_round_trip():
    import pickle

    from fusionodom.pipeline import PipelineConfig, Trajectory

    e = Estimate(
        mean=[1, 2, 0.1],
        cov=np.eye(3),
        name="x",
        grids={"tx": gaussian_grid(1.0, 0.1, np.linspace(-1, 5, 11))},
        info={"vx": 4.0},
    )
    b = pickle.loads(pickle.dumps(e))
    np.testing.assert_array_equal(b.mean, e.mean)
    np.testing.assert_array_equal(b.grids["tx"].logits, e.grids["tx"].logits)
    assert b.info["vx"] == 4.0
    t = Trajectory(timestamps=[0, 1, 2], relative=np.ones((2, 3)), estimates={"a": np.ones((2, 3))})
    tb = pickle.loads(pickle.dumps(t))
    np.testing.assert_array_equal(tb.estimates["a"], t.estimates["a"])
    c = PipelineConfig(estimator_options={"doppler": {"x": 1}}, estimators=("doppler",))
    assert pickle.loads(pickle.dumps(c)) == c


def test_gaussian_grid_with_outlier_floor_is_a_mixture():
    support = np.linspace(-1, 5, 127)
    g = gaussian_grid(2.0, 0.01, support, outlier=0.1)
    p = g.probabilities()
    pure = softmax(-0.5 * (support - 2.0) ** 2 / 0.01)
    np.testing.assert_allclose(p, 0.9 * pure + 0.1 / 127, rtol=1e-12)
    with pytest.raises(ConfigError):
        gaussian_grid(0.0, 1.0, support, outlier=1.0)
