"""``PipelineAgent``: a :class:`~fusionodom.pipeline.Pipeline` acting in the replay env.

A pipeline needs whole :class:`~fusionodom.core.RadarScan` objects (per-azimuth angles,
timestamps and chirps), not only the observation arrays. The environment therefore
names the scan of every observation in ``info``:

- ``info["scan"]``: the ``RadarScan`` itself (when the environment was made with
  ``scan_in_info=True``, the default);
- ``info["log"]`` and ``info["scan_index"]``: where to read it otherwise (the agent
  opens the log once and reads the scan from disk).

The agent feeds each scan to :meth:`Pipeline.step` and answers with the resulting
relative pose (this scan in the previous scan's frame), normalised by
``info["action_scale"]``. ``info["episode_step"] == 0`` marks a new episode and resets
the pipeline, so on a clean log one episode from scan 0 gives exactly the relative
poses of :meth:`Pipeline.run` (``tests/test_env_agent.py`` checks this) for estimators
without lookahead. The agent streams (it acts on each scan as it comes), so an estimator
with a one-scan lookahead (the correlative default, ``deskew.lookahead=1``) gives it the
causal estimates, flagged ``info["lookahead"] = 0``, with one ``WARNING:`` line from
:meth:`Pipeline.step`; set ``deskew.lookahead=0`` for a pipeline meant to stream.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fusionodom.core import RadarScan
from fusionodom.errors import ConfigError
from fusionodom.io import RadarLog
from fusionodom.pipeline import Pipeline, PipelineStep

__all__ = ["PipelineAgent", "scan_of"]

_NEEDED = ("log", "scan_index", "episode_step", "action_scale")


def scan_of(info: Mapping[str, Any], logs: dict[str, RadarLog] | None = None) -> RadarScan:
    """The scan an observation was made from: ``info["scan"]``, or read from its log.

    Args:
        info: the ``info`` returned with the observation.
        logs: an optional cache of opened logs by path (filled in as logs are opened).
    """
    scan = info.get("scan")
    if isinstance(scan, RadarScan):
        return scan
    try:
        path, idx = str(info["log"]), int(info["scan_index"])
    except KeyError as exc:
        raise ConfigError(
            f"info lacks {exc}: give the info returned by RadarReplayEnv.reset()/step() "
            "(of one environment, not a vector of them)"
        ) from None
    cache = logs if logs is not None else {}
    log = cache.get(path)
    if log is None:
        log = cache[path] = RadarLog(Path(path))
    return log[idx]


class PipelineAgent:
    """Acts in :class:`~fusionodom.envs.replay.RadarReplayEnv` with a pipeline.

    Args:
        pipeline: the pipeline; it is reset at the start of every episode.

    Attributes:
        last_step: the :class:`~fusionodom.pipeline.PipelineStep` behind the latest action.
    """

    def __init__(self, pipeline: Pipeline) -> None:
        if not isinstance(pipeline, Pipeline):
            raise ConfigError(
                f"PipelineAgent needs a fusionodom Pipeline, got {type(pipeline).__name__}"
            )
        self.pipeline = pipeline
        self.last_step: PipelineStep | None = None
        self._logs: dict[str, RadarLog] = {}
        self._last_key: tuple[str, int, int] | None = None
        self._last_action: NDArray[np.float64] | None = None

    def reset(self) -> None:
        """Forget the episode (called automatically when ``info["episode_step"] == 0``)."""
        self.pipeline.reset()
        self.last_step = None
        self._last_key = None
        self._last_action = None

    def act(self, observation: Mapping[str, Any], info: Mapping[str, Any]) -> NDArray[np.float64]:
        """The normalised action for the scan of ``observation``.

        Args:
            observation: the observation (unused: the pipeline reads the scan itself).
            info: the matching ``info``; see the module docstring for the keys used.

        Returns:
            ``(3,)`` float64 action: the pipeline's pose of this scan in the previous
            scan's frame divided by ``info["action_scale"]``.
        """
        missing = [k for k in _NEEDED if k not in info]
        if missing:
            raise ConfigError(
                f"info lacks {missing}: give the info returned by RadarReplayEnv.reset()/step()"
            )
        step_no = int(info["episode_step"])
        key = (str(info["log"]), int(info["scan_index"]), int(info.get("log_index", 0)))
        if step_no == 0:
            self.reset()
        elif key == self._last_key and self._last_action is not None:
            # The terminal observation repeats the last scan: answer it again, do not
            # feed the pipeline the same scan twice.
            return self._last_action.copy()
        scan = scan_of(info, self._logs)
        self.last_step = self.pipeline.step(scan)
        action = np.asarray(self.last_step.relative, dtype=np.float64) / np.asarray(
            info["action_scale"], dtype=np.float64
        )
        self._last_key, self._last_action = key, action.copy()
        return action
