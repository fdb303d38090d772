"""A scripted geometric controller drives full laps within 0.06 m of the lane centre."""

from __future__ import annotations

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
