"""resolve_config: flat, nested and dotted overrides of typed configs, and their errors."""

import pytest

from fusionodom import create_estimator, create_fuser
from fusionodom.core.options import parse_assignment, resolve_config
from fusionodom.errors import ConfigError
from fusionodom.estimators.doppler import DopplerConfig, FitSettings
from fusionodom.fusers.kalman import KalmanConfig


def test_nested_mapping_changes_only_the_named_sub_fields():
    cfg = resolve_config(DopplerConfig, None, {"fit": {"seed": 7}}, "doppler")
    assert cfg.fit.seed == 7
    assert cfg.fit.ransac_iterations == FitSettings().ransac_iterations
    assert cfg.radial == DopplerConfig().radial


def test_dotted_keys_reach_two_levels_down_and_merge_with_a_mapping():
    cfg = resolve_config(
        DopplerConfig,
        None,
        {"radial.denoise.z_q": 2.5, "radial": {"min_peak": 0.4}, "fit.seed": 3},
        "doppler",
    )
    assert cfg.radial.denoise.z_q == 2.5 and cfg.radial.denoise.soft is True
    assert cfg.radial.min_peak == 0.4 and cfg.fit.seed == 3


def test_nested_override_applies_on_top_of_a_given_config():
    base = DopplerConfig(fit=FitSettings(seed=5, irls_iterations=3))
    cfg = resolve_config(DopplerConfig, base, {"fit.seed": 9}, "doppler")
    assert (cfg.fit.seed, cfg.fit.irls_iterations) == (9, 3)


def test_through_the_registry_with_the_cli_form():
    key, value = parse_assignment("fit.ransac_iterations=50")
    est = create_estimator("doppler", **{key: value})
    assert est.config.fit.ransac_iterations == 50
    assert parse_assignment("radial.denoise.soft=false") == ("radial.denoise.soft", False)
    assert parse_assignment("mode=full-scan") == ("mode", "full-scan")


def test_unknown_nested_option_names_the_path_and_the_valid_fields():
    with pytest.raises(ConfigError, match=r"'fit'.*ransac_iterations"):
        resolve_config(DopplerConfig, None, {"fit.sed": 1}, "doppler")
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        parse_assignment("fit.seed")


def test_nested_validation_still_runs():
    with pytest.raises(ConfigError, match="min_range_m"):
        create_estimator("doppler", radial={"min_range_m": 50.0, "max_range_m": 10.0})
    with pytest.raises(ConfigError, match="must be a RadialSettings"):
        DopplerConfig(radial=3)


def test_flat_fuser_options_and_the_shared_accel_noise_check():
    assert resolve_config(KalmanConfig, None, {}, "k") == KalmanConfig()
    for name in ("kalman", "pose-graph"):
        with pytest.raises(ConfigError, match=f"{name} fuser option accel_noise"):
            create_fuser(name, accel_noise=(1.0, -1.0, 1.0))
        with pytest.raises(ConfigError, match="accel_noise"):
            create_fuser(name, accel_noise=5)
