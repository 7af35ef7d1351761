"""The paper's figures as PNG files.

- :func:`plot_trajectories`: trajectories seen from above (x forward up, as in
  ``docs/conventions.md``: the first scan's frame, so "up" is the start heading and
  +y, to the right, is drawn to the right).
- :func:`plot_forward_signal`: forward motion t_x per frame for each estimator and the
  fused result against ground truth (the paper's Figures 4 and 5).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from fusionodom.pipeline import Trajectory  # noqa: E402

__all__ = ["plot_trajectories", "plot_forward_signal"]


def plot_trajectories(
    path: str | Path,
    trajectories: Sequence[Trajectory],
    ground_truth: Trajectory | None = None,
    title: str = "Trajectories (seen from above)",
) -> Path:
    """Top-down plot of trajectories in the first scan's frame.

    Drawn with +x (forward at the start) up the page and +y (right) to the right, so
    a clockwise turn (positive yaw) bends the path to the right, as a driver sees it.
    """
    fig, ax = plt.subplots(figsize=(7, 7))
    if ground_truth is not None:
        p = ground_truth.poses
        ax.plot(p[:, 1], p[:, 0], "k-", lw=2.5, label="ground truth", zorder=1)
    for tr in trajectories:
        p = tr.poses
        ax.plot(p[:, 1], p[:, 0], lw=1.4, label=tr.name, zorder=2)
    ax.plot([0], [0], "ko", ms=5)
    ax.set_xlabel("y, right of start (m)")
    ax.set_ylabel("x, forward of start (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title)
    return _save(fig, path)


def plot_forward_signal(
    path: str | Path,
    times_s: NDArray[np.float64],
    signals: Mapping[str, NDArray[np.float64]],
    ground_truth: NDArray[np.float64] | None = None,
    title: str = "Forward motion per frame",
    ylabel: str = "t_x (m per frame)",
    weights: Mapping[str, NDArray[np.float64]] | None = None,
) -> Path:
    """Per-frame signal (e.g. t_x) of each method against ground truth.

    With ``weights`` (estimator name → ``(N,)`` weight on t_x, e.g. the softmax fuser's
    ``w_S``/``w_D`` from ``steps.csv``) a last panel shows who the fuser listened to.

    Args:
        path: PNG to write.
        times_s: ``(N,)`` time of each frame (s).
        signals: name → ``(N,)`` values; NaN where a method gave no answer.
        ground_truth: ``(N,)`` reference values, drawn in black.
        title: figure title.
        ylabel: label of each panel's y axis.
        weights: optional per-estimator weights in [0, 1] for the bottom panel.
    """
    n = len(signals) + (1 if weights else 0)
    fig, axes = plt.subplots(n, 1, figsize=(10, 2.2 * n + 0.6), sharex=True, squeeze=False)
    if weights:
        wax = axes[-1, 0]
        for name, w in weights.items():
            wax.plot(times_s, w, "-", lw=1.0, label=f"w {name}")
        wax.set_ylim(-0.05, 1.05)
        wax.set_ylabel("fuser weight on t_x", fontsize=8)
        wax.grid(alpha=0.3)
        wax.legend(loc="upper right", fontsize=8)
    for ax, (name, sig) in zip(axes[: len(signals), 0], signals.items(), strict=True):
        if ground_truth is not None:
            ax.plot(times_s, ground_truth, "k-", lw=2.0, label="ground truth")
        ax.plot(times_s, sig, "-", lw=1.0, label=name)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("time (s)")
    axes[0, 0].set_title(title)
    return _save(fig, path)


def _save(fig: plt.Figure, path: str | Path) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p
