"""``none``: pass one named estimator's estimate through, for baselines."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from fusionodom.core import Estimate, invalid_estimate
from fusionodom.errors import ConfigError
from fusionodom.fusers.configured import ConfiguredFuser
from fusionodom.registry import register_fuser

__all__ = ["PassthroughConfig", "PassthroughFuser"]


@dataclass(frozen=True, kw_only=True)
class PassthroughConfig:
    """Options of the ``none`` fuser.

    Attributes:
        source: the estimator whose estimate is returned unchanged.

    """

    source: str = "correlative"

    def __post_init__(self) -> None:
        if not isinstance(self.source, str) or not self.source:
            raise ConfigError(
                f"fuser 'none' option source must name an estimator, got {self.source!r}"
            )


@register_fuser("none")
class PassthroughFuser(ConfiguredFuser[PassthroughConfig]):
    """Returns ``estimates[source]`` (mean, covariance, grids), renamed ``"none"``.

    Args:
        config: a :class:`PassthroughConfig`; its fields may also be given as keywords.

    """

    name = "none"
    config_class = PassthroughConfig

    @property
    def inputs(self) -> tuple[str, ...]:
        """Estimator names this fuser needs (checked when a pipeline is built)."""
        return (self.config.source,)

    def update(self, estimates: Mapping[str, Estimate], dt: float) -> Estimate:
        """The source's estimate, or an invalid one if it is missing or invalid (``dt`` unused)."""
        src = self.config.source
        e = estimates.get(src)
        if e is None:
            return invalid_estimate(self.name, f"no estimate from {src!r}")
        if not e.valid:
            return invalid_estimate(
                self.name, f"{src!r} gave no valid estimate: {e.info.get('reason', 'no reason')}"
            )
        return Estimate(
            mean=e.mean,
            cov=e.cov,
            name=self.name,
            grids=e.grids,
            info={**e.info, "source": src},
        )
