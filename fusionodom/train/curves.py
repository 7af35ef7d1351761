"""The loss-curve figure written next to a checkpoint."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["plot_loss_curves"]


def plot_loss_curves(history: Sequence[dict[str, Any]], path: str | Path, title: str = "") -> Path:
    """Training steps (light), per-epoch training and validation loss; written atomically."""
    path = Path(path)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    steps, losses, ends = [], [], []
    for entry in history:
        for v in entry["step_losses"]:
            steps.append(len(steps) + 1)
            losses.append(v)
        ends.append(len(steps))
    if steps:
        ax.plot(steps, losses, color="0.75", lw=0.8, label="training (per step)")
    ax.plot(ends, [e["train_loss"] for e in history], "o-", label="training (epoch mean)")
    ax.plot(ends, [e["val_loss"] for e in history], "s-", label="validation")
    ax.set_xlabel("optimiser step")
    ax.set_ylabel("L1 loss")
    ax.set_title(f"{title} loss".strip())
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)
    return path
