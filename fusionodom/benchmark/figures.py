"""The benchmark's figures: the paper's Figs. 4–6 and the softmax weight per frame.

Drawn from what the evaluate tasks stored (per-row odometry CSVs and ``frames.npz``),
for one seed's test log; each PNG is written to a temporary name and renamed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from fusionodom.benchmark.plan import BenchmarkPlan, EvalItem  # noqa: E402
from fusionodom.benchmark.store import TaskStore  # noqa: E402
from fusionodom.benchmark.tasks import FRAMES_FILE, load_row_trajectory, row_slug  # noqa: E402
from fusionodom.io.atomic import atomic_path  # noqa: E402
from fusionodom.pipeline import Trajectory  # noqa: E402
from fusionodom.viz.plots import plot_forward_signal, plot_trajectories  # noqa: E402

__all__ = ["write_figures", "FORWARD_ROWS"]

#: The rows of the forward-motion figure (the paper's Figs. 4 and 5), when present.
FORWARD_ROWS = ("raw", "2-channel-doppler", "dave", "fused", "doppler", "raw+doppler")


def _atomic_png(path: Path, draw: Callable[[Path], object]) -> Path:
    with atomic_path(path, suffix=".png") as tmp:
        draw(tmp)
    return path


def _frames(item: EvalItem, store: TaskStore) -> tuple[dict[str, np.ndarray], dict[str, Path]]:
    """Per-frame arrays of every row scored on ``item``, and each row's task dir."""
    data: dict[str, np.ndarray] = {}
    where: dict[str, Path] = {}
    for t in item.tasks:
        if not store.done(t.key):
            continue
        d = store.path(t.key)
        with np.load(d / FRAMES_FILE) as z:
            data.update({k: z[k] for k in z.files})
        for name in t.params["rows"]:
            where[name] = d
    return data, where


def _pick(items: Sequence[EvalItem], route: str) -> EvalItem | None:
    seed0 = [i for i in items if i.seed == min(j.seed for j in items)]
    return next((i for i in seed0 if i.route == route), seed0[0] if seed0 else None)


def _plot_weights(path: Path, series: dict[str, tuple[np.ndarray, np.ndarray]], title: str):
    fig, ax = plt.subplots(figsize=(10, 3))
    for name, (t, w) in series.items():
        ax.plot(t, w, lw=1.0, label=f"{name}: w_D")
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("weight of the velocity estimator")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_figures(plan: BenchmarkPlan, store: TaskStore, out: Path) -> list[Path]:
    """Write the figures into ``out`` (``figures/``); returns their paths."""
    written: list[Path] = []
    if not plan.items:
        return written
    names = [r.name for r in plan.rows]
    tunnel = _pick(plan.items, "tunnel")
    if tunnel is not None:
        data, _ = _frames(tunnel, store)
        t0 = int(data["t0"]) if "t0" in data else 0
        rows = [r for r in FORWARD_ROWS if f"tx__{row_slug(r)}" in data]
        if rows:
            ref = rows[0]
            ts = data[f"ts__{row_slug(ref)}"]
            signals = {}
            for r in rows:
                s = row_slug(r)
                sig = np.full(ts.size, np.nan)
                pos = np.searchsorted(data[f"ts__{s}"], ts)
                ok = (pos < data[f"ts__{s}"].size) & (
                    data[f"ts__{s}"][np.minimum(pos, data[f"ts__{s}"].size - 1)] == ts
                )
                sig[ok] = data[f"tx__{s}"][pos[ok]]
                signals[r] = sig
            times = (ts - t0) / 1e6
            gt = data[f"gt_tx__{row_slug(ref)}"]
            title = f"Forward motion per frame, {tunnel.log} (seed {tunnel.seed})"
            written.append(_atomic_png(
                out / f"forward_{tunnel.log}.png",
                lambda p: plot_forward_signal(p, times, signals, gt, title=title),
            ))
        weights = {
            n: ((data[f"w_ts__{row_slug(n)}"] - t0) / 1e6, data[f"w_D__{row_slug(n)}"])
            for n in names
            if f"w_D__{row_slug(n)}" in data
        }
        if weights:
            title = f"softmax weight of the velocity estimator per frame, {tunnel.log}"
            written.append(_atomic_png(
                out / f"softmax_weight_{tunnel.log}.png",
                lambda p: _plot_weights(p, weights, title),
            ))
    traj_item = _pick(plan.items, "mixed")
    if traj_item is not None:
        _, where = _frames(traj_item, store)
        trajs = [load_row_trajectory(where[n], n) for n in names if n in where]
        if trajs:
            gt = Trajectory.from_csv(next(iter(where.values())) / "ground_truth.csv", "gt")
            title = f"Trajectories of every row, {traj_item.log} (seed {traj_item.seed})"
            written.append(_atomic_png(
                out / f"trajectories_{traj_item.log}.png",
                lambda p: plot_trajectories(p, trajs, gt, title=title),
            ))
    return written
