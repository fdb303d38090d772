"""Time per frame of every perception on real scans, on one CPU core.

Run ``python benchmarks/bench_perception.py`` (``--quick`` for a few frames). Prints, per
perception, the mean and median milliseconds per frame, and for the FCN where the time goes
(bird's-eye image, network, edges + pooling). The 160 × 80 network is timed with the same
architecture and random weights (only the 80 × 40 model ships).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def _time(fn, frames, repeat: int) -> np.ndarray:
    fn(frames[0])  # warm-up
    out = []
    for _ in range(repeat):
        for f in frames:
            t = time.perf_counter()
            fn(f)
            out.append(time.perf_counter() - t)
    return np.asarray(out) * 1e3


def main() -> None:
    """Run the benchmark and print a table."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", default=bool(os.environ.get("SPIKESIM_QUICK")),
                    help="fewer frames (also set by SPIKESIM_QUICK=1)")
    args = ap.parse_args()
    import torch

    torch.set_num_threads(1)
    from robotics.perception import BirdsEyeConfig, birdseye_image, make_perception
    from robotics.perception.edges import grid_edges, pool_lower
    from robotics.perception.fcn import FCN8s, predict_probability
    from robotics.perception.figure import scan_pose

    n_frames, repeat = (4, 2) if args.quick else (20, 10)
    frames = [
        scan_pose("scenario1", s=float(s), lateral=0.1 * np.sin(s), fov_deg=fov)["points"]
        for s, fov in zip(np.linspace(0.5, 25.0, n_frames), [15.0, 30.0] * n_frames, strict=False)
    ]
    print(
        f"{len(frames)} real scans (scenario 1, ±15°/±30°), {repeat} passes, "
        f"torch threads = {torch.get_num_threads()}"
    )
    print(f"{'perception':<34}{'mean ms':>10}{'median ms':>11}")
    for name, kw in [
        ("height_band", {"state_shape": (4, 4)}),
        ("grid_gradient", {"state_shape": (4, 8)}),
        ("fcn_grid", {}),
        ("fcn_laplacian", {}),
    ]:
        p = make_perception(name, **kw)
        t = _time(p, frames, repeat)
        print(f"{name + ' ' + str(p.state_shape):<34}{t.mean():>10.3f}{np.median(t):>11.3f}")

    p = make_perception("fcn_grid")
    cfg = p.birdseye
    imgs = [birdseye_image(p._prepare(f), cfg) for f in frames]
    masks = [(predict_probability(p.model, im) > 0.5).astype(np.float32) for im in imgs]
    t_bev = _time(lambda f: birdseye_image(p._prepare(f), cfg), frames, repeat)
    t_net = _time(lambda im: predict_probability(p.model, im), imgs, repeat)
    t_edge = _time(lambda m: pool_lower(grid_edges(m), (8, 8)), masks, repeat)
    print(
        "fcn_grid 80x40 breakdown: "
        f"bird's-eye {np.median(t_bev):.3f} ms, network {np.median(t_net):.3f} ms, "
        f"edges+pool {np.median(t_edge):.3f} ms (medians)"
    )
    big = BirdsEyeConfig(pixel_size=0.025)
    net = FCN8s().eval()
    big_imgs = [birdseye_image(p._prepare(f), big) for f in frames]
    t_big = _time(lambda im: predict_probability(net, im), big_imgs, repeat)
    print(
        f"network at 160x80 (random weights): median {np.median(t_big):.3f} ms, "
        f"mean {t_big.mean():.3f} ms"
    )


if __name__ == "__main__":
    main()
