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

from fusionodom.registry import lazy_exports

#: The registered Gymnasium id.
ENV_ID = "fusionodom/RadarReplay-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="fusionodom.envs.replay:RadarReplayEnv")

_LAZY = {
    ".action": ("InvalidActionError", "action_scale", "decode_action", "encode_pose"),
    ".agent": ("PipelineAgent", "scan_of"),
    ".observation": ("DT_MAX_S", "FORMS", "ObservationConfig"),
    ".replay": ("FIRST_SCAN_REASON", "RESET_OPTIONS", "RadarReplayEnv"),
    ".reward": ("RewardConfig", "pose_error", "reward_of"),
    ".track": ("EpisodeTrack",),
}
__getattr__, __dir__, __all__ = lazy_exports(__name__, _LAZY, eager=("ENV_ID",))
