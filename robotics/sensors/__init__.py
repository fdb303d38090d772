"""Sensors of the robot: :mod:`robotics.sensors.lidar`, a Velodyne VLP-16 cast with PyBullet's
batched ray test, returning sensor-frame points cropped to the 4 m × 2 m area ahead."""
