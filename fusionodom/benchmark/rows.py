"""The rows of the comparison: the paper's Table II and the project's own.

Each row is a pipeline (estimators, fuser) and, for learned rows, which trained model
each estimator takes: ``mask:<variant>`` (the masking network G trained on that input
variant, given to ``correlative``) or ``dave`` (DAVE-NN). Beside the paper's rows, its
numbers on the *real* RDD (Table II of Rennie et al.: translational %, rotational
°/km); the simulated benchmark is not that data set, so they are context, not targets.

A row may name a :class:`SensorVariant` (``Row.sensor``): its models are trained and
its scores measured on logs simulated with the same recipe (routes, seeds, durations,
so the same worlds and drives: a paired comparison) by a changed sensor.
``no-doppler-400`` is the paper's sensor *without* Doppler modulation, so it runs on
:data:`UNMODULATED` logs; on the modulated logs of the other rows its image would be
exactly ``full-scan``'s.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from fusionodom.estimators.correlative import CORRELATIVE_MODES

__all__ = [
    "Row",
    "ROWS",
    "MASK_VARIANTS",
    "SensorVariant",
    "UNMODULATED",
    "rows_for",
    "model_roles",
    "sensor_variants",
]

#: The four input variants of the masking network (the paper's baselines + its method).
MASK_VARIANTS = CORRELATIVE_MODES


@dataclass(frozen=True, kw_only=True)
class SensorVariant:
    """Simulated logs of a changed sensor, beside the benchmark's own.

    Attributes:
        name: a short tag, appended to the log names (``test/mixed_s13001_nomod``).
        overrides: :class:`~fusionodom.sim.SensorConfig` field changes.
        description: what the logs are, for the report.
    """

    name: str
    overrides: Mapping[str, Any]
    description: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "overrides", MappingProxyType(dict(self.overrides)))


#: The sensor without up/down chirp modulation (the paper's ``no-doppler-400`` sensor).
UNMODULATED = SensorVariant(
    name="nomod",
    overrides={"doppler_beta_s": 0.0},
    description="unmodulated logs: the same routes, seeds and durations simulated by the "
    "sensor without up/down chirp modulation (doppler_beta_s = 0: no zig-zag, byte 10 a "
    "valid flag, chirp none)",
)


@dataclass(frozen=True, kw_only=True)
class Row:
    """One method of the comparison.

    Attributes:
        name: the row's label (the paper's where it has one).
        description: what the row is, for the table.
        estimators: registered estimator names.
        fuser: registered fuser name (``none``: the single estimator passed through).
        fuser_options: options of the fuser.
        models: estimator name → the trained model it uses (``mask:<variant>``,
            ``dave``); empty for training-free rows.
        paper: ``(translational %, rotational °/km)`` of Table II on the real RDD, or
            ``None`` where the paper has no such row.
        group: ``paper`` or ``project`` (the rows the paper does not have).
        sensor: the simulated logs its models are trained and it is scored on:
            ``None`` for the benchmark's own sensor, else a :class:`SensorVariant`.
            With the user's own logs (nothing simulated) rows with a variant are left
            out.
    """

    name: str
    description: str
    estimators: tuple[str, ...]
    fuser: str
    fuser_options: Mapping[str, Any] = field(default_factory=dict)
    models: Mapping[str, str] = field(default_factory=dict)
    paper: tuple[float, float] | None = None
    group: str = "project"
    sensor: SensorVariant | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "fuser_options", MappingProxyType(dict(self.fuser_options)))
        object.__setattr__(self, "models", MappingProxyType(dict(self.models)))

    @property
    def learned(self) -> bool:
        """Whether the row needs a trained model."""
        return bool(self.models)

    def pipeline_dict(
        self, estimator_options: Mapping[str, Mapping[str, Any]] | None = None
    ) -> dict[str, Any]:
        """The row's pipeline config (without checkpoint paths), as plain data.

        Args:
            estimator_options: options by estimator name, given to the row's estimators,
                those with a trained model too (the settings a checkpoint records must
                agree with them: a trained mask refuses a contradicting option by name).
        """
        opts = dict(self.fuser_options)
        if self.fuser == "none":
            opts.setdefault("source", self.estimators[0])
        est_opts = {
            n: dict(o)
            for n, o in (estimator_options or {}).items()
            if n in self.estimators
        }
        return {
            "estimators": list(self.estimators),
            "fuser": self.fuser,
            "estimator_options": est_opts,
            "fuser_options": opts,
        }


_MASK2 = {"correlative": "mask:2-channel-doppler"}
_DAVE_SOFTMAX = {"velocity": "dave"}

ROWS: tuple[Row, ...] = (
    Row(name="raw", description="scan matching, no mask", estimators=("correlative",),
        fuser="none", paper=(58.35, 34.83), group="paper"),
    # The paper reports no-doppler-400 on the RRCD only (a sensor without modulation).
    Row(name="no-doppler-400",
        description="scan matching, mask G on no-doppler-400, trained and scored on "
        "unmodulated logs (no chirp zig-zag)", estimators=("correlative",), fuser="none",
        models={"correlative": "mask:no-doppler-400"}, group="paper", sensor=UNMODULATED),
    *(
        Row(name=v, description=f"scan matching, mask G on {v}", estimators=("correlative",),
            fuser="none", models={"correlative": f"mask:{v}"}, paper=p, group="paper")
        for v, p in (
            ("no-doppler-200", (28.03, 32.19)),
            ("full-scan", (19.20, 35.96)),
            ("2-channel-doppler", (5.98, 35.83)),
        )
    ),
    Row(name="fused", description="2-channel mask + DAVE-NN, softmax",
        estimators=("correlative", "dave"), fuser="softmax", fuser_options=_DAVE_SOFTMAX,
        models={**_MASK2, "dave": "dave"}, paper=(4.59, 35.83), group="paper"),
    Row(name="doppler", description="training-free Doppler velocity alone",
        estimators=("doppler",), fuser="none"),
    Row(name="dave", description="DAVE-NN alone (forward motion; no rotation)",
        estimators=("dave",), fuser="none", models={"dave": "dave"}),
    Row(name="2-channel-doppler+doppler", description="2-channel mask + Doppler, softmax",
        estimators=("correlative", "doppler"), fuser="softmax", models=_MASK2),
    Row(name="kalman", description="2-channel mask + DAVE-NN, Kalman filter",
        estimators=("correlative", "dave"), fuser="kalman",
        models={**_MASK2, "dave": "dave"}),
    Row(name="pose-graph", description="2-channel mask + DAVE-NN, pose graph",
        estimators=("correlative", "dave"), fuser="pose-graph",
        models={**_MASK2, "dave": "dave"}),
    Row(name="raw+doppler", description="raw scan matching + Doppler, softmax",
        estimators=("correlative", "doppler"), fuser="softmax"),
    Row(name="raw+doppler kalman", description="raw scan matching + Doppler, Kalman filter",
        estimators=("correlative", "doppler"), fuser="kalman"),
    Row(name="raw+doppler pose-graph", description="raw scan matching + Doppler, pose graph",
        estimators=("correlative", "doppler"), fuser="pose-graph"),
    # The reference of no-doppler-400: the raw matcher on the same unmodulated logs.
    Row(name="raw (unmodulated)", description="scan matching, no mask, on unmodulated logs",
        estimators=("correlative",), fuser="none", sensor=UNMODULATED),
)


def rows_for(learned: bool) -> tuple[Row, ...]:
    """Every row, or only the training-free ones."""
    return tuple(r for r in ROWS if learned or not r.learned)


def sensor_variants(rows: tuple[Row, ...]) -> tuple[SensorVariant | None, ...]:
    """The sensors the rows need: ``None`` (the benchmark's own) first, then in row order."""
    out: list[SensorVariant | None] = []
    for r in sorted(rows, key=lambda r: r.sensor is not None):
        if r.sensor not in out:
            out.append(r.sensor)
    return tuple(out)


def model_roles(rows: tuple[Row, ...]) -> tuple[str, ...]:
    """The trained models the rows need (``mask:<variant>``, ``dave``), in a fixed order."""
    need = {m for r in rows for m in r.models.values()}
    order = [f"mask:{v}" for v in MASK_VARIANTS] + ["dave"]
    return tuple(m for m in order if m in need)
