r"""Held-out accuracy and figures of the learned estimators (docs/estimators.md, "Learned").

1. DAVE-NN alone on a held-out log: per-frame t_x error of ``dave``'s pair estimate
   against ``gt/radar_odometry.csv`` (RMS, frames worse than 1 m).
2. The mask: catastrophic frames (|t_x error| > 1 m) of ``correlative`` on the same log
   without a mask (the raw matcher on the same images: channel 0 of the checkpoint's
   mode, and the full scan) and with the learned mask, all at the checkpoint's geometry,
   conditioning and de-skew (so that raw against masked measures the mask alone).
3. Figures: DAVE-NN's t_x bin distribution on a feature-rich and a tunnel scan; the
   learned mask beside the input scan.

    PYTHONPATH=. .venv/bin/python docs/scripts/learned_eval.py --dave D.pt --mask M.pt \\
        --log data/test/tunnel_s3001 --rich-log data/test/mixed_s3002 --out docs/figures

``--mask`` is optional; ``--no-figures`` only scores (DAVE-NN on both logs), e.g. to
compare input forms.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
from tqdm import tqdm  # noqa: E402

import fusionodom  # noqa: E402
from fusionodom.core import softmax  # noqa: E402
from fusionodom.estimators.correlative import scan_image  # noqa: E402
from fusionodom.io import RadarLog  # noqa: E402


def tx_errors(est, log: RadarLog, desc: str) -> np.ndarray:
    """Per-frame t_x error (m) of ``est`` over ``log`` (NaN where invalid)."""
    errs = []
    prev = None
    for i, scan in tqdm(log.scans(), total=len(log), desc=desc, leave=False):
        if prev is not None:
            gt = log.gt_relative(i)
            e = est.estimate(prev, scan)
            if gt is not None:
                errs.append(e.mean[0] - gt[0] if e.valid else np.nan)
        prev = scan
    return np.asarray(errs)


def summary(err: np.ndarray) -> dict:
    """RMS and frames worse than 1 m (an invalid frame counts as one)."""
    ok = err[np.isfinite(err)]
    return {
        "frames": int(err.size),
        "invalid": int(np.sum(~np.isfinite(err))),
        "tx_rms_m": float(np.sqrt(np.mean(ok**2))) if ok.size else float("nan"),
        "frames_over_1m": int(np.sum(np.abs(ok) > 1.0) + np.sum(~np.isfinite(err))),
    }


def dave_figure(est, rich: RadarLog, tunnel: RadarLog, out: Path) -> Path:
    """DAVE-NN's t_x bin distribution on a feature-rich and a tunnel scan."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2), sharey=True)
    for ax, (log, k, title) in zip(
        axes, ((rich, 20, "feature-rich (campus)"), (tunnel, len(tunnel) // 2, "tunnel")),
        strict=True,
    ):
        e = est.estimate(log[k - 1], log[k])
        g = e.grids["tx"]
        p = softmax(g.logits)
        ax.bar(g.support, p, width=g.support[1] - g.support[0], color="C0", alpha=0.7)
        gt = log.gt_relative(k)
        ax.axvline(gt[0], color="k", ls="--", label=f"truth {gt[0]:.2f} m")
        ax.axvline(e.mean[0], color="C3", label=f"estimate {e.mean[0]:.2f} m")
        ax.set_title(f"{title}, scan {k}")
        ax.set_xlabel("t_x bin (m)")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("softmax(l_x)")
    fig.tight_layout()
    path = out / "dave_bins.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def mask_figure(est, log: RadarLog, out: Path) -> Path:
    """The learned mask beside its input scan."""
    k = len(log) // 2
    img = torch.from_numpy(scan_image(log[k], est.config))[None]
    with torch.no_grad():
        m = est.mask(img)[0, 0].numpy()
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.6))
    for ax, data, title in zip(
        axes, (img[0, 0].numpy(), m, img[0, 0].numpy() * m),
        ("input (up-chirp channel)", "learned mask", "masked input"), strict=True,
    ):
        h = ax.imshow(data, cmap="viridis" if title == "learned mask" else "magma")
        ax.set_title(title)
        ax.axis("off")
        fig.colorbar(h, ax=ax, fraction=0.046)
    fig.suptitle(f"{log.path.name}, scan {k} ({est.config.cart_pixels} px, "
                 f"{est.config.resolution_m} m/px)")
    fig.tight_layout()
    path = out / "mask_tunnel.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main() -> None:
    """Command line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dave", required=True)
    ap.add_argument("--mask", default=None, help="a mask checkpoint (default: none)")
    ap.add_argument("--log", required=True, help="held-out (test) tunnel log")
    ap.add_argument("--rich-log", required=True, help="held-out log with a feature-rich start")
    ap.add_argument("--out", default="docs/figures")
    ap.add_argument("--no-figures", action="store_true", help="scores only")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    log, rich = RadarLog(args.log), RadarLog(args.rich_log)
    dave = fusionodom.create_estimator("dave", checkpoint=args.dave)
    result: dict = {
        "log": str(log.path),
        "dave": summary(tx_errors(dave, log, "dave")),
        f"dave on {rich.path.name}": summary(tx_errors(dave, rich, "dave rich")),
    }
    figures = [] if args.no_figures else [str(dave_figure(dave, rich, log, out))]
    if args.mask:
        masked = fusionodom.create_estimator("correlative", mask=args.mask)
        c = masked.config
        same = dict(cart_pixels=c.cart_pixels, cart_resolution_m=c.resolution_m,
                    conditioning=c.conditioning, deskew=c.deskew, matcher=c.matcher)
        raw_same = fusionodom.create_estimator("correlative", mode=c.mode, **same)
        raw_full = fusionodom.create_estimator("correlative", mode="full-scan", **same)
        result.update({
            "correlative raw (channel 0)": summary(tx_errors(raw_same, log, "raw")),
            "correlative raw (full-scan)": summary(tx_errors(raw_full, log, "raw full")),
            "correlative + mask": summary(tx_errors(masked, log, "masked")),
        })
        if not args.no_figures:
            figures.append(str(mask_figure(masked, log, out)))
    result["figures"] = figures
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
