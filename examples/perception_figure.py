"""Draw the perception picture of the thesis's Fig. 3.9 for a few poses
====================================================================

For each pose: the LiDAR crop, the bird's-eye image, the FCN mask against the ground truth,
the Grid and Laplacian edges and the state grid of all four perceptions.

    python examples/perception_figure.py            # writes out/perception/figure_*.png
    python examples/perception_figure.py --quick    # one pose
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")


def main() -> None:
    """Write the pictures."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", default=bool(os.environ.get("SPIKESIM_QUICK")),
                    help="one pose instead of four (also set by SPIKESIM_QUICK=1)")
    ap.add_argument("--out", type=Path, default=Path("out/perception"),
                    help="folder for the PNGs (default out/perception)")
    args = ap.parse_args()
    import matplotlib.pyplot as plt

    from robotics.perception.figure import figure_for_pose

    poses = [
        dict(scenario="scenario1", s=6.0, lateral=0.08, heading_error_deg=10.0, fov_deg=15.0),
        dict(scenario="scenario3", s=4.5, lateral=-0.05, heading_error_deg=-5.0, fov_deg=30.0),
        dict(scenario="scenario2", s=3.0, lateral=0.0, heading_error_deg=0.0, fov_deg=15.0),
        dict(scenario="right_lane", s=12.0, lateral=0.05, heading_error_deg=5.0, fov_deg=15.0),
    ]
    for k, pose in enumerate(poses[:1] if args.quick else poses):
        path = args.out / f"figure_{k}_{pose['scenario']}.png"
        fig = figure_for_pose(**pose, path=path)
        plt.close(fig)
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
