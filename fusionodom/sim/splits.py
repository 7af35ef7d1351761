"""Train / validation / test logs from disjoint seeds and route mixes.

The recipe (``docs/simulator.md``): each split is a list of logs, each a route driven
for ``log_seconds`` with its own seed. Seeds are ``seed_base + split offset + i``
(offsets 1000, 2000, 3000), so no world, drive or traffic is shared between splits:
a seed generates the whole scene. Routes cycle through each split's mix; the tunnel
(the hard, feature-poor case the method is about) is in every split, and the test
split is mostly ``mixed`` and ``tunnel`` drives, as the paper tests on its rural run.

Layout::

    OUT/
      splits.json                  the recipe, the sensor and every log (manifest)
      train/<route>_s<seed>/       one log per entry, in the real Navtech layout
      val/…
      test/…
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

from fusionodom.errors import CheckedSettings, ConfigError, FusionOdomError, check_choice, setting
from fusionodom.io import RadarLog
from fusionodom.sim.routes import check_route_name
from fusionodom.sim.sensor import SensorConfig
from fusionodom.sim.simulate import num_scans, write_log

__all__ = ["SplitSpec", "SplitRecipe", "PlannedLog", "plan_splits", "make_splits", "MANIFEST"]

MANIFEST = "splits.json"
_OFFSETS = {"train": 1000, "val": 2000, "test": 3000}


@dataclass(frozen=True, kw_only=True)
class SplitSpec:
    """One split of the data set.

    Attributes:
        name: ``train``, ``val`` or ``test``.
        routes: route names, cycled over the split's logs.
        minutes: total driving time of the split (min); split into logs.
        log_seconds: length of each log (s); the last one may be shorter.
    """

    name: str
    routes: tuple[str, ...]
    minutes: float
    log_seconds: float = 75.0

    def __post_init__(self) -> None:
        check_choice("split name", self.name, _OFFSETS)
        if not self.routes:
            raise ConfigError(f"split {self.name}: needs at least one route")
        for r in self.routes:
            check_route_name(r)
        if not (self.minutes >= 0 and math.isfinite(self.minutes)):
            raise ConfigError(f"split {self.name}: minutes must be >= 0, got {self.minutes}")
        if not self.log_seconds >= 1.0:
            raise ConfigError(
                f"split {self.name}: log_seconds must be >= 1, got {self.log_seconds}"
            )

    def durations(self) -> list[float]:
        """Seconds of each log: full ``log_seconds`` logs and a shorter last one (≥ 10 s)."""
        total = self.minutes * 60.0
        n_full = int(total // self.log_seconds)
        rest = total - n_full * self.log_seconds
        out = [self.log_seconds] * n_full
        if rest >= 10.0:
            out.append(rest)
        elif rest > 0 and out:
            out[-1] += rest
        elif rest > 0:
            out.append(max(rest, 1.0))
        return out


@dataclass(frozen=True, kw_only=True)
class SplitRecipe(CheckedSettings):
    """The three splits and the seed base.

    Attributes:
        train: the training split (default 10 min: 8 logs of 75 s).
        val: the validation split (default 2 min).
        test: the test split (default 3 min).
        seed_base: added to every seed (make another, disjoint data set).
    """

    train: SplitSpec = field(
        default_factory=lambda: SplitSpec(
            name="train",
            routes=("mixed", "tunnel", "campus", "mixed", "wall", "tunnel", "campus", "mixed"),
            minutes=10.0,
        )
    )
    val: SplitSpec = field(
        default_factory=lambda: SplitSpec(name="val", routes=("mixed", "tunnel"), minutes=2.0)
    )
    test: SplitSpec = field(
        default_factory=lambda: SplitSpec(
            name="test", routes=("mixed", "tunnel", "mixed"), minutes=3.0, log_seconds=90.0
        )
    )
    seed_base: int = setting(0, at_least=0, integer=True)

    def __post_init__(self) -> None:
        super().__post_init__()
        for spec, name in ((self.train, "train"), (self.val, "val"), (self.test, "test")):
            if spec.name != name:
                raise ConfigError(f"the {name} split is named {spec.name!r}")

    @property
    def splits(self) -> tuple[SplitSpec, SplitSpec, SplitSpec]:
        """``(train, val, test)``."""
        return self.train, self.val, self.test


@dataclass(frozen=True)
class PlannedLog:
    """One log of a split.

    Attributes:
        split: ``train``, ``val`` or ``test``.
        route: route name.
        seed: its seed (unique over the whole data set).
        duration_s: driving time (s).
        path: directory relative to the data set's root.
    """

    split: str
    route: str
    seed: int
    duration_s: float
    path: str


def plan_splits(recipe: SplitRecipe) -> list[PlannedLog]:
    """Every log the recipe makes, in order; seeds are disjoint across splits.

    Raises:
        ConfigError: a split has 1000 logs or more (its seeds would run into the next
            split's).
    """
    out = []
    for spec in recipe.splits:
        durations = spec.durations()
        if len(durations) >= 1000:
            raise ConfigError(
                f"split {spec.name}: {len(durations)} logs; at most 999 keep seeds disjoint"
            )
        for i, d in enumerate(durations):
            route = spec.routes[i % len(spec.routes)]
            seed = recipe.seed_base + _OFFSETS[spec.name] + i
            out.append(
                PlannedLog(
                    split=spec.name,
                    route=route,
                    seed=seed,
                    duration_s=float(d),
                    path=f"{spec.name}/{route}_s{seed}",
                )
            )
    seeds = [p.seed for p in out]
    if len(set(seeds)) != len(seeds):  # cannot happen with the offsets above; a guard
        raise ConfigError("split seeds overlap; change seed_base or the split sizes")
    return out


def _complete(path: Path, expected: int) -> bool:
    try:
        log = RadarLog(path)
    except FusionOdomError:
        return False
    return len(log) == expected and log.gt_count == expected - 1 and log.velocity is not None


def make_splits(
    out_dir: str | Path,
    *,
    recipe: SplitRecipe | None = None,
    sensor: SensorConfig | None = None,
    force: bool = False,
    resume: bool = False,
    progress: Callable[[PlannedLog, int, int], None] | None = None,
    write_many: Callable[[list[tuple[PlannedLog, Path]]], None] | None = None,
) -> list[dict[str, object]]:
    """Write every log of the recipe under ``out_dir`` and a ``splits.json`` manifest.

    Args:
        out_dir: the data set's root.
        recipe: what to make (:class:`SplitRecipe` defaults: 10 / 2 / 3 minutes).
        sensor: the radar for every log.
        force: replace logs that already exist.
        resume: skip logs that already exist and are complete (as many scans as
            planned, ground truth for every pair); others are (re)written.
        progress: called as ``progress(log, done_scans, total_scans)`` after each scan.
        write_many: writes the logs to (re)write, ``[(log, path), ...]``, all at once
            (e.g. in parallel: ``make-splits --workers``) instead of one by one here;
            it must honour ``force`` / ``resume`` itself.

    Returns:
        The manifest entries (one per log).

    Raises:
        OutputExistsError: a log exists and neither ``force`` nor ``resume`` is set.
    """
    recipe = recipe or SplitRecipe()
    sensor = sensor or SensorConfig()
    root = Path(out_dir)
    plan = plan_splits(recipe)
    entries = []
    todo = []
    for item in plan:
        path = root / item.path
        n = num_scans(item.duration_s, sensor)
        if resume and _complete(path, n):
            if progress is not None:
                progress(item, n, n)
        elif write_many is not None:
            todo.append((item, path))
        else:
            write_log(
                path,
                route=item.route,
                duration_s=item.duration_s,
                seed=item.seed,
                sensor=sensor,
                force=force or resume,
                progress=None
                if progress is None
                else (lambda d, t, item=item: progress(item, d, t)),
            )
        entries.append({**asdict(item), "scans": n})
    if todo:
        write_many(todo)
    manifest = {
        "recipe": {"seed_base": recipe.seed_base, "splits": [asdict(s) for s in recipe.splits]},
        "sensor": asdict(sensor),
        "logs": entries,
    }
    root.mkdir(parents=True, exist_ok=True)
    (root / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n")
    return entries
