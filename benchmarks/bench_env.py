"""Control steps per second of the lane-keeping envs, and where the time goes.

Runs the scripted geometric controller (so the robot stays on the lane) in

* the SNN env: kinematic robot, fast-path scan, ±15° (the training configuration), and for
  comparison PyBullet's ray caster instead of the Numba one, the full 360° scan and ±30°;
* the DQN env (one step = 10 control steps of 50 ms, one scan).

and prints steps/s, the real-time factor and the per-phase times the env accumulates
(``env.timings``: physics, lidar = ray casting + crop, perception, track = lane tracking;
"other" is the rest of ``step``: action checks, info dict, Python overhead). Target
(issue 4): ≥ 80 control steps/s for the SNN env with the fast path on one core.

Usage::

    python benchmarks/bench_env.py            # 1500 steps per configuration
    python benchmarks/bench_env.py --steps 300 --quick
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import gymnasium as gym
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import robotics  # noqa: F401  (registers the envs)
from robotics.control.scripted import GeometricController

TARGET = 80.0  # control steps/s


def _discrete(env: gym.Env, ctl: GeometricController) -> int:
    """Pick the DQN action whose wheel pair is closest to the geometric controller's."""
    want = np.array(ctl(env.lane_state))
    pairs = np.array(env.wheel_actions)
    return int(np.argmin(np.abs(pairs - want).sum(axis=1)))


def bench(env_id: str, steps: int, label: str, **kwargs: object) -> dict[str, float]:
    """Run ``steps`` env steps; return steps/s and per-phase ms per step."""
    env = gym.make(env_id, **kwargs).unwrapped
    ctl = GeometricController()
    dqn = env_id.endswith("DQN-v0")
    try:
        env.reset(seed=0)
        for _ in range(20):  # warm-up
            env.step(_discrete(env, ctl) if dqn else np.float32(ctl(env.lane_state)))
        env.reset(seed=0)
        env.reset_timings()
        t0 = time.perf_counter()
        t_reset = 0.0
        for _ in range(steps):
            action = _discrete(env, ctl) if dqn else np.float32(ctl(env.lane_state))
            _, _, term, trunc, _ = env.step(action)
            if term or trunc:
                t1 = time.perf_counter()
                env.reset()
                t_reset += time.perf_counter() - t1
        wall = time.perf_counter() - t0 - t_reset
        n_rays = (
            len(env.lidar.fast_ray_indices(env.robot.mount.z, env.world.max_obstacle_height))
            if env.fast_path
            else env.lidar.n_rays
        )
    finally:
        env.close()
    per_step = {k: 1e3 * v / steps for k, v in env.timings.items()}
    per_step["other"] = 1e3 * wall / steps - sum(per_step.values())
    sim_per_step = env.control_steps_per_action * 0.05
    result = {
        "steps_per_s": steps / wall,
        "rtf": steps * sim_per_step / wall,
        "rays": n_rays,
        **per_step,
    }
    parts = "  ".join(f"{k} {v:6.3f}" for k, v in per_step.items())
    print(
        f"{label:<44} {result['steps_per_s']:8.1f} steps/s  ×{result['rtf']:5.1f} real time  "
        f"rays {n_rays:6d}  ms/step: {parts}"
    )
    return result


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns 0 (a benchmark never fails on speed)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=1500, help="env steps per configuration")
    parser.add_argument("--quick", action="store_true", help="only the two headline numbers")
    args = parser.parse_args(argv)
    snn, dqn = "spikesim/LaneKeepingSNN-v0", "spikesim/LaneKeepingDQN-v0"
    print(f"steps per configuration: {args.steps} (scenario 1, scripted controller, one core)")
    head = bench(snn, args.steps, "SNN kinematic fast path ±15° (target)", info_points=False)
    bullet = bench(
        snn,
        args.steps,
        "SNN same, PyBullet rayTestBatch",
        lidar_backend="pybullet",
        info_points=False,
    )
    print(
        f"Numba ray caster against PyBullet's in the same run: LiDAR "
        f"{bullet['lidar'] / head['lidar']:.1f}x faster, whole step "
        f"{head['steps_per_s'] / bullet['steps_per_s']:.1f}x"
    )
    bench(dqn, max(1, args.steps // 10), "DQN kinematic fast path ±15° (0.5 s steps)")
    if not args.quick:
        bench(snn, args.steps, "SNN kinematic fast path ±15°, info points", info_points=True)
        bench(snn, args.steps, "SNN kinematic fast path ±30°", vertical_fov=30.0, info_points=False)
        for backend in ("numba", "pybullet"):
            bench(
                snn,
                max(1, args.steps // 5),
                f"SNN kinematic full 360° scan ±15°, {backend}",
                fast_path=False,
                lidar_backend=backend,
                info_points=False,
            )
        bench(
            snn,
            max(1, args.steps // 5),
            "SNN dynamic fast path ±15°",
            mode="dynamic",
            info_points=False,
        )
    verdict = "meets" if head["steps_per_s"] >= TARGET else "MISSES"
    print(
        f"SNN env (kinematic, fast path, ±15°): {head['steps_per_s']:.1f} control steps/s "
        f"{verdict} the target of {TARGET:.0f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
