"""Is a run's trajectory trustworthy? Counts, reasons and the "degraded" verdict.

A run that coasted on its motion prior, or whose estimator gave no answer for most
frames, still writes a complete-looking trajectory. :func:`assess` counts what each
frame was built from and turns the counts into warnings, so no run ends with a
wrong number and no word about it (``fusionodom run`` prints them as ``WARNING:``
lines, writes ``"degraded"`` into run.json and metrics.json, and exits 3 under
``--strict``).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from fusionodom.fusers.selection import UNOBSERVED_THRESHOLD
from fusionodom.pipeline.trajectory import Trajectory

__all__ = [
    "RunHealth",
    "assess",
    "reason_key",
    "INVALID_FRACTION_LIMIT",
    "COASTED_FRACTION_LIMIT",
    "SKIPPED_FRACTION_LIMIT",
]

#: An estimator without an answer for more than this fraction of frames degrades the run.
INVALID_FRACTION_LIMIT = 0.2
#: More than this fraction of frames wholly on the motion prior degrades the run.
COASTED_FRACTION_LIMIT = 0.2
#: More than this fraction of unreadable scans degrades the run.
SKIPPED_FRACTION_LIMIT = 0.2

_NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def reason_key(reason: str) -> str:
    """A reason with its numbers blanked, so "scan 17 has …" and "scan 18 has …" count once."""
    return _NUMBER.sub("#", reason)


@dataclass(frozen=True)
class RunHealth:
    """What a trajectory's frames were built from, and whether to trust it.

    Attributes:
        frames: relative poses in the trajectory (scan pairs).
        estimated: frames with a valid fused estimate.
        coasted: frames taken wholly from the motion prior (no valid fused estimate).
        bridged: frames of unreadable scans bridged on the prior.
        skipped: unreadable scans (bridged, or before the first readable scan).
        invalid: per estimator, ``(frames without a valid estimate, commonest reason)``.
        warnings: one sentence per problem (empty for a healthy run).

    """

    frames: int
    estimated: int
    coasted: int
    bridged: int
    skipped: int
    invalid: Mapping[str, tuple[int, str]] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()

    @property
    def degraded(self) -> bool:
        """Whether any warning was raised."""
        return bool(self.warnings)

    def summary(self) -> str:
        """One line: frames estimated, coasted, bridged, skipped, invalid per estimator."""
        parts = [
            f"{self.frames} frames: {self.estimated} estimated, {self.coasted} coasted, "
            f"{self.bridged} bridged; {self.skipped} scans skipped"
        ]
        for name, (n, why) in self.invalid.items():
            parts.append(f"{name} invalid {n}" + (f" (commonest: {why})" if n else ""))
        return "; ".join(parts)

    def to_dict(self) -> dict[str, object]:
        """The JSON form written to run.json (``degraded`` and ``reasons`` also to metrics)."""
        return {
            "degraded": self.degraded,
            "reasons": list(self.warnings),
            "frames": self.frames,
            "estimated": self.estimated,
            "coasted": self.coasted,
            "bridged": self.bridged,
            "skipped": self.skipped,
            "invalid": {
                k: {"frames": n, "commonest_reason": r} for k, (n, r) in self.invalid.items()
            },
        }


def _pct(n: int, total: int) -> str:
    return f"{100.0 * n / max(total, 1):.0f} %"


def assess(
    trajectory: Trajectory,
    *,
    scans_listed: int | None = None,
    extra_warnings: Iterable[str] = (),
) -> RunHealth:
    """Count a trajectory's frames by origin and decide whether the run is degraded.

    Args:
        trajectory: a :meth:`Pipeline.run` result.
        scans_listed: scans the run was given (for the skipped fraction); defaults to
            the trajectory's scans plus the skipped ones.
        extra_warnings: warnings found before the run (defaults used, parity mismatch).
    """
    frames = int(trajectory.relative.shape[0])
    bridged_mask = (
        np.zeros(frames, bool) if trajectory.bridged is None else np.asarray(trajectory.bridged)
    )
    bridged = int(bridged_mask.sum())
    if trajectory.fused_std is not None and frames:
        # Estimated: a valid fused estimate observing at least one component (a fused
        # estimate that observes nothing is filled wholly from the prior: coasted).
        var = np.square(np.asarray(trajectory.fused_std, dtype=np.float64))
        observed = np.isfinite(var) & (var < UNOBSERVED_THRESHOLD)
        fused_ok = np.any(observed, axis=1) & ~bridged_mask
    else:
        fused_ok = np.zeros(frames, bool)
    estimated = int(fused_ok.sum())
    coasted = frames - estimated - bridged
    skipped = len(trajectory.skipped)
    read_frames = max(frames - bridged, 0)
    warnings = list(extra_warnings)
    invalid: dict[str, tuple[int, str]] = {}
    for name, means in trajectory.estimates.items():
        m = np.asarray(means).reshape(-1, 3)
        n_bad = int(np.sum(~np.all(np.isfinite(m), axis=1) & ~bridged_mask[: m.shape[0]]))
        reasons = trajectory.invalid_reasons.get(name, {})
        why = max(reasons, key=reasons.get) if reasons else ""  # type: ignore[arg-type]
        invalid[name] = (n_bad, why)
        if read_frames and n_bad > INVALID_FRACTION_LIMIT * read_frames:
            warnings.append(
                f"estimator {name!r} gave no estimate for {n_bad} of {read_frames} frames "
                f"({_pct(n_bad, read_frames)})" + (f": {why}" if why else "")
            )
    if frames and coasted > COASTED_FRACTION_LIMIT * frames:
        warnings.append(
            f"{coasted} of {frames} frames ({_pct(coasted, frames)}) coasted on the motion "
            "prior: no estimator gave a usable estimate there, so those poses are guesses"
        )
    listed = scans_listed if scans_listed is not None else len(trajectory) + (skipped - bridged)
    if listed and skipped > SKIPPED_FRACTION_LIMIT * listed:
        warnings.append(f"{skipped} of {listed} scans ({_pct(skipped, listed)}) were unreadable")
    return RunHealth(
        frames=frames,
        estimated=estimated,
        coasted=coasted,
        bridged=bridged,
        skipped=skipped,
        invalid=MappingProxyType(invalid),
        warnings=tuple(warnings),
    )
