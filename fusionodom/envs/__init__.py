"""Gymnasium environments: ``RadarReplayEnv`` and the agents that act in it.

Importing this package registers ``fusionodom/RadarReplay-v0`` with a string entry
point (``"fusionodom.envs.replay:RadarReplayEnv"``), so ``gymnasium.make(
"fusionodom/RadarReplay-v0", logs=[...])`` works; re-importing or reloading does not
register it twice. ``import fusionodom`` registers it too when Gymnasium is already
imported; otherwise ``gymnasium.make("fusionodom.envs:fusionodom/RadarReplay-v0")``
imports this package first. The environment's modules (and the pipeline they drive)
are loaded on first use of a name below.
"""

import gymnasium

from fusionodom.registry import lazy_attributes

#: The registered Gymnasium id.
ENV_ID = "fusionodom/RadarReplay-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="fusionodom.envs.replay:RadarReplayEnv")

_LAZY = {
    "InvalidActionError": ".action",
    "action_scale": ".action",
    "decode_action": ".action",
    "encode_pose": ".action",
    "PipelineAgent": ".agent",
    "scan_of": ".agent",
    "DT_MAX_S": ".observation",
    "FORMS": ".observation",
    "ObservationConfig": ".observation",
    "FIRST_SCAN_REASON": ".replay",
    "RESET_OPTIONS": ".replay",
    "RadarReplayEnv": ".replay",
    "RewardConfig": ".reward",
    "pose_error": ".reward",
    "reward_of": ".reward",
    "EpisodeTrack": ".track",
}
__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)

__all__ = [
    "DT_MAX_S",
    "ENV_ID",
    "FIRST_SCAN_REASON",
    "FORMS",
    "EpisodeTrack",
    "InvalidActionError",
    "ObservationConfig",
    "PipelineAgent",
    "RESET_OPTIONS",
    "RadarReplayEnv",
    "RewardConfig",
    "action_scale",
    "decode_action",
    "encode_pose",
    "pose_error",
    "reward_of",
    "scan_of",
]
