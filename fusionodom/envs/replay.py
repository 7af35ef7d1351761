"""``RadarReplayEnv``: a Gymnasium environment that replays radar logs scan by scan.

One step per scan. After ``reset`` the agent holds the episode's first scan; each
``step(action)`` scores the agent's answer for the scan it holds and hands it the
next one::

    reset()        → obs(scan s)                       [dt = 0]
    step(a_s)      → obs(scan s+1), r = 0              [scan s has no previous scan]
    step(a_{s+1})  → obs(scan s+2), r = −err(a_{s+1}, T_{s,s+1})
    ...
    step(a_{N−1})  → obs(scan N−1) again, r = −err(a_{N−1}, T_{N−2,N−1}), terminated

where ``a_k`` is the agent's (normalised) pose of scan k in scan k−1's frame. The
environment itself only ever *terminates* (at the end of a log); episodes are
*truncated* the Gymnasium way, by a ``TimeLimit`` wrapper:
``gymnasium.make("fusionodom/RadarReplay-v0", logs=..., max_episode_steps=n)`` or
``gymnasium.wrappers.TimeLimit(RadarReplayEnv(...), max_episode_steps=n)``. The full
description, in Gymnasium's documentation style, is ``docs/environment.md``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.core import RadarScan
from fusionodom.core.lru import LRUCache
from fusionodom.envs.action import action_scale, action_space, decode_action, encode_pose
from fusionodom.envs.frame import render_frame
from fusionodom.envs.observation import ObservationConfig, ScanShape, observation_space, observe
from fusionodom.envs.reward import RewardConfig, pose_error, reward_of
from fusionodom.envs.track import EpisodeTrack
from fusionodom.errors import ConfigError, LogFormatError, check_choice
from fusionodom.geometry import compose
from fusionodom.io import RadarLog
from fusionodom.radar import CartesianGeometry, polar_to_cartesian

__all__ = ["RadarReplayEnv", "FIRST_SCAN_REASON", "RESET_OPTIONS"]

#: ``info["reward_reason"]`` of the first step of an episode.
FIRST_SCAN_REASON = (
    "first scan of the episode: there is no previous scan to be relative to, so the "
    "action is not scored"
)
#: Keys ``reset(options=...)`` understands.
RESET_OPTIONS = ("log", "start")
_CACHE_SCANS = 4


class RadarReplayEnv(gymnasium.Env):
    """Replays one or more radar logs; the agent answers each scan's relative pose.

    Args:
        logs: a log directory (or :class:`~fusionodom.io.RadarLog`), or a sequence of
            them. All must have scans of the same azimuths × bins.
        observation: a form of :data:`~fusionodom.envs.observation.FORMS` or a sequence
            of several (``polar``, ``doppler``, ``cartesian``, ``doppler_cartesian``).
        dtype: ``"float32"`` (values in [0, 1]) or ``"uint8"`` (stored 0–255).
        cartesian_size: side of Cartesian observations (pixels).
        cartesian_resolution: metres per Cartesian pixel; ``None`` fits the first log's
            maximum range.
        reward: a :class:`~fusionodom.envs.reward.RewardConfig`, a mapping of its fields,
            or ``None`` for the defaults.
        max_translation_m: translation per scan (m) that a normalised action of 1 means.
        max_rotation_rad: rotation per scan (rad) that a normalised action of 1 means.
        random_start: when ``reset`` is not given ``options["start"]``, draw the start
            scan from ``self.np_random`` (else start at scan 0).
        scan_in_info: put the current :class:`~fusionodom.core.RadarScan` in
            ``info["scan"]`` (for agents that need more than the arrays, such as
            :class:`~fusionodom.envs.agent.PipelineAgent`). Turn off to keep
            inter-process traffic small in ``AsyncVectorEnv``; agents can then read the
            scan through ``info["log"]`` and ``info["scan_index"]``.
        render_mode: ``None`` or ``"rgb_array"``.
        render_size: side of rendered frames (pixels).

    Raises:
        ConfigError: no logs, a bad option, or a Doppler form on a log without modulation.
        LogFormatError: a path that is not a radar log, or logs of different scan shapes.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        *,
        logs: str | os.PathLike | RadarLog | Sequence[str | os.PathLike | RadarLog],
        observation: str | Sequence[str] = "polar",
        dtype: str = "float32",
        cartesian_size: int = 256,
        cartesian_resolution: float | None = None,
        reward: RewardConfig | Mapping[str, Any] | None = None,
        max_translation_m: float = 10.0,
        max_rotation_rad: float = np.pi / 4,
        random_start: bool = True,
        scan_in_info: bool = True,
        render_mode: str | None = None,
        render_size: int = 512,
    ) -> None:
        self.obs_config = ObservationConfig(
            forms=observation,
            dtype=dtype,
            cartesian_size=cartesian_size,
            cartesian_resolution=cartesian_resolution,
        )
        if reward is None:
            reward = RewardConfig()
        elif isinstance(reward, Mapping):
            try:
                reward = RewardConfig(**reward)
            except TypeError as exc:
                raise ConfigError(
                    f"reward: {exc}; fields are translation_weight, rotation_weight, norm"
                ) from None
        elif not isinstance(reward, RewardConfig):
            raise ConfigError(f"reward must be a RewardConfig, a mapping or None, got {reward!r}")
        self.reward_config = reward
        self._scale = action_scale(max_translation_m, max_rotation_rad)
        self.random_start = bool(random_start)
        self.scan_in_info = bool(scan_in_info)
        check_choice("render_mode", render_mode, (None, *self.metadata["render_modes"]))
        self.render_mode = render_mode
        if not (isinstance(render_size, int) and render_size >= 16):
            raise ConfigError(f"render_size must be an integer >= 16, got {render_size!r}")

        self._cache: LRUCache[tuple[int, int], RadarScan] = LRUCache(_CACHE_SCANS)
        self._idx: int | None = None  # index of the current scan (the latest observation)
        self._needs_reset = True
        self.logs = self._open_logs(logs)
        first = self._first_scans()
        self.scan_shape = ScanShape.of(first[0])
        max_range = first[0].max_range_m
        self.geometry = self.obs_config.geometry(max_range)
        self.render_geometry = CartesianGeometry.fit_range(render_size, max_range)
        self.observation_space = observation_space(self.obs_config, self.scan_shape, self.geometry)
        self.action_space = action_space()

    # ------------------------------------------------------------ construction
    @staticmethod
    def _open_logs(logs: Any) -> list[RadarLog]:
        if isinstance(logs, (str, os.PathLike, RadarLog)):
            logs = [logs]
        try:
            items = list(logs)
        except TypeError:
            raise ConfigError(
                f"logs must be a log directory or a list of them, got {logs!r}"
            ) from None
        if not items:
            raise ConfigError("logs is empty: give one or more radar log directories")
        out = []
        for i, item in enumerate(items):
            if isinstance(item, RadarLog):
                out.append(item)
                continue
            if not isinstance(item, (str, os.PathLike)):
                raise ConfigError(f"logs[{i}] must be a path or a RadarLog, got {item!r}")
            try:
                out.append(RadarLog(Path(item)))
            except LogFormatError as exc:
                raise LogFormatError(f"logs[{i}]: {exc}") from exc
        return out

    def _first_scans(self) -> list[RadarScan]:
        """The first readable scan of each log, after checking they agree in shape."""
        scans: list[RadarScan] = []
        ref: ScanShape | None = None
        for i, log in enumerate(self.logs):
            idx, _ = self._next_readable(i, 0)
            if idx is None:
                raise LogFormatError(f"{log.path}: no scan of this log can be read")
            scan = log[idx]
            shape = ScanShape.of(scan)
            if self.obs_config.needs_doppler and shape.doppler_rows == 0:
                raise ConfigError(
                    f"{log.path}: its scans carry no up/down modulation (chirp resolved as "
                    f"{log.chirp.resolved!r}: {log.chirp.how}), so the observation forms "
                    f"{list(self.obs_config.forms)} cannot be built; use 'polar' or "
                    "'cartesian', or set chirp in its radar_config.json"
                )
            if ref is None:
                ref = shape
            elif (shape.azimuths, shape.bins) != (ref.azimuths, ref.bins) or (
                self.obs_config.needs_doppler and shape.doppler_rows != ref.doppler_rows
            ):
                raise LogFormatError(
                    f"{log.path}: scans of {shape.azimuths} azimuths × {shape.bins} bins, but "
                    f"{self.logs[0].path} has {ref.azimuths} × {ref.bins}; one environment "
                    "needs logs of one scan shape (make one environment per sensor setting)"
                )
            scans.append(scan)
        return scans

    # ---------------------------------------------------------------- reading
    def _read(self, log_i: int, idx: int) -> RadarScan:
        return self._cache.get((log_i, idx), lambda: self.logs[log_i][idx])

    def _next_readable(self, log_i: int, start: int) -> tuple[int | None, list[tuple[int, str]]]:
        """The first readable scan index ``>= start`` and the corrupt ones passed over."""
        skipped: list[tuple[int, str]] = []
        for idx in range(start, len(self.logs[log_i])):
            try:
                self._read(log_i, idx)
            except LogFormatError as exc:
                skipped.append((idx, str(exc)))
                continue
            return idx, skipped
        return None, skipped

    def _gt(self, prev: int, cur: int) -> NDArray[np.float64] | None:
        """True pose of scan ``cur`` in scan ``prev``'s frame, chained over skipped scans."""
        log = self.logs[self._log_i]
        if not log.has_ground_truth:
            return None
        direct = log.gt_between(int(log.timestamps[prev]), int(log.timestamps[cur]))
        if direct is not None:
            return direct
        pose = np.zeros(3)
        for j in range(prev + 1, cur + 1):
            g = log.gt_relative(j)
            if g is None:
                return None
            pose = compose(pose, g)
        return pose

    # ------------------------------------------------------------------ API
    @property
    def current_scan(self) -> RadarScan:
        """The scan of the latest observation."""
        if self._idx is None:
            raise gymnasium.error.ResetNeeded("call reset() before reading current_scan")
        return self._read(self._log_i, self._idx)

    @property
    def action_scale(self) -> NDArray[np.float64]:
        """``(3,)`` pose of a normalised action of ones: ``(s_t, s_t, s_θ)`` (m, m, rad)."""
        return self._scale.copy()

    def pose_to_action(self, pose: ArrayLike) -> NDArray[np.float64]:
        """The normalised action for a relative pose ``(t_x, t_y, θ)`` (m, m, rad)."""
        return encode_pose(pose, self._scale)

    def action_to_pose(self, action: ArrayLike) -> NDArray[np.float64]:
        """The relative pose a normalised action stands for (checks it like ``step``)."""
        return decode_action(action, self._scale)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, NDArray], dict[str, Any]]:
        """Start an episode at ``options["log"]`` / ``options["start"]`` (drawn when absent).

        Args:
            seed: seeds ``self.np_random``.
            options: ``"log"``: index into ``logs`` or one of their paths; ``"start"``:
                the first scan index (a corrupt scan moves it to the next readable one).
        """
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise ConfigError(
                f"reset options {unknown} are unknown; allowed: {list(RESET_OPTIONS)}"
            )
        self._log_i = self._resolve_log(options.get("log"))
        log = self.logs[self._log_i]
        start = options.get("start")
        if start is None:
            # Draw among scans that have a next scan, so an episode scores at least one step.
            last = max(len(log) - 1, 1)
            start = int(self.np_random.integers(0, last)) if self.random_start else 0
        elif not (isinstance(start, (int, np.integer)) and 0 <= start < len(log)):
            raise ConfigError(
                f"reset option start={start!r} is not a scan index of {log.path} "
                f"(0 to {len(log) - 1})"
            )
        idx, skipped = self._next_readable(self._log_i, int(start))
        if idx is None:
            raise LogFormatError(f"{log.path}: no readable scan from index {start} to the end")
        self._idx = idx
        self._prev_idx: int | None = None
        self._accounted = idx  # the scan whose pose ends the track
        self._step = 0
        self._track = EpisodeTrack(has_ground_truth=log.has_ground_truth)
        self._needs_reset = False
        obs = self._observe()
        info = self._info(skipped)
        return obs, info

    def _resolve_log(self, which: Any) -> int:
        n = len(self.logs)
        if which is None:
            return int(self.np_random.integers(n))
        if isinstance(which, (int, np.integer)) and not isinstance(which, bool):
            if 0 <= which < n:
                return int(which)
            raise ConfigError(f"reset option log={which} is out of range: there are {n} logs")
        if isinstance(which, (str, os.PathLike)):
            target = Path(which).resolve()
            for i, log in enumerate(self.logs):
                if log.path.resolve() == target:
                    return i
        raise ConfigError(
            f"reset option log={which!r} is neither an index below {n} nor one of "
            f"{[str(lg.path) for lg in self.logs]}"
        )

    def step(
        self, action: ArrayLike
    ) -> tuple[dict[str, NDArray], SupportsFloat, bool, bool, dict[str, Any]]:
        """Score ``action`` for the current scan, then move to the next scan.

        Raises:
            gymnasium.error.ResetNeeded: before the first ``reset`` or after an episode ended.
            InvalidActionError: ``action`` is not 3 finite numbers.
        """
        if self._needs_reset:
            raise gymnasium.error.ResetNeeded(
                "call reset() before step(): no episode is running (not started yet, or it "
                "terminated or was truncated)"
            )
        pose = decode_action(action, self._scale)
        log = self.logs[self._log_i]
        k = self._idx
        extra: dict[str, Any] = {"scored_index": int(k), "agent_relative": pose.copy()}
        reward = 0.0
        if self._prev_idx is None:
            extra["reward_reason"] = FIRST_SCAN_REASON
        else:
            gt = self._gt(self._prev_idx, k)
            self._track.add(pose, gt)
            self._accounted = k
            if gt is None:
                extra["reward_reason"] = (
                    f"{log.path} has no ground truth (gt/radar_odometry.csv), so the reward is 0"
                    if not log.has_ground_truth
                    else f"{log.path} has no ground-truth pose of scan {k} in scan "
                    f"{self._prev_idx}'s frame, so the reward is 0"
                )
            else:
                err = pose_error(pose, gt)
                reward = reward_of(err, self.reward_config)
                extra["gt_relative"] = gt
                extra["error"] = err
        extra["agent_pose"] = self._track.agent_pose
        gt_pose = self._track.gt_pose
        if gt_pose is not None:
            extra["gt_pose"] = gt_pose
        drift = self._track.drift()
        if drift is not None:
            extra["drift_pct"], extra["drift_deg_per_km"] = drift
            extra["kitti_segments"] = self._track.segments
            extra["gt_path_length_m"] = self._track.gt_path_length_m

        nxt, skipped = self._next_readable(self._log_i, k + 1)
        self._step += 1
        terminated = nxt is None
        if not terminated:
            self._prev_idx, self._idx = k, nxt
        if terminated:
            self._needs_reset = True
        obs = self._observe()
        info = self._info(skipped)
        info.update(extra)
        return obs, float(reward), bool(terminated), False, info

    # --------------------------------------------------------------- helpers
    def _dt(self) -> float:
        if self._prev_idx is None:
            return 0.0
        t = self.logs[self._log_i].timestamps
        return float(int(t[self._idx]) - int(t[self._prev_idx])) / 1e6

    def _observe(self) -> dict[str, NDArray]:
        scan = self._read(self._log_i, self._idx)
        return observe(scan, self._dt(), self.obs_config, self.scan_shape, self.geometry)

    def _info(self, skipped: list[tuple[int, str]]) -> dict[str, Any]:
        log = self.logs[self._log_i]
        info: dict[str, Any] = {
            "log": str(log.path),
            "log_index": int(self._log_i),
            "scan_index": int(self._idx),
            "episode_step": int(self._step),
            "timestamp": int(log.timestamps[self._idx]),
            "dt": self._dt(),
            "has_ground_truth": bool(log.has_ground_truth),
            "action_scale": self._scale.copy(),
        }
        if self._prev_idx is not None:
            info["previous_timestamp"] = int(log.timestamps[self._prev_idx])
        if self.scan_in_info:
            info["scan"] = self._read(self._log_i, self._idx)
        if skipped:
            info["skipped"] = tuple(skipped)
        return info

    def render(self) -> NDArray[np.uint8] | None:
        """The current Cartesian scan with the true (green) and agent's (red) trajectories."""
        if self.render_mode is None:
            gymnasium.logger.warn(
                "render() called without a render_mode; make the environment with "
                'render_mode="rgb_array"'
            )
            return None
        if self._idx is None:
            raise gymnasium.error.ResetNeeded("call reset() before render()")
        scan = self._read(self._log_i, self._idx)
        image = polar_to_cartesian(scan.power_float, scan, self.render_geometry)
        track = self._track
        gt = track.ground_truth
        if self._idx == self._accounted:
            anchor = track.gt_pose if gt is not None else track.agent_pose
        else:
            step_gt = None if gt is None else self._gt(self._accounted, self._idx)
            if step_gt is not None:
                anchor = compose(gt[-1], step_gt)
                gt = np.vstack([gt, anchor])
            else:
                anchor = track.agent_pose
        drift = track.drift()
        text = f"{self.logs[self._log_i].path.name} scan {self._idx}"
        if drift is not None:
            text += f"  drift {drift[0]:.2f}%"
        return render_frame(image, self.render_geometry, anchor, track.agent, gt, text)

    def close(self) -> None:
        """Forget cached scans (logs are read lazily; nothing else is held open)."""
        self._cache.clear()
