"""`fusionodom run --set COMPONENT:KEY=VALUE`: nested, dotted options from the command line."""

import pytest

from fusionodom.cli.main import build_parser
from fusionodom.cli.run import build_config
from fusionodom.errors import ConfigError
from fusionodom.pipeline import Pipeline


def _config(*argv):
    return build_config(build_parser().parse_args(["run", "LOG", "--out", "OUT", *argv]))


def test_dotted_keys_reach_the_nested_settings_of_the_built_components():
    cfg = _config(
        "--set", "doppler:fit.seed=7",
        "--set", "correlative:matcher.max_translation_m=6",
        "--set", "fuser:tau_s=0.5",
    )
    assert cfg.estimator_options["doppler"] == {"fit.seed": 7}
    pipe = Pipeline.from_config(cfg)
    assert pipe.estimators["doppler"].config.fit.seed == 7
    assert pipe.estimators["doppler"].config.fit.ransac_iterations == 100  # the rest kept
    assert pipe.estimators["correlative"].config.matcher.max_translation_m == 6.0
    assert pipe.fuser.config.tau_s == 0.5


@pytest.mark.parametrize(
    ("item", "match"),
    [("doppler.fit.seed=1", "COMPONENT:KEY=VALUE"), ("dave:x=1", "neither 'fuser'"),
     ("doppler:seed", "KEY=VALUE")],
)
def test_malformed_or_foreign_items_are_config_errors(item, match):
    with pytest.raises(ConfigError, match=match):
        _config("--set", item)


def test_a_misspelt_key_is_refused_when_the_pipeline_is_built():
    with pytest.raises(ConfigError, match="fit"):
        Pipeline.from_config(_config("--set", "doppler:fit.sed=1"))
