"""The R-STDP lane keeper's control loop, written out with the package's building blocks
=====================================================================================

``python -m robotics train rstdp`` runs this loop with checkpoints, metrics and figures; here
it is in a few lines: a Gymnasium env, the spiking network (spikesim) and the steering-wheel
model. Each 50 ms step the network gets the state and the previous step's reward (the signed
distance to the lane centre, m) and returns two spike counts; the steering model turns them
into wheel speeds (rad/s).

    python examples/robotics_rstdp_loop.py            # 8 000 steps on scenario 1
    python examples/robotics_rstdp_loop.py --quick    # 300 steps
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import robotics  # noqa: F401  (registers the envs)
from robotics.control.rstdp import RSTDPNetwork
from robotics.control.steering import SteeringWheel
from robotics.experiments.config import preset_config


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=8000, help="training steps of 50 ms")
    ap.add_argument("--quick", action="store_true", help="300 steps")
    args = ap.parse_args()
    steps = 300 if args.quick else args.steps

    config = preset_config("s1_height")  # height band, 4×4 cells, thesis constants
    env = gym.make("spikesim/LaneKeepingSNN-v0", **config.env_kwargs())
    network = RSTDPNetwork(config.network_config(), seed=0)
    steering = SteeringWheel(config.steering_config())

    obs, info = env.reset(seed=0)
    reward = info["distance"]
    episode_end = []
    for step in range(1, steps + 1):
        n_left, n_right = network.step(obs, reward)
        obs, reward, terminated, truncated, info = env.step(
            np.float32(steering(n_left, n_right)))
        if terminated or truncated:
            network.step(obs, reward)  # the step that ended the episode still trains
            episode_end.append((step, "lap" if info["lap_completed"] else
                                "off track" if info["off_track"] else "cap",
                                info["progress"]))
            obs, info = env.reset()
            reward = info["distance"]
            steering.reset()
    env.close()
    for step, how, progress in episode_end:
        print(f"episode ended at step {step}: {how} after {progress:.1f} m")
    w = network.weights()
    print(f"{steps} steps; weights to the left neuron {w[0].min():.0f}..{w[0].max():.0f} pA, "
          f"to the right neuron {w[1].min():.0f}..{w[1].max():.0f} pA")


if __name__ == "__main__":
    main()
