"""Pictures (top view, bird's-eye, GIF) and the robotics examples in quick mode."""

from __future__ import annotations

import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from PIL import Image

from robotics.control.scripted import drive_lap
from robotics.world.render import overhead_camera_image, plot_top_view, save_gif, save_top_view
from robotics.world.scene import World
from robotics.world.tracks import make_track

pytestmark = pytest.mark.robotics

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_top_view_png(tmp_path) -> None:
    track = make_track("scenario3")
    lap = drive_lap(track, -1, max_steps=400)
    path = save_top_view(str(tmp_path / "top.png"), track, lap.xy, lap.distance, direction=-1)
    img = np.asarray(Image.open(path))
    assert img.shape[0] > 300 and img.shape[1] > 300
    ax = plot_top_view(track)
    assert ax.get_aspect() == 1.0
    # the figure-eight curbs are drawn cut at the crossing
    ax = plot_top_view(make_track("scenario2"))
    curbs = [line.get_xydata() for line in ax.lines if line.get_color() == "0.3"]
    assert len(curbs) >= 4
    for xy in curbs:
        inside = (np.abs(xy[:, 0] - 4.5) < 0.45) & (np.abs(xy[:, 1] - 4.5) < 0.45)
        assert not inside.any()


def test_birdseye_and_gif(tmp_path) -> None:
    with World(make_track("scenario1")) as world:
        a = overhead_camera_image(world, (5.0, 0.5, 0.0), size=64)
        b = overhead_camera_image(world, (5.0, 0.5, np.pi / 2), size=64)
    assert a.shape == (64, 64, 3) and a.dtype == np.uint8
    assert not np.array_equal(a, b)
    path = save_gif([a, b], str(tmp_path / "ep.gif"))
    assert Image.open(path).n_frames == 2
    with pytest.raises(ValueError, match="save_gif needs at least one frame"):
        save_gif([], str(tmp_path / "none.gif"))


@pytest.mark.parametrize("script", ["robotics_scripted_laps.py", "robotics_watch_episode.py"])
def test_example_quick(script: str, tmp_path) -> None:
    env = {**os.environ, "MPLBACKEND": "Agg", "SPIKESIM_QUICK": "1"}
    proc = subprocess.run(
        [sys.executable, os.path.join(ROOT, "examples", script), "--quick", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert any(name.endswith(".png") for name in os.listdir(tmp_path))


def test_rstdp_loop_example_quick() -> None:
    # the timeout guards against a hang, it is no time limit: on a fresh machine this
    # subprocess may compile the plastic loop first (3-5 min on a busy 2-core machine)
    proc = subprocess.run(
        [sys.executable, os.path.join(ROOT, "examples", "robotics_rstdp_loop.py"), "--quick"],
        capture_output=True, text=True, timeout=600, cwd=ROOT, check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "300 steps; weights to the left neuron" in proc.stdout
