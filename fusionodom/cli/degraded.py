"""``WARNING:`` lines: what the CLI tells the user before and after a run."""

from __future__ import annotations

import sys
from collections.abc import Iterable

from fusionodom.io import RadarLog

__all__ = ["STRICT_EXIT", "PARITY_PREFIX", "preflight_warnings", "print_warnings"]

#: Exit status of a degraded run under ``--strict``.
STRICT_EXIT = 3
#: How the chirp-parity warning starts (``--strict`` refuses the run on it).
PARITY_PREFIX = "chirp parity"


def preflight_warnings(log: RadarLog) -> list[str]:
    """Problems with a log found before its first scan is processed.

    Parses the ground truth now (a bad row raises :class:`LogFormatError` here, not
    after the whole log ran), and checks a declared chirp parity against the data.
    """
    out = list(log.warnings)
    table = log.odometry
    if table is not None and table.skipped_rows:
        line, why = table.skipped_rows[0]
        out.append(
            f"{len(table.skipped_rows)} ground-truth rows of {table.path} skipped "
            f"(--skip-bad-gt), first: {why}"
        )
    problem = log.gt_problem
    if problem is not None:
        out.append(f"no ground truth scored: {problem}")
    check = log.chirp_check
    if check is not None and not check.agrees:
        out.append(
            f"{PARITY_PREFIX}: {log.path} declares {log.config.chirp!r} ({check.declared}) in "
            f"{log.config_sources['chirp']}, but the zig-zag of scan {check.scan} says "
            f"{check.detected} (t = {check.t_stat:.0f}); with the wrong parity every Doppler "
            f"velocity is reversed. Set chirp to {check.detected!r} or 'auto'"
        )
    return out


def print_warnings(lines: Iterable[str]) -> None:
    """Print each line as ``WARNING: ...`` on stderr."""
    for line in lines:
        print(f"WARNING: {line}", file=sys.stderr)
