"""Gymnasium environments of the lane-keeping study, registered on import.

========================================  =============================================
id                                        class
========================================  =============================================
``spikesim/LaneKeepingSNN-v0``            :class:`~robotics.envs.lane_keeping.LaneKeepingSNNEnv`
``spikesim/LaneKeepingDQN-v0``            :class:`~robotics.envs.lane_keeping.LaneKeepingDQNEnv`
========================================  =============================================

Keyword arguments of ``gymnasium.make`` go to the class (``scenario``, ``mode``,
``perception``, ...). The step cap is applied inside the envs (it depends on the scenario),
so no ``TimeLimit`` wrapper is added.
"""

from __future__ import annotations

from typing import Any

from robotics._extras import needs_extra

with needs_extra(__name__):
    import gymnasium as gym

__all__ = ["ENV_IDS", "LaneKeepingDQNEnv", "LaneKeepingSNNEnv"]

ENV_IDS = {
    "spikesim/LaneKeepingSNN-v0": "robotics.envs.lane_keeping:LaneKeepingSNNEnv",
    "spikesim/LaneKeepingDQN-v0": "robotics.envs.lane_keeping:LaneKeepingDQNEnv",
}

for _env_id, _entry in ENV_IDS.items():
    if _env_id not in gym.registry:
        gym.register(id=_env_id, entry_point=_entry, nondeterministic=False)


def __getattr__(name: str) -> Any:
    # the env classes import pybullet; load them only when asked for
    if name in ("LaneKeepingSNNEnv", "LaneKeepingDQNEnv", "LaneKeepingBase"):
        from robotics.envs import lane_keeping

        return getattr(lane_keeping, name)
    raise AttributeError(f"module 'robotics.envs' has no attribute {name!r}")
