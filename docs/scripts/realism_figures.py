"""Figures for issue 12: input conditioning on the real Boreas scan, and sim vs Boreas.

    .venv/bin/python docs/scripts/realism_figures.py [--out docs/figures]

* ``conditioning_boreas.png`` (docs/estimators.md): the real Boreas scan
  (``tests/data/boreas_log``) as the matcher sees it, raw and after the default input
  conditioning (near-range blanking, per-range median background, Cen speckle filter).
* ``sim_vs_boreas.png`` (docs/simulator.md): polar images and the per-range median and
  99th percentile over azimuth of the Boreas scan and of a simulated ``campus`` scan
  with and without the artefacts of :mod:`fusionodom.sim.artefacts`.

It also prints the scan statistics quoted in docs/simulator.md.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from fusionodom.estimators.correlative import CorrelativeConfig, scan_image  # noqa: E402
from fusionodom.io import RadarLog  # noqa: E402
from fusionodom.radar.conditioning import ConditioningSettings  # noqa: E402
from fusionodom.sim import SensorConfig, simulate_route  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def boreas():
    """The real Boreas scan of the test fixture."""
    return RadarLog(ROOT / "tests" / "data" / "boreas_log")[0]


def conditioning_figure(out: Path) -> Path:
    """Raw and conditioned Cartesian image of the Boreas scan; returns the PNG path."""
    scan = boreas()
    raw_cfg = CorrelativeConfig(conditioning=ConditioningSettings(enabled=False))
    cfg = CorrelativeConfig()
    cen = CorrelativeConfig(conditioning=ConditioningSettings(speckle="cen"))
    raw = scan_image(scan, raw_cfg)[0]
    done = scan_image(scan, cfg)[0]
    cen_img = scan_image(scan, cen)[0]
    ext = cfg.geometry.half_extent_m
    fig, ax = plt.subplots(1, 3, figsize=(15, 5.2))
    panels = (
        (ax[0], raw, "raw"),
        (ax[1], done, "conditioned (default: blank, background)"),
        (ax[2], cen_img, "+ Cen speckle filter (speckle='cen')"),
    )
    for a, img, title in panels:
        hi = np.percentile(img, 99.7)
        a.imshow(img, cmap="magma", vmin=0, vmax=hi, extent=(-ext, ext, -ext, ext))
        a.set_title(f"Boreas scan, {title}", fontsize=9)
        a.set_xlabel("y (m, right)")
        a.set_ylabel("x (m, forward)")
    fig.suptitle(
        "Input conditioning: first 2.5 m blanked, per-range median over azimuth removed; "
        "optional Cen filter (σ 15 bins, z 2.5, soft)",
        fontsize=9,
    )
    fig.tight_layout()
    path = out / "conditioning_boreas.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _sim_scan(artefacts: bool):
    sensor = SensorConfig(artefacts=artefacts)
    for k, it in enumerate(simulate_route("campus", duration_s=3.0, seed=1, sensor=sensor)):
        if k == 8:
            return it.scan
    raise RuntimeError("route too short")


def sim_figure(out: Path) -> Path:
    """Polar images and per-range statistics, Boreas vs simulated; returns the PNG path."""
    scans = [
        ("Boreas (real)", boreas()),
        ("sim campus, artefacts", _sim_scan(True)),
        ("sim campus, no artefacts", _sim_scan(False)),
    ]
    fig = plt.figure(figsize=(13, 7.5))
    gs = fig.add_gridspec(2, 3, height_ratios=[1.2, 1])
    for i, (name, s) in enumerate(scans):
        a = fig.add_subplot(gs[0, i])
        rmax = 60.0
        nb = int(np.searchsorted(s.ranges, rmax))
        a.imshow(
            s.power[:, :nb],
            aspect="auto",
            cmap="magma",
            vmin=0,
            vmax=160,
            extent=(s.ranges[0], s.ranges[nb - 1], s.num_azimuths, 0),
        )
        a.set_title(name)
        a.set_xlabel("range (m)")
        a.set_ylabel("azimuth row")
    a = fig.add_subplot(gs[1, :])
    for (name, s), col in zip(scans, ("k", "tab:red", "tab:blue"), strict=True):
        p = s.power.astype(float)
        a.plot(s.ranges, np.median(p, 0), color=col, lw=1.0, label=f"{name}: median")
        a.plot(
            s.ranges,
            np.percentile(p, 99, 0),
            color=col,
            lw=0.6,
            ls="--",
            label=f"{name}: 99th percentile",
        )
    a.set_xlim(0, 150)
    a.set_xlabel("range (m)")
    a.set_ylabel("uint8 power over azimuth")
    a.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    path = out / "sim_vs_boreas.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def scan_statistics(scan) -> tuple[float, int, int]:
    """(fraction of 2–40 m cells 20 counts over their range's median, bright rows, near rows).

    Bright rows: mean over 5–150 m more than 8 counts over the median row. Near rows: a
    return above 120 counts between 1 and 5 m.
    """
    p, r = scan.power.astype(float), scan.ranges
    m = (r > 2) & (r < 40)
    frac = float(np.mean(p[:, m] > np.median(p[:, m], 0) + 20))
    rm = p[:, (r > 5) & (r < 150)].mean(1)
    near = (r > 1) & (r < 5)
    return frac, int(np.sum(rm > np.median(rm) + 8)), int(np.sum(p[:, near].max(1) > 120))


def print_statistics() -> None:
    """The statistics of docs/simulator.md: Boreas, and campus scans 4–11 with/without artefacts."""
    print("Boreas: dense-cell fraction, bright rows, near rows =", scan_statistics(boreas()))
    for art in (True, False):
        sensor = SensorConfig(artefacts=art)
        it = simulate_route("campus", duration_s=3.0, seed=1, sensor=sensor)
        st = [scan_statistics(x.scan) for k, x in enumerate(it) if k >= 4]
        print(f"campus, artefacts={art}: mean over scans 4–11 =", np.mean(st, 0).round(3))


def main() -> None:
    """Write both figures and print the statistics."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "figures")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    print(conditioning_figure(args.out))
    print(sim_figure(args.out))
    print_statistics()


if __name__ == "__main__":
    main()
