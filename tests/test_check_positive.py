"""errors.check_positive: the shared "must be positive" rule of the options."""

import math

import numpy as np
import pytest

from fusionodom.errors import ConfigError, check_positive
from fusionodom.sim import SensorConfig


@pytest.mark.parametrize("value", [1, 0.5, 1e-300, np.float64(2.0), np.float32(0.5), np.int64(3)])
def test_accepts_finite_numbers_above_zero(value):
    check_positive("x", value)


@pytest.mark.parametrize("value", [0, -1, 0.0, -0.0, math.nan, math.inf, True, "1", None])
def test_refuses_the_rest_naming_the_option_and_the_value(value):
    with pytest.raises(ConfigError, match=r"^opt x must be a positive finite number, got "):
        check_positive("opt x", value)


def test_integer_wants_an_int():
    check_positive("n", 3, integer=True)
    check_positive("n", np.int64(3), integer=True)
    for bad in (3.0, 0, -2, False, np.float64(3.0)):
        with pytest.raises(ConfigError, match="n must be a positive integer"):
            check_positive("n", bad, integer=True)


def test_the_sensor_options_go_through_it():
    with pytest.raises(ConfigError, match="sensor option num_bins must be an integer >= 16, got 0"):
        SensorConfig(num_bins=0)
    with pytest.raises(ConfigError, match="sensor option bin_size_m must be a positive finite"):
        SensorConfig(bin_size_m=math.inf)
