"""Track model: dimensions from the spec, sign conventions, latching at the crossing."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robotics.world.tracks import SCENARIOS, LaneTracker, make_track

pytestmark = pytest.mark.robotics

LAPS = {
    ("scenario1", 1): 10 + 6.5 * math.pi,
    ("scenario1", -1): 10 + 6.5 * math.pi,
    ("scenario2", 1): 8 + 6 * math.pi,
    ("scenario3", 1): 20 + 4 * math.pi,
    ("scenario3", -1): 20 + 4 * math.pi,
    # right-hand lane = road centre offset 0.25 m to the right of the driving direction
    ("right_lane", 1): 10 + math.pi * (0.5 * 2.25 + 2.25 + 0.5 * 2.75 + 2.25),
    ("right_lane", -1): 10 + math.pi * (0.5 * 1.75 + 1.75 + 0.5 * 3.25 + 1.75),
}


@pytest.mark.parametrize(("name", "direction"), list(LAPS))
def test_lap_length_and_closed(name: str, direction: int) -> None:
    track = make_track(name)
    path = track.path(direction)
    assert path.length == pytest.approx(LAPS[name, direction], abs=1e-9)
    x, y, _yaw = path.start_pose
    assert path.pose_at(path.length - 1e-12)[:2] == pytest.approx((x, y), abs=1e-9)
    # every segment is tangent-continuous with the next
    for a, b in zip(path.segments, path.segments[1:] + path.segments[:1], strict=True):
        xe, ye, he = a.end
        assert (xe, ye) == pytest.approx((b.x0, b.y0), abs=1e-9)
        assert math.remainder(he - b.heading0, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


def test_scenario1_geometry_from_spec() -> None:
    track = make_track("scenario1")
    fwd = track.path(1)
    assert fwd.start_pose == pytest.approx((2.5, 0.5, 0.0))
    # straight, left, straight, left, right, left
    signs = [int(np.sign(s.curvature)) for s in fwd.segments]
    assert signs == [0, 1, 0, 1, -1, 1]
    centres = [s.centre for s in fwd.segments if not s.is_line]
    assert np.allclose(centres, [(7.5, 2.5), (7.5, 7.5), (2.5, 7.5), (2.5, 2.5)])
    radii = [s.radius for s in fwd.segments if not s.is_line]
    assert radii == pytest.approx([2.0, 2.0, 3.0, 2.0])
    # the backward lap starts on straight C (x = 9.5) heading south: straight, right, ...
    bwd = track.path(-1)
    assert bwd.start_pose == pytest.approx((9.5, 7.5, -math.pi / 2))
    assert [int(np.sign(s.curvature)) for s in bwd.segments] == [0, -1, 0, -1, 1, -1]


def test_signed_distance_positive_right_of_driving_direction() -> None:
    track = make_track("scenario1")
    # on straight A (y = 0.5, heading +x) the right side is y < 0.5
    d = track.signed_distance([[4.0, 0.4], [4.0, 0.6]], direction=1)
    assert d == pytest.approx([0.1, -0.1])
    d = track.signed_distance([[4.0, 0.4], [4.0, 0.6]], direction=-1)
    assert d == pytest.approx([-0.1, 0.1])
    # on the left turn around (7.5, 2.5) the outside is right
    d = track.signed_distance([[7.5 + 2.1 * math.cos(-0.5), 2.5 + 2.1 * math.sin(-0.5)]])
    assert d == pytest.approx([0.1])
    # on the right turn around (2.5, 7.5) r = 3 the inside is right
    d = track.signed_distance([[2.5 + 2.9 * math.cos(-0.5), 7.5 + 2.9 * math.sin(-0.5)]])
    assert d == pytest.approx([0.1])


def test_heading_error_and_progress() -> None:
    track = make_track("scenario3")
    assert track.heading_error(4.0, 0.5, 0.2) == pytest.approx(0.2)
    assert track.heading_error(4.0, 0.5, 0.2, direction=-1) == pytest.approx(0.2 - math.pi)
    assert track.progress([[4.0, 0.5]])[0] == pytest.approx(1.5)


def test_drivable_area_vectorised() -> None:
    track = make_track("scenario1")
    pts = np.array([[[5.0, 0.5], [5.0, 0.74]], [[5.0, 0.76], [9.5, 5.0]]])
    assert track.in_drivable_area(pts).tolist() == [[True, True], [False, True]]
    road = make_track("right_lane")
    # forward: the right-hand lane of a counter-clockwise drive is the outer one (y < 0.5)
    assert road.in_drivable_area(np.array([[5.0, 0.25], [5.0, 0.75]]), 1).tolist() == [
        True,
        False,
    ]
    assert road.in_drivable_area(np.array([[5.0, 0.25], [5.0, 0.75]]), -1).tolist() == [
        False,
        True,
    ]
    wide = make_track("scenario2")
    assert wide.in_drivable_area(np.array([[4.5, 4.5], [4.95, 3.0], [5.1, 3.0]])).tolist() == [
        True,
        True,
        False,
    ]


def test_tracker_latches_branch_at_figure_eight_crossing() -> None:
    track = make_track("scenario2")
    path = track.path(1)
    tracker = LaneTracker(path, 4.5, 2.5)
    # drive north along x = 4.6 through the crossing: the distance refers to that branch,
    # although the east-west branch's centre (y = 4.5) is nearer at y = 4.45
    for y in np.arange(2.5, 6.0, 0.01):
        state = tracker.update(4.6, float(y), math.pi / 2)
        assert state.lateral == pytest.approx(0.1)
        assert state.segment == 0
    # the stateless query picks the nearer branch there instead
    assert track.signed_distance([[4.6, 4.45]])[0] == pytest.approx(-0.05)


def test_tracker_progress_and_lap_completed() -> None:
    track = make_track("scenario1")
    path = track.path(1)
    tracker = track.tracker(1)
    s_values = np.linspace(0.0, path.length, 4000)
    states = [tracker.update(*path.pose_at(float(s))) for s in s_values]
    assert not any(st.lap_completed for st in states[:-1])
    assert states[-1].lap_completed
    assert states[-1].progress == pytest.approx(path.length, abs=1e-6)
    assert max(abs(st.lateral) for st in states) < 1e-9
    assert max(abs(st.heading_error) for st in states) < 1e-9
    # driving backwards decreases progress
    back = track.tracker(1, xy=(4.0, 0.5))
    state = back.update(3.5, 0.5, 0.0)
    assert state.progress == pytest.approx(-0.5)


def test_unknown_scenario_names_value_and_allowed() -> None:
    with pytest.raises(
        ValueError,
        match=r"unknown scenario 'scenario4'; allowed: right_lane, "
        r"scenario1, scenario2, scenario3",
    ):
        make_track("scenario4")
    assert set(SCENARIOS) == {"scenario1", "scenario2", "scenario3", "right_lane"}


def test_direction_not_allowed() -> None:
    with pytest.raises(
        ValueError,
        match=r"scenario2: driving direction -1 is not allowed; "
        r"allowed: \(1,\)",
    ):
        make_track("scenario2").path(-1)
