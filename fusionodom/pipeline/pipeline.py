"""``Pipeline``: scans → estimates → fused estimate → trajectory.

Data flow per scan k (``docs/architecture.md``)::

    scan_k ──► each estimator.estimate(scan_{k-1}, scan_k) ──► fuser.update(estimates, dt)
           ──► fused Estimate ──► relative pose T_{k-1,k} (prior fills what is unobserved)
           ──► Trajectory (integrated)

An estimator with ``lookahead`` 1 (the correlative de-skew's fixed-lag smoother) also
gets ``upcoming = scan_{k+1}``: :meth:`Pipeline.run` then holds one scan back and
processes step k once scan k+1 is read (one scan of latency); the last pair of a log,
and :meth:`Pipeline.step` called without ``upcoming``, get the causal estimate.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Generator, Iterable, Mapping
from dataclasses import dataclass, field
from itertools import islice
from os import PathLike
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tqdm.auto import tqdm

from fusionodom.core import Estimate, RadarScan
from fusionodom.core.order import check_scan_order
from fusionodom.errors import ConfigError, check_choice
from fusionodom.estimators.base import Estimator, estimate_pair, lookahead_of
from fusionodom.fusers.base import Fuser
from fusionodom.fusers.selection import UNOBSERVED_THRESHOLD
from fusionodom.geometry import compose, inverse
from fusionodom.io import RadarLog
from fusionodom.io.prefetch import prefetch
from fusionodom.pipeline.config import PRIORS, PipelineConfig
from fusionodom.pipeline.health import reason_key
from fusionodom.pipeline.steps import step_row
from fusionodom.pipeline.trajectory import Trajectory
from fusionodom.registry import create_estimator, create_fuser

__all__ = ["Pipeline", "PipelineStep"]

log = logging.getLogger(__name__)

_AXES = ("tx", "ty", "theta")


@dataclass(frozen=True, eq=False)
class PipelineStep:
    """What one :meth:`Pipeline.step` produced.

    Attributes:
        index: position of the scan in the stream (0 for the first scan).
        timestamp: the scan's timestamp (µs).
        previous_timestamp: the timestamp of the scan it was matched against (µs), or
            ``None`` for the first scan.
        dt: seconds between the two scans (0 for the first).
        relative: ``(3,)`` pose of this scan in the previous *output* scan's frame
            (m, rad). Zero for the first scan.
        fused: the fuser's estimate (between the two matched scans).
        estimates: each estimator's estimate, by name.
        filled: components taken from the motion prior (``"tx"``, ``"ty"``, ``"theta"``).
        timing_s: seconds spent per estimator name, ``"fuser"`` and ``"total"``.

    """

    index: int
    timestamp: int
    previous_timestamp: int | None
    dt: float
    relative: NDArray[np.float64]
    fused: Estimate | None
    estimates: Mapping[str, Estimate] = field(default_factory=dict)
    filled: tuple[str, ...] = ()
    timing_s: Mapping[str, float] = field(default_factory=dict)

    @property
    def coasted(self) -> bool:
        """Whether any component came from the motion prior."""
        return bool(self.filled)

    @property
    def diagnostics(self) -> dict[str, float]:
        """This step's ``steps.csv`` row (:mod:`fusionodom.pipeline.steps`).

        Each estimate's mean and σ and the fuser's ``fuser_<key>`` numbers; empty for
        the first scan.
        """
        return step_row(self)


class Pipeline:
    """Runs estimators and a fuser over a stream of scans.

    Args:
        estimators: estimator objects by name (the names the fuser refers to).
        fuser: the fuser.
        prior: ``"constant-velocity"`` (default) or ``"zero"``: how a step without a
            usable fused estimate, or a component no estimator observes, is filled.
        name: label of the resulting trajectory.

    """

    def __init__(
        self,
        *,
        estimators: Mapping[str, Estimator],
        fuser: Fuser,
        prior: str = "constant-velocity",
        name: str | None = None,
    ) -> None:
        if not estimators:
            raise ConfigError("a pipeline needs at least one estimator")
        check_choice("prior", prior, PRIORS)
        self.estimators = dict(estimators)
        # A fuser reading an estimator the pipeline does not run would silently coast on
        # its prior for the whole log: refuse it here instead.
        missing = [n for n in getattr(fuser, "inputs", ()) if n not in self.estimators]
        if missing:
            raise ConfigError(
                f"fuser {getattr(fuser, 'name', fuser)!r} reads estimator(s) {missing}, but the "
                f"pipeline runs only {list(self.estimators)}; add them to the estimators or "
                "set the fuser's options (e.g. fuser_options={'source': ...} for 'none')"
            )
        self.fuser = fuser
        self.prior = prior
        #: scans after the current one the estimators use (0 or 1): what :meth:`run` holds
        self.lookahead = max(lookahead_of(e) for e in self.estimators.values())
        self._in_run = False  # run() passes upcoming itself (none only for the last pair)
        self._warned_streaming = False
        self.name = name or f"{'+'.join(self.estimators)}/{getattr(fuser, 'name', 'fuser')}"
        self.reset()

    @classmethod
    def from_config(
        cls, config: PipelineConfig | Mapping[str, Any] | None = None, **overrides: Any
    ) -> Pipeline:
        """Build a pipeline from names (a :class:`PipelineConfig`, a dict, or keywords)."""
        if config is None:
            config = PipelineConfig(**overrides)
        elif not isinstance(config, PipelineConfig):
            config = PipelineConfig.from_dict({**dict(config), **overrides})
        elif overrides:
            config = PipelineConfig.from_dict({**config.to_dict(), **overrides})
        ests = {
            n: create_estimator(n, **dict(config.estimator_options.get(n, {})))
            for n in config.estimators
        }
        fuser = create_fuser(config.fuser, **dict(config.fuser_options))
        return cls(estimators=ests, fuser=fuser, prior=config.prior)

    def check_log(self, log_: RadarLog) -> None:
        """Refuse a log none of the estimators can work on, before any scan is processed.

        Raises:
            ConfigError: every estimator needs up/down chirp modulation
                (``needs_modulation``) and the log has none.
        """
        needy = [n for n, e in self.estimators.items() if getattr(e, "needs_modulation", False)]
        if needy and len(needy) == len(self.estimators) and log_.chirp.resolved == "none":
            raise ConfigError(
                f"estimator(s) {needy} need alternating up/down chirps, but {log_.path} has no "
                f"modulation ({log_.chirp.how}); every frame would coast on the prior. Add an "
                "estimator that works without it (e.g. --estimators correlative), or set chirp "
                "in radar_config.json if the sensor does alternate"
            )

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Start a new sequence: forget the previous scan and the fuser's state."""
        self.fuser.reset()
        self._prev: RadarScan | None = None
        self._last_output_ts: int | None = None
        self._pending = np.zeros(3)  # pose of the last output scan in the last matched scan
        self._velocity = np.zeros(3)  # last fused relative pose per second (prior)
        self._index = 0

    def _prior(self, dt: float) -> NDArray[np.float64]:
        return self._velocity * dt if self.prior == "constant-velocity" else np.zeros(3)

    # ------------------------------------------------------------------- steps
    def step(self, scan: RadarScan, *, upcoming: RadarScan | None = None) -> PipelineStep:
        """Process the next scan of the sequence.

        Args:
            scan: the next scan.
            upcoming: the scan after it, passed to estimators with ``lookahead`` 1
                (:meth:`run` does); without it (a streaming caller) they answer
                causally and say so in their estimates' ``info["lookahead"] = 0``.
        """
        t_start = time.perf_counter()
        prev = self._prev
        index = self._index
        if self.lookahead and upcoming is None and prev is not None and not self._in_run:
            if not self._warned_streaming:
                ahead = [n for n, e in self.estimators.items() if lookahead_of(e)]
                log.warning(
                    "WARNING: estimator(s) %s use a one-scan lookahead, but Pipeline.step "
                    "got no upcoming scan (a streaming caller): their estimates are the "
                    "causal ones (info lookahead=0); pass upcoming=, use Pipeline.run, or "
                    "set deskew.lookahead=0",
                    ahead,
                )
                self._warned_streaming = True
        self._index += 1
        if prev is None:
            self._prev = scan
            self._last_output_ts = scan.timestamp
            self._pending = np.zeros(3)
            return PipelineStep(
                index,
                scan.timestamp,
                None,
                0.0,
                np.zeros(3),
                None,
                timing_s={"total": time.perf_counter() - t_start},
            )
        dt = check_scan_order(
            prev.timestamp, scan.timestamp, f"scan {scan.source or scan.timestamp}"
        )
        estimates: dict[str, Estimate] = {}
        timing: dict[str, float] = {}
        for name, est in self.estimators.items():
            t0 = time.perf_counter()
            estimates[name] = estimate_pair(est, prev, scan, upcoming)
            timing[name] = time.perf_counter() - t0
        t0 = time.perf_counter()
        fused = self.fuser.update(estimates, dt)
        timing["fuser"] = time.perf_counter() - t0

        matched, filled = self._fill(fused, dt)
        for est in self.estimators.values():
            # Optional hook: estimators that predict motion (the correlative de-skew's
            # yaw rate) take the fused pose of this pair for the next scan.
            observe_fused = getattr(est, "observe_fused", None)
            if callable(observe_fused):
                observe_fused(prev, scan, matched, dt)
        # Output relative to the last *output* scan (a skipped scan may lie between).
        relative = compose(inverse(self._pending), matched)
        self._velocity = matched / dt
        self._prev = scan
        self._last_output_ts = scan.timestamp
        self._pending = np.zeros(3)
        timing["total"] = time.perf_counter() - t_start
        return PipelineStep(
            index, scan.timestamp, prev.timestamp, dt, relative, fused, estimates, filled, timing
        )

    def _fill(self, fused: Estimate, dt: float) -> tuple[NDArray[np.float64], tuple[str, ...]]:
        prior = self._prior(dt)
        if not fused.valid:
            return prior, _AXES
        mean = fused.mean.copy()
        var = np.diag(fused.cov)
        unobserved = var >= UNOBSERVED_THRESHOLD  # the fusers' rule, defined once
        mean[unobserved] = prior[unobserved]
        return mean, tuple(a for a, u in zip(_AXES, unobserved, strict=True) if u)

    def coast(self, timestamp: int) -> NDArray[np.float64]:
        """Bridge a scan that could not be read: its pose comes from the motion prior.

        Returns the pose of that scan in the previous output scan's frame. The next
        scan is matched against the last good scan and re-expressed relative to this one.
        """
        if self._last_output_ts is None or self._prev is None:
            raise ConfigError("cannot coast before the first scan")
        dt = (timestamp - self._last_output_ts) / 1e6
        rel = self._prior(dt)
        self._pending = compose(self._pending, rel)
        self._last_output_ts = timestamp
        self._index += 1
        return rel

    # --------------------------------------------------------------------- run
    def run(
        self,
        scans: RadarLog | str | PathLike | Iterable[RadarScan],
        *,
        progress: bool = True,
        skip_corrupt: bool = True,
        max_scans: int | None = None,
        read_ahead: int = 2,
        on_step: Callable[[PipelineStep], None] | None = None,
    ) -> Trajectory:
        """Run over a log (or any iterable of scans) and integrate the trajectory.

        Streams: only the previous and the current scan are held in memory (and the
        next one, when an estimator has ``lookahead`` 1: step k then runs once scan
        k + 1 is read, and the last pair is estimated causally). In a log,
        corrupt scans are skipped (logged, listed in ``Trajectory.skipped``) and bridged
        on the motion prior, so the output keeps every listed timestamp from the first
        readable scan on (unreadable scans before it have nothing to bridge from and are
        only listed).

        Args:
            scans: a :class:`~fusionodom.io.RadarLog`, a log directory's path, or an
                iterable of scans. A log is first checked with :meth:`check_log`.
            progress: show a progress bar with scans per second.
            skip_corrupt: skip unreadable scans of a log instead of raising.
            max_scans: stop after this many scans.
            read_ahead: scans of a log decoded ahead in a background thread while the
                current one is processed (:func:`fusionodom.io.prefetch.prefetch`);
                0 decodes in this thread.
            on_step: called with every :class:`PipelineStep` (e.g. a
                :class:`~fusionodom.pipeline.steps.StepRecorder` writing ``steps.csv``).

        """
        if max_scans is not None and not (isinstance(max_scans, int) and max_scans >= 1):
            # 0 or a negative count would otherwise end as "no readable scans".
            raise ConfigError(
                f"max_scans (--max-scans) must be a positive integer, got {max_scans!r}"
            )
        self.reset()
        if not isinstance(scans, RadarLog) and isinstance(scans, (str, PathLike)):
            scans = RadarLog(scans)  # a path given for a log
        if isinstance(scans, RadarLog):
            self.check_log(scans)
            total = len(scans) if max_scans is None else min(max_scans, len(scans))
            # islice: the read-ahead thread must not decode (or count skips) past max_scans
            source = prefetch(islice(self._log_items(scans, skip_corrupt), total), read_ahead)
        else:
            total = max_scans
            source = ((None, s) for s in islice(scans, max_scans))
        items = _with_upcoming(source) if self.lookahead else ((k, s, None) for k, s in source)
        ts: list[int] = []
        rel: list[NDArray[np.float64]] = []
        per_est: dict[str, list[NDArray[np.float64]]] = {n: [] for n in self.estimators}
        stds: list[NDArray[np.float64]] = []
        coasted: list[bool] = []
        bridged: list[bool] = []
        skipped: list[tuple[int, str]] = []
        reasons: dict[str, dict[str, list]] = {n: {} for n in self.estimators}  # key: [example, n]
        nan3 = np.full(3, np.nan)
        self._in_run = True
        bar = tqdm(total=total, unit="scan", desc=self.name, disable=not progress, leave=False)
        try:
            for skip, scan, upcoming in items:
                bar.update(1)
                if skip is not None:  # (index, timestamp, reason) of an unreadable scan
                    idx, t, reason = skip
                    if not ts:
                        skipped.append((idx, reason))
                        continue  # nothing to bridge from yet
                    r = self.coast(t)
                    skipped.append((idx, reason))
                    ts.append(t)
                    rel.append(r)
                    for v in per_est.values():
                        v.append(nan3)
                    stds.append(nan3)
                    coasted.append(True)
                    bridged.append(True)
                    continue
                step = self.step(scan, upcoming=upcoming)
                if on_step is not None:
                    on_step(step)
                ts.append(step.timestamp)
                if step.previous_timestamp is None:
                    continue
                rel.append(step.relative)
                for name, v in per_est.items():
                    e = step.estimates.get(name)
                    v.append(e.mean.copy() if e is not None and e.valid else nan3)
                    if e is None or not e.valid:
                        why = str(e.info.get("reason", "no reason given")) if e else "no estimate"
                        reasons[name].setdefault(reason_key(why), [why, 0])[1] += 1
                stds.append(step.fused.std if step.fused is not None and step.fused.valid else nan3)
                coasted.append(step.coasted)
                bridged.append(False)
        finally:
            self._in_run = False
            bar.close()
            if isinstance(items, Generator):
                items.close()
            if isinstance(source, Generator):
                source.close()  # stops the read-ahead thread after max_scans
        if not ts:
            raise ConfigError("no readable scans: nothing to integrate")
        return Trajectory(
            timestamps=np.array(ts, dtype=np.int64),
            relative=np.array(rel).reshape(-1, 3),
            estimates={k: np.array(v).reshape(-1, 3) for k, v in per_est.items()},
            fused_std=np.array(stds).reshape(-1, 3),
            coasted=np.array(coasted, dtype=bool),
            skipped=tuple(skipped),
            name=self.name,
            bridged=np.array(bridged, dtype=bool),
            invalid_reasons={n: dict(r.values()) for n, r in reasons.items()},
        )

    @staticmethod
    def _log_items(log_: RadarLog, skip_corrupt: bool):
        # RadarLog.items changes nothing on the log: the run's skips go to Trajectory.skipped.
        for i, scan, reason in log_.items(skip_corrupt=skip_corrupt):
            if scan is None:
                log.warning("skipping scan %d of %s: %s", i, log_.path, reason)
                yield (i, int(log_.timestamps[i]), reason), None
                continue
            yield None, scan


def _with_upcoming(source: Iterable[tuple[Any, RadarScan | None]]):
    """``(skip, scan)`` items as ``(skip, scan, upcoming)``, ``upcoming`` the next scan.

    Holds one scan back until the next readable scan arrives (skips read in between
    follow it in their order); the last scan's ``upcoming`` is ``None``.
    """
    held: RadarScan | None = None
    skips: list[Any] = []
    for skip, scan in source:
        if skip is not None:
            if held is None:
                yield skip, None, None
            else:
                skips.append(skip)
            continue
        if held is not None:
            yield None, held, scan
            yield from ((s, None, None) for s in skips)
            skips = []
        held = scan
    if held is not None:
        yield None, held, None
        yield from ((s, None, None) for s in skips)
