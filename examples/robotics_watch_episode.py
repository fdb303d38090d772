"""Watch an episode of the SNN lane-keeping env: bird's-eye GIF and a top-view picture
===================================================================================

A scripted geometric controller drives ``spikesim/LaneKeepingSNN-v0``; every few steps the
env renders a bird's-eye frame (PyBullet's TinyRenderer, works headless). The script writes

* ``out/robotics/episode.gif``: the bird's-eye animation,
* ``out/robotics/episode_top.png``: the whole trajectory on the track, coloured by the
  distance to the lane centre,
* ``out/robotics/episode_points.png``: the last cropped LiDAR cloud and its 4×4 state.

    python examples/robotics_watch_episode.py --scenario scenario2
    python examples/robotics_watch_episode.py --quick
    python examples/robotics_watch_episode.py --gui      # PyBullet window (needs a display)
"""

from __future__ import annotations

import argparse
import os
import sys

os.environ.setdefault("MPLBACKEND", "Agg")
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np

import robotics  # noqa: F401  (registers the envs)
from robotics.control.scripted import GeometricController
from robotics.world.render import save_gif, save_top_view


def main(argv: list[str] | None = None) -> int:
    """Run one episode and write the pictures."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--scenario",
        default="scenario1",
        help="scenario1 (default), scenario2, scenario3 or right_lane",
    )
    parser.add_argument("--steps", type=int, default=1200, help="control steps (50 ms each)")
    parser.add_argument("--every", type=int, default=20, help="render every N steps")
    parser.add_argument("--gui", action="store_true", help="open the PyBullet GUI")
    parser.add_argument(
        "--quick",
        action="store_true",
        default=os.environ.get("SPIKESIM_QUICK") == "1",
        help="60 steps (also set by SPIKESIM_QUICK=1)",
    )
    parser.add_argument(
        "--out", default=os.path.join("out", "robotics"), help="folder for the GIF and top view"
    )
    args = parser.parse_args(argv)
    if args.quick:
        args.steps, args.every = 60, 20
    os.makedirs(args.out, exist_ok=True)
    env = gym.make(
        "spikesim/LaneKeepingSNN-v0",
        scenario=args.scenario,
        render_mode="human" if args.gui else "rgb_array",
    ).unwrapped
    ctl = GeometricController()
    frames, xy, dist = [], [], []
    try:
        obs, info = env.reset(seed=0)
        for step in range(args.steps):
            xy.append(info["pose"][:2])
            dist.append(info["distance"])
            if step % args.every == 0 and not args.gui:
                frames.append(env.render())
            obs, _, term, trunc, info = env.step(np.float32(ctl(env.lane_state)))
            if term or trunc:
                break
        xy.append(info["pose"][:2])
        dist.append(info["distance"])
        points = env.crop_points()
        track, direction = env.track, env.direction
    finally:
        env.close()
    if frames:
        print("wrote", save_gif(frames, os.path.join(args.out, "episode.gif"), fps=10))
    print(
        "wrote",
        save_top_view(
            os.path.join(args.out, "episode_top.png"),
            track,
            np.array(xy),
            np.array(dist),
            direction=direction,
        ),
    )
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(9, 4.5))
    sc = a0.scatter(-points[:, 1], points[:, 0], c=points[:, 2], s=2, cmap="viridis")
    a0.set_xlabel("right (m)")
    a0.set_ylabel("forward (m)")
    a0.set_aspect("equal")
    a0.set_title(f"crop points ({len(points)})")
    fig.colorbar(sc, ax=a0, label="z, sensor frame (m)")
    im = a1.imshow(obs, cmap="magma")
    a1.set_title("height-band state (rows far → near)")
    fig.colorbar(im, ax=a1, label="curb hits")
    fig.tight_layout()
    path = os.path.join(args.out, "episode_points.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print("wrote", path)
    print(
        f"{len(dist) - 1} steps, mean |d| = {np.mean(np.abs(dist)):.4f} m, "
        f"max |d| = {np.max(np.abs(dist)):.4f} m"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
