"""The robot's world: analytic tracks, the PyBullet scene, the robot, pictures of the world.

* :mod:`robotics.world.tracks`: tracks as line and arc segments, the single source of the
  curb geometry, the signed distance to the lane centre, lap progress and start poses (no
  PyBullet needed);
* :mod:`robotics.world.scene`: :class:`~robotics.world.scene.World`, a ground plane and one
  static curb mesh in a PyBullet client;
* :mod:`robotics.world.robot`: :class:`~robotics.world.robot.DiffDriveRobot`, a Pioneer
  P3-DX-sized differential drive (wheel commands in rad/s, 50 ms control steps);
* :mod:`robotics.world.render`: top-view plots of trajectories, overhead camera renders, GIFs.

The PyBullet modules load PyBullet only when imported.
"""
