"""``PipelineConfig``: which estimators and fuser a pipeline uses, by name."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from types import MappingProxyType
from typing import Any

from fusionodom.errors import CheckedSettings, ConfigError, check_choice, setting
from fusionodom.io.datasets import preset_names

__all__ = ["PipelineConfig", "PRIORS", "with_checkpoints", "with_options"]

#: How a step with no usable estimate (or an unobserved component) is filled in.
PRIORS = ("constant-velocity", "zero")


@dataclass(frozen=True, kw_only=True)
class PipelineConfig(CheckedSettings):
    """Names and options of a pipeline's parts.

    Attributes:
        estimators: registered estimator names, in the order they run.
        fuser: registered fuser name.
        estimator_options: per estimator name, keyword options for its constructor.
        fuser_options: keyword options for the fuser's constructor.
        prior: motion prior used to coast: ``constant-velocity`` repeats the last
            fused velocity, ``zero`` assumes no motion.
        dataset: a dataset preset (``oxford``, ``boreas``, ``rdd``, ``sim``) for logs
            without ``radar_config.json`` (docs/datasets.md); ``--dataset`` overrides it.

    """

    estimators: tuple[str, ...] = ("correlative", "doppler")
    fuser: str = "softmax"
    estimator_options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    fuser_options: Mapping[str, Any] = field(default_factory=dict)
    prior: str = setting("constant-velocity", choices=PRIORS)
    dataset: str | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        ests = self.estimators
        if isinstance(ests, str):
            ests = tuple(e.strip() for e in ests.split(",") if e.strip())
        ests = tuple(ests)
        if not ests:
            raise ConfigError("a pipeline needs at least one estimator (--estimators)")
        if len(set(ests)) != len(ests):
            raise ConfigError(f"estimator names repeat: {list(ests)}")
        if self.dataset is not None:
            check_choice("dataset", self.dataset, preset_names())
        unknown = set(self.estimator_options) - set(ests)
        if unknown:
            raise ConfigError(
                f"estimator_options for {sorted(unknown)}, which are not in estimators {list(ests)}"
            )
        fuser_options = dict(self.fuser_options)
        if self.fuser == "none" and "source" not in fuser_options:
            # 'none' passes one estimator through: with one, it is that one; with several,
            # silently taking a default would run the others for nothing.
            if len(ests) > 1:
                raise ConfigError(
                    f"fuser 'none' passes one estimator through, but {list(ests)} are "
                    'configured; name it (fuser_options {"source": ...}) or give one estimator'
                )
            fuser_options["source"] = ests[0]
        object.__setattr__(self, "fuser_options", fuser_options)
        object.__setattr__(self, "estimators", ests)
        object.__setattr__(
            self,
            "estimator_options",
            MappingProxyType({k: dict(v) for k, v in self.estimator_options.items()}),
        )
        object.__setattr__(self, "fuser_options", MappingProxyType(dict(self.fuser_options)))

    def __reduce__(self) -> tuple:
        # The read-only mapping views do not pickle; rebuild from plain data.
        return (_rebuild_config, (self.to_dict(),))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "config") -> PipelineConfig:
        """Build from a mapping (e.g. a parsed JSON file); unknown keys are an error."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"{where}: unknown keys {unknown}; allowed: {sorted(known)}")
        d = dict(data)
        try:
            if "estimators" in d and not isinstance(d["estimators"], str):
                d["estimators"] = tuple(d["estimators"])
            return cls(**d)
        except (TypeError, AttributeError) as exc:
            # Values of the wrong JSON type (a number for a list, a list for an object).
            raise ConfigError(
                f"{where}: {exc}; estimators is a list of names (or a comma-separated "
                "string), estimator_options and fuser_options are objects"
            ) from exc

    @classmethod
    def from_file(cls, path: str | Path) -> PipelineConfig:
        """Read a JSON pipeline config file."""
        p = Path(path)
        try:
            data = json.loads(p.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ConfigError(f"{p}: cannot read a JSON pipeline config ({exc})") from exc
        if not isinstance(data, dict):
            raise ConfigError(f"{p}: expected a JSON object")
        return cls.from_dict(data, where=str(p))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable form."""
        return {
            "estimators": list(self.estimators),
            "fuser": self.fuser,
            "estimator_options": {k: dict(v) for k, v in self.estimator_options.items()},
            "fuser_options": dict(self.fuser_options),
            "prior": self.prior,
            "dataset": self.dataset,
        }


def with_checkpoints(config: PipelineConfig, checkpoints: Mapping[str, str]) -> PipelineConfig:
    """``config`` with trained weights given to its estimators, ``{name: path}``.

    Each estimator class names the option its checkpoint goes to
    (``checkpoint_option``: ``checkpoint`` for ``dave``, ``mask`` for ``correlative``).

    Raises:
        ConfigError: a name that is not one of the pipeline's estimators, or an
            estimator that takes no checkpoint.
    """
    from fusionodom.registry import ESTIMATORS

    opts = {k: dict(v) for k, v in config.estimator_options.items()}
    for name, path in checkpoints.items():
        if name not in config.estimators:
            raise ConfigError(
                f"--checkpoint {name}=...: {name!r} is not among the estimators "
                f"{list(config.estimators)}; add it to --estimators"
            )
        key = getattr(ESTIMATORS.get(name), "checkpoint_option", None)
        if key is None:
            raise ConfigError(f"--checkpoint {name}=...: estimator {name!r} takes no checkpoint")
        opts.setdefault(name, {})[key] = str(path)
    return PipelineConfig.from_dict({**config.to_dict(), "estimator_options": opts})


def _rebuild_config(data: dict[str, Any]) -> PipelineConfig:
    return PipelineConfig.from_dict(data)


def with_options(config: PipelineConfig, items: list[str]) -> PipelineConfig:
    """``config`` with ``COMPONENT:KEY=VALUE`` options on top (``fusionodom run --set``).

    ``COMPONENT`` is one of the pipeline's estimators or ``fuser``; ``KEY`` may be
    dotted for a nested setting (``doppler:fit.seed=1``, ``correlative:matcher.
    max_translation_m=6``, ``fuser:tau_s=0.5``); ``VALUE`` is JSON when it parses,
    else text. The component's own config checks the key and the value when the
    pipeline is built, so a misspelt key is an error listing the valid ones.

    Raises:
        ConfigError: no ``:``, no ``=``, or a component that is not in the pipeline.
    """
    from fusionodom.core.options import parse_assignment

    est = {k: dict(v) for k, v in config.estimator_options.items()}
    fus = dict(config.fuser_options)
    for item in items:
        who, sep, rest = item.partition(":")
        who = who.strip()
        if not sep:
            raise ConfigError(f"--set {item!r} must look like COMPONENT:KEY=VALUE")
        key, value = parse_assignment(rest)
        if who == "fuser":
            fus[key] = value
        elif who in config.estimators:
            est.setdefault(who, {})[key] = value
        else:
            raise ConfigError(
                f"--set {item!r}: {who!r} is neither 'fuser' nor one of the estimators "
                f"{list(config.estimators)}"
            )
    return PipelineConfig.from_dict(
        {**config.to_dict(), "estimator_options": est, "fuser_options": fus}
    )
