"""Gymnasium environments: ``RadarReplayEnv`` and the agents that act in it.

Importing this package (``import fusionodom`` does) registers
``fusionodom/RadarReplay-v0``, so ``gymnasium.make("fusionodom/RadarReplay-v0",
logs=[...])`` works. Re-importing or reloading does not register it twice.
"""

import gymnasium

from fusionodom.envs.action import InvalidActionError, action_scale, decode_action, encode_pose
from fusionodom.envs.agent import PipelineAgent, scan_of
from fusionodom.envs.observation import DT_MAX_S, FORMS, ObservationConfig
from fusionodom.envs.replay import FIRST_SCAN_REASON, RESET_OPTIONS, RadarReplayEnv
from fusionodom.envs.reward import RewardConfig, pose_error, reward_of
from fusionodom.envs.track import EpisodeTrack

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

#: The registered Gymnasium id.
ENV_ID = "fusionodom/RadarReplay-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="fusionodom.envs.replay:RadarReplayEnv")
