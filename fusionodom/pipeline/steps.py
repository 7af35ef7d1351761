"""``steps.csv``: one row per pipeline step, what each estimator said and how it was fused.

Columns, in order (``docs/results.md`` explains how to read them):

- ``source_radar_timestamp``, ``destination_radar_timestamp``: the two scans matched
  (µs; as in ``odometry.csv``, the Oxford convention: source is the later scan, whose
  pose is given in the earlier, destination, scan's frame);
- per estimator ``<name>``: ``<name>_valid`` (1 or 0), ``<name>_x``, ``<name>_y``,
  ``<name>_yaw`` (the estimate's mean: m, m, rad, the later scan in the earlier one's
  frame) and ``<name>_sx``, ``<name>_sy``, ``<name>_syaw`` (square roots of its
  covariance's diagonal; an unobserved component shows σ = 1000); NaN where invalid;
- ``fuser_valid`` and ``fuser_<key>`` for each number or flag in the fused estimate's
  ``info``: for ``softmax`` ``fuser_w_<name>`` (the weight estimator ``<name>`` got on
  t_x) and ``fuser_c_<name>`` (its confidence c); for ``kalman`` ``fuser_gated_<name>``
  (1 when it was not applied: gated out or set aside in a conflict), ``fuser_nis_<name>``
  and ``fuser_conflict_<name>`` (1 when it disagreed with another estimate beyond the
  gate and was set aside); for ``pose-graph``
  ``fuser_weight_<name>`` (the robust kernel's weight at the solution, 1 = fully used)
  and ``fuser_residual_<name>`` (whitened residual). Text diagnostics are left out.
  A key a step does not report is empty in that row.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np

from fusionodom.core import Estimate
from fusionodom.core.estimate import UNOBSERVED_THRESHOLD
from fusionodom.errors import LogFormatError
from fusionodom.geometry import log as se2_log
from fusionodom.metrics import calibration
from fusionodom.pipeline.trajectory import Trajectory

__all__ = ["ESTIMATE_FIELDS", "StepRecorder", "estimate_columns", "fuser_columns", "step_row"]

#: Per-estimator column suffixes.
ESTIMATE_FIELDS = ("valid", "x", "y", "yaw", "sx", "sy", "syaw")


def estimate_columns(name: str, estimate: Estimate | None) -> dict[str, float]:
    """The ``<name>_*`` columns of one estimate (NaN where missing or invalid)."""
    out = {f"{name}_{f}": math.nan for f in ESTIMATE_FIELDS}
    out[f"{name}_valid"] = 0.0
    if estimate is not None and estimate.valid:
        out[f"{name}_valid"] = 1.0
        for f, v in zip(ESTIMATE_FIELDS[1:], (*estimate.mean, *estimate.std), strict=True):
            out[f"{name}_{f}"] = float(v)
    return out


def fuser_columns(fused: Estimate | None) -> dict[str, float]:
    """``fuser_valid`` and a ``fuser_<key>`` column per numeric or boolean ``info`` entry."""
    out = {"fuser_valid": 1.0 if fused is not None and fused.valid else 0.0}
    for k, v in (fused.info if fused is not None else {}).items():
        if isinstance(v, (bool, np.bool_)):
            out[f"fuser_{k}"] = 1.0 if v else 0.0
        elif isinstance(v, (int, float, np.integer, np.floating)):
            out[f"fuser_{k}"] = float(v)
    return out


def step_row(step: object, estimators: Iterable[str] | None = None) -> dict[str, float]:
    """The ``steps.csv`` row of a :class:`~fusionodom.pipeline.PipelineStep`.

    Empty for the first scan, which matches nothing; ``estimators`` fixes the columns
    (default: the step's own).
    """
    prev = getattr(step, "previous_timestamp", None)
    if prev is None:
        return {}
    estimates: Mapping[str, Estimate] = getattr(step, "estimates", {})
    row: dict[str, float] = {
        "source_radar_timestamp": int(step.timestamp),
        "destination_radar_timestamp": int(prev),
    }
    for n in estimates if estimators is None else estimators:
        row.update(estimate_columns(n, estimates.get(n)))
    row.update(fuser_columns(getattr(step, "fused", None)))
    return row


class StepRecorder:
    """Collects one row per matched step (call it with each ``PipelineStep``), then writes.

    Args:
        estimators: estimator names, in column order.
    """

    def __init__(self, estimators: Iterable[str]) -> None:
        self.estimators = tuple(estimators)
        self.rows: list[dict[str, float]] = []

    def __call__(self, step: object) -> None:
        """Record a :class:`~fusionodom.pipeline.PipelineStep` (the first scan has no row)."""
        row = step_row(step, self.estimators)
        if row:
            self.rows.append(row)

    def columns(self) -> list[str]:
        """Every column any row has, fixed columns first, fuser keys in first-seen order."""
        cols: dict[str, None] = {}
        for r in self.rows:
            cols.update(dict.fromkeys(r))
        return list(cols)

    def write(self, path: str | Path) -> Path:
        """Write ``steps.csv`` (via a temporary file, so a crash leaves no half file)."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        cols = self.columns()
        tmp = p.with_name(p.name + ".tmp")
        with tmp.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(cols)
            for r in self.rows:
                w.writerow([_cell(r.get(c)) for c in cols])
        tmp.replace(p)
        return p

    def column(self, key: str) -> np.ndarray:
        """One column as floats (NaN where a row lacks it), e.g. ``fuser_w_correlative``."""
        return np.array([float(r.get(key, math.nan)) for r in self.rows])

    @classmethod
    def from_csv(cls, path: str | Path) -> StepRecorder:
        """Read a ``steps.csv`` back (estimator names from its ``<name>_valid`` columns)."""
        p = Path(path)
        try:
            with p.open(newline="") as fh:
                reader = csv.DictReader(fh)
                cols = list(reader.fieldnames or [])
                raw = list(reader)
        except OSError as exc:
            raise LogFormatError(f"{p}: cannot read steps.csv ({exc})") from exc
        need = ("source_radar_timestamp", "destination_radar_timestamp")
        if not all(c in cols for c in need):
            raise LogFormatError(f"{p}: not a steps.csv (no {need[0]}/{need[1]} columns)")
        names = [c[: -len("_valid")] for c in cols if c.endswith("_valid") and c != "fuser_valid"]
        rec = cls(names)
        for r in raw:
            row: dict[str, float] = {}
            for c in cols:
                v = r.get(c, "")
                if c in need:
                    row[c] = int(v)
                elif v != "":
                    row[c] = float(v)
            rec.rows.append(row)
        return rec

    def calibration(self, ground_truth: Trajectory) -> dict[str, dict[str, object]]:
        """Per estimator and axis, NEES and 2σ coverage against ``ground_truth``.

        Rows are joined to the ground-truth relative poses by their two timestamps;
        see :mod:`fusionodom.metrics.calibration`. Where an estimator does not observe θ
        its translation is a twist ``v · dt`` (``docs/fusers.md``), so it is scored
        against the twist of the ground truth, ``log(T)``, not against the chord.
        """
        gt = {
            (int(a), int(b)): ground_truth.relative[i]
            for i, (a, b) in enumerate(
                zip(ground_truth.timestamps[:-1], ground_truth.timestamps[1:], strict=True)
            )
        }
        nan3 = np.full(3, math.nan)
        keys = [
            (int(r["destination_radar_timestamp"]), int(r["source_radar_timestamp"]))
            for r in self.rows
        ]
        chord = np.array([gt.get(k, nan3) for k in keys]).reshape(-1, 3)
        twist = se2_log(np.nan_to_num(chord))
        twist[~np.isfinite(chord)] = math.nan
        out: dict[str, dict[str, object]] = {}
        for n in self.estimators:
            mean = np.stack([self.column(f"{n}_{k}") for k in ("x", "y", "yaw")], axis=1)
            std = np.stack([self.column(f"{n}_{k}") for k in ("sx", "sy", "syaw")], axis=1)
            blind = (std[:, 2] ** 2 >= UNOBSERVED_THRESHOLD)[:, None]
            truth = np.where(blind, twist, chord)
            cal = calibration(truth, mean.reshape(-1, 3), std.reshape(-1, 3))
            out[n] = {axis: c.to_dict() for axis, c in cal.items()}
        return out


def _cell(v: float | int | None) -> str:
    if v is None:
        return ""
    if isinstance(v, int):
        return str(v)
    return "nan" if math.isnan(v) else repr(float(v))
