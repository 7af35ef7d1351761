"""errors.check_choice: the shared "must be one of" rule of the options that take a name."""

import numpy as np
import pytest

from fusionodom.errors import ConfigError, check_choice
from fusionodom.fusers.softmax import SoftmaxConfig
from fusionodom.io import RadarConfig
from fusionodom.metrics.odometry import MetricsConfig
from fusionodom.sim import SensorConfig
from fusionodom.sim.routes.options import check_route_name


def test_accepts_each_choice():
    for value in ("even_up", "odd_up"):
        check_choice("chirp", value, ("even_up", "odd_up"))
    check_choice("render_mode", None, (None, "rgb_array"))


@pytest.mark.parametrize("value", ["EVEN_UP", "even_up ", "", None, 0, ["even_up"], np.zeros(2)])
def test_refuses_the_rest_naming_the_option_the_choices_and_the_value(value):
    with pytest.raises(ConfigError) as info:
        check_choice("sensor option chirp", value, ("even_up", "odd_up"))
    assert str(info.value) == (
        f"sensor option chirp must be one of: even_up, odd_up (got {value!r})"
    )


def test_choices_may_be_any_iterable_and_keep_their_order():
    with pytest.raises(ConfigError, match=r"one of: b, a \(got 'c'\)$"):
        check_choice("x", "c", iter(["b", "a"]))
    with pytest.raises(ConfigError, match=r"one of: \(none\)"):
        check_choice("x", "c", ())


def test_the_options_go_through_it():
    cases = [
        (lambda: SensorConfig(byte10="never"), "sensor option byte10 must be one of: valid, chirp"),
        (lambda: RadarConfig(chirp="up"), "RadarConfig.chirp must be one of: even_up, odd_up"),
        (lambda: SoftmaxConfig(resample="cubic"), "softmax fuser option resample must be one of"),
        (lambda: MetricsConfig(normalisation="km"), "MetricsConfig.normalisation must be one of"),
        (lambda: check_route_name("autobahn"), "route (--route) must be one of: wall, tunnel"),
    ]
    for build, message in cases:
        with pytest.raises(ConfigError) as info:
            build()
        assert str(info.value).startswith(message)
