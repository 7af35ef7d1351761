"""The task functions: simulate a log, check a user's log, train a model, score a log.

Each is ``fn(params, deps, workdir) -> result`` (JSON-able), the same whether called
in-process or in a Ray worker. Artefacts go into ``workdir`` (the task's directory);
the task counts as done only once the executor has stored its result, so a file
half-written by an interrupted task is never read: the task is redone from a clean
directory.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from fusionodom.errors import ConfigError
from fusionodom.io import RadarLog
from fusionodom.pipeline import PipelineConfig, Trajectory, ground_truth_trajectory
from fusionodom.pipeline.comparison import compare
from fusionodom.pipeline.health import assess
from fusionodom.pipeline.trajectory import align_relative
from fusionodom.sim import RouteOptions, SensorConfig, write_log

__all__ = ["TASK_FUNCTIONS", "resolve_train_config", "log_path", "row_slug", "FRAMES_FILE"]

FRAMES_FILE = "frames.npz"


def log_path(dep: Mapping[str, Any]) -> Path:
    """The log directory a ``simulate`` or ``log`` dependency produced."""
    p = Path(dep["result"]["log"])
    return p if p.is_absolute() else Path(dep["dir"]) / p


def row_slug(name: str) -> str:
    """A file name for row ``name``."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def _simulate(params: Mapping[str, Any], deps: Mapping, workdir: Path) -> dict[str, Any]:
    summary = write_log(
        workdir / params.get("subdir", "log"),
        route=params["route"],
        duration_s=float(params["duration_s"]),
        seed=int(params["seed"]),
        sensor=SensorConfig(**params["sensor"]),
        options=RouteOptions(**params.get("options", {})),
        force=params.get("force", True),
    )
    return {
        "log": params.get("subdir", "log"),
        "route": params["route"],
        "scans": summary.scans,
        "distance_m": float(summary.distance_m),
    }


def _external_log(params: Mapping[str, Any], deps: Mapping, workdir: Path) -> dict[str, Any]:
    log = RadarLog(params["path"])
    if len(log) != params["scans"]:
        raise ConfigError(
            f"{params['path']}: {len(log)} scans, but {params['scans']} when planned; "
            "the log changed during the benchmark"
        )
    return {"log": params["path"], "route": "", "scans": len(log)}


def _replace_nested(obj: Any, changes: Mapping[str, Any], where: str) -> Any:
    """``obj`` (a dataclass) with nested ``changes`` (dicts descend into dataclass fields)."""
    names = {f.name for f in dataclasses.fields(obj)}
    out = {}
    for k, v in changes.items():
        if k not in names:
            raise ConfigError(f"{where}: no field {k!r}; fields: {sorted(names)}")
        cur = getattr(obj, k)
        if isinstance(v, Mapping) and dataclasses.is_dataclass(cur):
            out[k] = _replace_nested(cur, v, f"{where}.{k}")
        else:
            out[k] = tuple(v) if isinstance(v, list) else v
    return dataclasses.replace(obj, **out)


def resolve_train_config(params: Mapping[str, Any]) -> tuple[Any, dict[str, Any]]:
    """The training config of a ``train`` task: the profile, the overrides, the seed.

    Returns:
        ``(config, plain)``: the config object for :func:`fusionodom.train.fit` and
        its plain-data form (what the task's key hashes).
    """
    from fusionodom.estimators.learned.checkpoint import as_plain
    from fusionodom.train import profile

    model = params["model"]
    task = "dave" if model == "dave" else "mask"
    cfg = profile(task, params["profile"])
    if task == "mask":
        cfg = dataclasses.replace(cfg, mode=model.split(":", 1)[1])
    cfg = _replace_nested(cfg, params.get("overrides", {}), f"{model} overrides")
    cfg = dataclasses.replace(cfg, optim=dataclasses.replace(cfg.optim, seed=int(params["seed"])))
    return cfg, as_plain(cfg)


def _train(params: Mapping[str, Any], deps: Mapping, workdir: Path) -> dict[str, Any]:
    from fusionodom.train import fit

    cfg, plain = resolve_train_config(params)
    if params.get("resolved") not in (None, plain):
        raise ConfigError(
            f"train {params['model']}: the profile's config changed since the task was "
            "planned; plan the benchmark again"
        )
    train = [log_path(d) for r, d in sorted(deps.items()) if r.startswith("train:")]
    val = [log_path(d) for r, d in sorted(deps.items()) if r.startswith("val:")]
    result = fit(
        cfg,
        train,
        val,
        workdir / "model.pt",
        max_minutes=params.get("minutes"),
        max_steps=params.get("steps"),
        progress=False,
    )
    last = {k: v for k, v in (result.history[-1] if result.history else {}).items()
            if k != "step_losses"}
    return {
        "checkpoint": str(Path(result.best).relative_to(workdir)),
        "epochs": int(result.epochs),
        "last_epoch": last,
        "calibration": result.calibration,
        "history": [
            {k: v for k, v in h.items() if k != "step_losses"} for h in result.history
        ],
    }


def _row_config(spec: Mapping[str, Any], deps: Mapping[str, Any]) -> PipelineConfig:
    cfg = PipelineConfig.from_dict(spec["pipeline"])
    models = spec.get("models", {})
    if models:
        from fusionodom.pipeline.config import with_checkpoints

        ckpts = {
            est: str(Path(deps[role]["dir"]) / deps[role]["result"]["checkpoint"])
            for est, role in models.items()
        }
        cfg = with_checkpoints(cfg, ckpts)
    return cfg


def _evaluate(params: Mapping[str, Any], deps: Mapping, workdir: Path) -> dict[str, Any]:
    log = RadarLog(log_path(deps["log"]))
    gt = ground_truth_trajectory(log)
    if gt is None:
        raise ConfigError(f"{log.path}: a test log needs ground truth (gt/radar_odometry.csv)")
    methods = {name: _row_config(spec, deps) for name, spec in params["rows"].items()}
    results = compare(log, methods, progress=False, step=int(params["step"]))
    rows_dir = workdir / "rows"
    rows_dir.mkdir(parents=True, exist_ok=True)
    gt.to_csv(workdir / "ground_truth.csv")
    frames: dict[str, np.ndarray] = {}
    out_rows: dict[str, Any] = {}
    for r in results:
        slug = row_slug(r.name)
        r.trajectory.to_csv(rows_dir / f"{slug}.csv")
        keys, ref, est = align_relative(gt, r.trajectory)
        frames[f"ts__{slug}"] = keys
        frames[f"gt_tx__{slug}"] = ref[:, 0]
        frames[f"tx__{slug}"] = est[:, 0]
        w = [i.get("w_D", np.nan) for i in r.fuser_info]
        if r.config.fuser == "softmax" and len(w) == len(r.trajectory) - 1:
            frames[f"w_D__{slug}"] = np.asarray(w, dtype=float)
            frames[f"w_ts__{slug}"] = r.trajectory.timestamps[1:]
        out_rows[r.name] = {**dict(r.metrics or {}), "health": assess(r.trajectory).to_dict()}
    np.savez(workdir / FRAMES_FILE, t0=np.int64(log.timestamps[0]), **frames)
    return {"log": log.path.name, "rows": out_rows, "frames": FRAMES_FILE}


TASK_FUNCTIONS = {
    "simulate": _simulate,
    "log": _external_log,
    "train": _train,
    "evaluate": _evaluate,
}


def load_row_trajectory(task_dir: str | Path, name: str) -> Trajectory:
    """The trajectory of row ``name`` stored by an evaluate task."""
    return Trajectory.from_csv(Path(task_dir) / "rows" / f"{row_slug(name)}.csv", name=name)
