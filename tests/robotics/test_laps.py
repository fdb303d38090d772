"""A scripted geometric controller drives full laps within 0.06 m of the lane centre."""

from __future__ import annotations

import warnings
from types import SimpleNamespace

import pytest

from robotics.control.scripted import GeometricController, drive_lap
from robotics.world.tracks import make_track

pytestmark = pytest.mark.robotics

CASES = [
    (name, d)
    for name in ("scenario1", "scenario2", "scenario3", "right_lane")
    for d in make_track(name).directions
]


@pytest.mark.parametrize(("scenario", "direction"), CASES)
def test_kinematic_full_lap_within_6cm(scenario: str, direction: int) -> None:
    result = drive_lap(scenario, direction, mode="kinematic")
    assert result.lap_completed and not result.off_track
    assert result.max_abs_error < 0.06
    lap_time = make_track(scenario).lap_length(direction) / GeometricController().speed
    assert result.steps == pytest.approx(lap_time / 0.05, rel=0.01)


def test_dynamic_part_lap_within_6cm() -> None:
    # the full dynamic laps run in examples/robotics_scripted_laps.py (about 4 s each)
    result = drive_lap("scenario1", -1, mode="dynamic", max_steps=600)
    assert result.steps == 600
    assert result.max_abs_error < 0.06


class _StraightLap:
    """A stand-in environment whose lap of 30.4037 m ends 0.0037 m past the bar's total
    (30.40: the bar rounds the lap length to centimetres)."""

    def __init__(self, n_steps: int) -> None:
        self.track = SimpleNamespace(lap_length=lambda direction: 30.4037)
        self.n_steps = n_steps
        self.step_count = 0

    def _info(self) -> dict:
        progress = 30.4037 * self.step_count / self.n_steps
        done = self.step_count == self.n_steps
        return {"distance": 0.01, "pose": (progress, 0.0, 0.0), "progress": progress,
                "off_track": False, "lap_completed": done}

    def reset(self, seed: int, options: dict) -> tuple[None, dict]:
        self.step_count = 0
        return None, self._info()

    def step(self, action: int) -> tuple[None, float, bool, bool, dict]:
        self.step_count += 1
        info = self._info()
        return None, 0.0, info["lap_completed"], False, info


def test_test_lap_progress_bar_stays_within_its_total(capsys: pytest.CaptureFixture) -> None:
    from robotics.experiments.run_folder import drive_test_lap

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # tqdm warns when n passes total ("clamping frac")
        d, xy, end = drive_test_lap(_StraightLap(10), +1, 0, lambda obs, info: 0,
                                    progress=True, refresh_every=1)
    assert end == "lap" and d.shape == (10,) and xy.shape == (10, 2)
    err = capsys.readouterr().err
    assert "30.4/30.4 m" in err
    assert err.count("3.0/30.4 m") == 1  # each refresh prints the bar once
