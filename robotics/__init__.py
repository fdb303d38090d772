"""LiDAR lane-keeping study: tracks, PyBullet world, robot, VLP-16, Gymnasium envs.

Importing the package registers the environments ``spikesim/LaneKeepingSNN-v0`` and
``spikesim/LaneKeepingDQN-v0`` (see :mod:`robotics.envs`); the simulator modules
(:mod:`robotics.world`, :mod:`robotics.robot`, :mod:`robotics.lidar`) load PyBullet only when
imported.
"""

from robotics import envs as envs

__all__ = ["envs"]
