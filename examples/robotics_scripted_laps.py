"""Scripted laps of every scenario, in each of its driving directions
==================================================================

Runs the kinematic and the dynamic robot (PyBullet velocity motors), prints the largest,
mean and RMS distance to the lane centre of every lap, and writes a top-view picture of each
lap with the trajectory coloured by the error (``out/robotics/laps/<scenario>_<mode>_<dir>.png``).

    python examples/robotics_scripted_laps.py            # both modes, ~40 s
    python examples/robotics_scripted_laps.py --quick    # kinematic only, a few seconds
"""

from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("MPLBACKEND", "Agg")
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from robotics.control.scripted import drive_lap
from robotics.world.render import save_top_view
from robotics.world.tracks import SCENARIOS, make_track

LIMIT = 0.06  # m, the bound on the distance to the lane centre


def main(argv: list[str] | None = None) -> int:
    """Drive the laps; exit status 1 if a lap fails or leaves the 0.06 m band."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        default=os.environ.get("SPIKESIM_QUICK") == "1",
        help="kinematic mode only (also set by SPIKESIM_QUICK=1)",
    )
    parser.add_argument(
        "--out",
        default=os.path.join("out", "robotics", "laps"),
        help="folder for the top-view pictures (default out/robotics/laps)",
    )
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    modes = ["kinematic"] if args.quick else ["kinematic", "dynamic"]
    ok = True
    print(
        f"{'scenario':<11} {'mode':<9} {'dir':>3} {'lap':>4} {'steps':>6} {'max|d| m':>9} "
        f"{'mean|d| m':>9} {'rms m':>8} {'time s':>7}"
    )
    for mode in modes:
        for name in SCENARIOS:
            track = make_track(name)
            for direction in track.directions:
                t0 = time.perf_counter()
                lap = drive_lap(track, direction, mode=mode)
                dt = time.perf_counter() - t0
                ok &= lap.lap_completed and lap.max_abs_error < LIMIT
                print(
                    f"{name:<11} {mode:<9} {direction:>+3d} {lap.lap_completed!s:>4} "
                    f"{lap.steps:>6d} {lap.max_abs_error:>9.4f} {lap.mean_abs_error:>9.4f} "
                    f"{lap.rms_error:>8.4f} {dt:>7.2f}"
                )
                tag = "ccw" if direction == 1 else "cw"
                path = os.path.join(args.out, f"{name}_{mode}_{tag}.png")
                save_top_view(
                    path,
                    track,
                    lap.xy,
                    lap.distance,
                    direction=direction,
                    title=f"{name}, {mode}, direction {direction:+d}: "
                    f"max |d| = {lap.max_abs_error * 100:.2f} cm",
                )
    print(f"pictures in {args.out}/; all laps within {LIMIT} m: {ok}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
