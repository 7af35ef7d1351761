"""What a benchmark run is: typed config and the ``cpu`` / ``paper`` profiles.

Choices, each a field:

- **Seeds.** Seed ``s`` is a whole replicate: its own simulated data set (split seeds
  ``seed_base + 10000 s + 1000/2000/3000 + i``, so no world is shared between seeds or
  splits) and its own training seed. The spread over seeds is therefore the spread of
  data *and* training. With the user's own logs only the training seed changes.
- **Training budget** per model and seed: the training profile's ``epochs``
  (``mask_overrides`` / ``dave_overrides``), ``train_minutes`` of wall clock or
  ``train_steps`` optimiser steps, whichever ends first. An epoch or step budget
  makes a rerun bit-identical and the seeds comparable; a minutes budget fits a
  deadline, but the number of steps then depends on the machine's load (a busy
  machine once left a model a fraction of one epoch). ``cpu``: 3 epochs for each
  mask and 16 for DAVE-NN, what 3 minutes gave each on the quiet 2-core machine at
  ``--workers 2`` (``docs/results.md``, Table II), so ``--seeds 3 --workers 2``
  spends about 25 minutes training there.
- **Raw scan matching on the masks' images.** The training-free ``correlative`` rows
  (``raw`` and its fusions) match the same Cartesian images the masks are trained on
  (``cpu``: 128 px at 0.5 m/px; ``paper``: 255 px at 0.5 m/px, as the paper's G), so
  ``raw`` against a mask row measures the mask alone.
- **Splits** (``cpu``): 4 minutes of training logs (mixed, tunnel, campus, wall, 60 s
  each), 1 minute of validation (tunnel, mixed, 30 s each) and 2 minutes of test logs
  (tunnel, mixed, campus, 40 s each: the feature-poor case, both, and the
  feature-rich case) per seed, at the full CTS350-X size. ``paper``: the
  :class:`~fusionodom.sim.splits.SplitRecipe` defaults (10 / 2 / 3 minutes).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from fusionodom.errors import CheckedSettings, ConfigError, check_choice, setting
from fusionodom.sim.sensor import SensorConfig
from fusionodom.sim.splits import SplitRecipe, SplitSpec

__all__ = ["BenchmarkConfig", "PROFILES", "benchmark_profile", "SEED_STRIDE"]

PROFILES = ("cpu", "paper")

#: Seed ``s`` of the benchmark uses split seeds from ``seed_base + SEED_STRIDE * s``.
SEED_STRIDE = 10000


@dataclass(frozen=True, kw_only=True)
class BenchmarkConfig(CheckedSettings):
    """A benchmark: data, models, rows and scoring.

    Attributes:
        profile: ``cpu`` or ``paper``: the training profile of the learned models
            (``fusionodom train --profile``) and the defaults below.
        seeds: number of seeds (replicates), 0 … seeds − 1.
        recipe: the simulated splits of one seed (its ``seed_base`` is the base of
            seed 0).
        sensor: the simulated radar.
        train_logs: the user's training logs (absolute paths); with ``test_logs``
            nothing is simulated.
        val_logs: the user's validation logs.
        test_logs: the user's test logs (never trained or tuned on).
        learned: train the masks and DAVE-NN and score their rows; ``False`` scores
            the training-free rows only.
        train_minutes: wall-clock budget of each training (min), or ``None``.
        train_steps: optimiser-step budget of each training, or ``None``.
        mask_overrides: nested field changes to the profile's mask training config
            (e.g. ``{"net": {"backbone": "resnet10t"}}``).
        dave_overrides: the same for DAVE-NN.
        estimator_options: options of the estimators by name (e.g.
            ``{"correlative": {"cart_pixels": 128}}``), for every row where that
            estimator runs, with or without a trained model (a trained mask refuses an
            option that contradicts the settings it was trained with).
        step: KITTI segment start step (frames). A frame is catastrophic when its
            ``|t_x error|`` exceeds 1 m, as in ``fusionodom run``.
    """

    option_label: ClassVar[str] = "benchmark"

    profile: str = setting("cpu", choices=PROFILES)
    seeds: int = setting(3, above=0, integer=True)
    recipe: SplitRecipe = field(default_factory=SplitRecipe)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    train_logs: tuple[str, ...] = ()
    val_logs: tuple[str, ...] = ()
    test_logs: tuple[str, ...] = ()
    learned: bool = True
    train_minutes: float | None = setting(None, above=0, optional=True)
    train_steps: int | None = setting(None, above=0, integer=True, optional=True)
    mask_overrides: Mapping[str, Any] = field(default_factory=dict)
    dave_overrides: Mapping[str, Any] = field(default_factory=dict)
    estimator_options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    step: int = setting(1, above=0, integer=True)

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("train_logs", "val_logs", "test_logs"):
            object.__setattr__(self, name, tuple(str(p) for p in getattr(self, name)))
        if self.test_logs and self.learned and not (self.train_logs and self.val_logs):
            raise ConfigError(
                "--logs-test with learned rows needs --logs-train and --logs-val too "
                "(or --no-learned for the training-free rows only)"
            )
        if (self.train_logs or self.val_logs) and not self.test_logs:
            raise ConfigError("--logs-train/--logs-val need --logs-test (the logs to score)")
        # Plain copies (not read-only views, which neither pickle nor deep-copy).
        object.__setattr__(self, "mask_overrides", dict(self.mask_overrides))
        object.__setattr__(self, "dave_overrides", dict(self.dave_overrides))
        object.__setattr__(
            self, "estimator_options", {k: dict(v) for k, v in self.estimator_options.items()}
        )

    @property
    def simulated(self) -> bool:
        """Whether the logs are simulated (no ``test_logs`` given)."""
        return not self.test_logs

    def recipe_for_seed(self, seed: int) -> SplitRecipe:
        """The splits of seed ``seed`` (disjoint from every other seed's)."""
        return dataclasses.replace(
            self.recipe, seed_base=self.recipe.seed_base + SEED_STRIDE * int(seed)
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON), for ``results.json`` and the run record."""
        return dataclasses.asdict(self)


def _scan_matching(profile: str) -> dict[str, Any]:
    """Scan-matching options of the paper's rows: the masks' image, and no Doppler.

    The same image and de-skew settings as the profile's mask training
    (``fusionodom.train.profile("mask", profile)``; ``tests/test_benchmark.py`` checks
    they agree), so ``raw`` against a mask row measures the mask alone. Every row
    matches with the estimator's default matcher: the ``cpu`` mask training's coarser
    matcher (180 angles, no 180° disambiguation, chosen for training speed) made the raw
    matcher fail on most campus frames when used at inference too (79 % in a first
    full run). The correlative estimator's default de-skew takes each scan's velocity
    from its own Doppler fit (``velocity_source="auto"``); the paper's ``raw`` and mask
    baselines use no Doppler, so they de-skew with the matcher's own previous estimate.
    """
    # τ_p as fitted for the matcher at 0.5 m/px (docs/results.md): the estimator's
    # default (0.0015) is fitted at its own finer default grid.
    if profile == "paper":
        return {
            "cart_pixels": 255,
            "cart_resolution_m": 0.5,
            "covariance_temperature": 0.002,
            "deskew": {"velocity_source": "previous"},
        }
    # With the refine pass (the estimator's default, and the cpu mask profile's):
    # without it, de-skewing with the previous estimate feeds a failed frame's motion
    # into the next image and the matcher diverges (campus test log of seed 0 at 128 px:
    # 75.9 % and 113 of 159 frames catastrophic without refine, 2.28 % and 0 with it).
    return {
        "cart_pixels": 128,
        "cart_resolution_m": 0.5,
        "covariance_temperature": 0.002,
        "deskew": {"velocity_source": "previous"},
    }


def benchmark_profile(name: str, **changes: Any) -> BenchmarkConfig:
    """The defaults of profile ``name`` with ``changes`` applied (keyword fields)."""
    check_choice("profile (--profile)", name, PROFILES)
    if name == "paper":
        base = BenchmarkConfig(
            profile="paper",
            estimator_options={"correlative": _scan_matching("paper")},
        )
    else:
        base = BenchmarkConfig(
            profile="cpu",
            recipe=SplitRecipe(
                train=SplitSpec(name="train", routes=("mixed", "tunnel", "campus", "wall"),
                                minutes=4.0, log_seconds=60.0),
                val=SplitSpec(name="val", routes=("tunnel", "mixed"), minutes=1.0,
                              log_seconds=30.0),
                test=SplitSpec(name="test", routes=("tunnel", "mixed", "campus"), minutes=2.0,
                               log_seconds=40.0),
            ),
            # The budget in epochs, not minutes (module docstring).
            mask_overrides={"optim": {"epochs": 3}},
            dave_overrides={"optim": {"epochs": 16}},
            estimator_options={"correlative": _scan_matching("cpu")},
        )
    return dataclasses.replace(base, **changes)
