"""``fusionodom export ODOMETRY.csv --format tum|kitti|oxford --out FILE``."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from fusionodom.errors import ConfigError, OutputExistsError, check_choice
from fusionodom.io.atomic import atomic_path
from fusionodom.io.trajectory_formats import EXPORT_FORMATS, EXPORT_SUFFIXES, write_kitti, write_tum
from fusionodom.pipeline import Trajectory

__all__ = ["add_arguments", "parse_exports", "write_exports", "export_trajectory"]


def parse_exports(text: str | None) -> tuple[str, ...]:
    """``"tum,kitti"`` → ``("tum", "kitti")``; unknown names are a :class:`ConfigError`."""
    if text is None:
        return ()
    names = tuple(dict.fromkeys(t.strip() for t in text.split(",") if t.strip()))
    for name in names or (text,):
        check_choice("--export format", name, EXPORT_FORMATS)
    return names


def export_trajectory(trajectory: Trajectory, fmt: str, path: str | Path) -> Path:
    """Write ``trajectory`` as ``fmt`` (absolute poses for TUM/KITTI, relative for Oxford)."""
    check_choice("export format", fmt, EXPORT_FORMATS)
    if fmt == "tum":
        return write_tum(path, trajectory.timestamps, trajectory.poses)
    if fmt == "kitti":
        return write_kitti(path, trajectory.poses)
    return trajectory.to_csv(path)


def write_exports(out_dir: Path, trajectory: Trajectory, formats: Sequence[str]) -> list[Path]:
    """Write each format into ``out_dir`` under its :data:`EXPORT_SUFFIXES` name."""
    return [export_trajectory(trajectory, f, Path(out_dir) / EXPORT_SUFFIXES[f]) for f in formats]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Fill the ``export`` subcommand's parser: description, options, ``func``."""
    p.description = (
        "Chain an Oxford-format odometry CSV (fusionodom run's odometry.csv, or a "
        "gt/radar_odometry.csv) into absolute poses in the first scan's frame and write "
        "them for evo, the KITTI devkit or the TUM tools: tum (t x y z qx qy qz qw, t in "
        "seconds), kitti (12 numbers per line: the 3x4 pose matrix, row-major) or oxford "
        "(the relative-pose CSV again). Frame: x forward, y right, z down (docs/"
        "conventions.md). An odometry file with a gap cannot be chained and is refused."
    )
    p.add_argument("odometry", metavar="ODOMETRY.csv", help="Oxford-format odometry CSV")
    p.add_argument(
        "--format",
        required=True,
        choices=EXPORT_FORMATS,
        help="output format (required)",
    )
    p.add_argument("--out", required=True, metavar="FILE", help="file to write (required)")
    p.add_argument(
        "--force", action="store_true", help="overwrite FILE if it exists (default: refuse)"
    )
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if out.is_dir():
        raise ConfigError(f"--out {out} is a directory; give a file name")
    if out.exists() and not args.force:
        raise OutputExistsError(f"{out} exists; choose another --out or pass --force")
    if not out.parent.is_dir():
        raise ConfigError(f"--out {out}: the directory {out.parent} does not exist")
    traj = Trajectory.from_csv(args.odometry)
    try:  # written beside the target and renamed: an interrupted export leaves no half file
        with atomic_path(out) as tmp:
            export_trajectory(traj, args.format, tmp)
    except OSError as exc:
        raise ConfigError(f"--out {out}: cannot write ({exc.strerror})") from exc
    print(f"wrote {len(traj)} poses ({traj.path_length_m:.1f} m path) as {args.format} to {out}")
    return 0
