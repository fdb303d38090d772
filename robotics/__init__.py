"""LiDAR lane-keeping study: tracks, PyBullet world, robot, VLP-16, Gymnasium envs.

Importing the package registers the environments ``spikesim/LaneKeepingSNN-v0`` and
``spikesim/LaneKeepingDQN-v0`` (see :mod:`robotics.envs`) when Gymnasium is installed (the
``robotics`` extra); without it the package still imports, and a module that needs a missing
extra says which one to install. The package reads in the order the data
flows: :mod:`robotics.world` (tracks, PyBullet scene, robot), :mod:`robotics.sensors` (LiDAR),
:mod:`robotics.perception` (points → state), :mod:`robotics.envs` (Gymnasium),
:mod:`robotics.control` (controllers) and :mod:`robotics.experiments` (configs, training and
test commands, run folders, figures, tables). The PyBullet modules load PyBullet only when
imported.
"""

from importlib.util import find_spec

if find_spec("gymnasium") is not None:
    from robotics import envs as envs
