"""Perceptions without a network: bird's-eye images, height band, grid gradient, edges.

Known answers come from analytic straight-lane clouds (``robotics.perception.synthetic``):
curbs 0.05 m wide and 0.06 m high at ±0.25 m from the lane centre, ground at -0.30 m.
"""

from __future__ import annotations

import numpy as np
import pytest

from robotics.perception import (
    BirdsEyeConfig,
    GridGradientPerception,
    HeightBandPerception,
    PerceptionConfigError,
    UnknownPerceptionError,
    birdseye_image,
    grid_edges,
    laplacian_edges,
    make_perception,
    perception_names,
    pool_lower,
    pool_sum,
    register_perception,
)
from robotics.perception.synthetic import straight_lane_mask, straight_lane_points

pytestmark = pytest.mark.robotics


def _column_mass(state: np.ndarray) -> float:
    """Mass-weighted mean column index of a grid."""
    cols = np.arange(state.shape[1])
    return float((state.sum(axis=0) * cols).sum() / state.sum())


# --- bird's-eye images -------------------------------------------------------------------


def test_birdseye_shapes_follow_pixel_size():
    assert BirdsEyeConfig().shape == (80, 40)
    assert BirdsEyeConfig(pixel_size=0.025).shape == (160, 80)


def test_birdseye_pixel_placement_and_scaling():
    pts = np.array(
        [
            [3.99, 0.99, -0.25],  # far left corner -> row 0, col 0, height 0.5
            [0.01, -0.99, -0.40],  # near right corner, below the band -> height 0
            [2.02, 0.02, -0.10],  # above the band -> clipped to 1
            [2.03, 0.03, -0.29],  # same pixel, lower: the max (1) wins
            [5.00, 0.00, -0.25],  # outside the crop: ignored
        ],
        dtype=np.float32,
    )
    img = birdseye_image(pts)
    assert img.shape == (2, 80, 40) and img.dtype == np.float32
    assert img[0, 0, 0] == pytest.approx(0.5)
    assert img[1, 79, 39] == 1.0 and img[0, 79, 39] == 0.0
    # x = 2.02 m -> row floor((4 - 2.02) / 0.05) = 39; y = 0.02 -> col floor(0.98 / 0.05) = 19
    assert img[0, 39, 19] == 1.0
    assert img[1].sum() == 3.0


def test_birdseye_of_a_lane_shows_the_curbs_in_the_height_channel():
    img = birdseye_image(straight_lane_points())
    assert img[1].all()  # the synthetic grid hits every pixel
    raised = img[0] > 0.5  # curb tops at -0.24 m -> 0.6
    cols = np.flatnonzero(raised.any(axis=0))
    # curbs span |y| in [0.225, 0.275] m -> columns 14..15 and 24..25
    assert set(cols) <= {14, 15, 24, 25}
    assert {15, 24} <= set(cols)


def test_birdseye_rejects_bad_pixel_sizes():
    with pytest.raises(PerceptionConfigError, match="pixel_size"):
        BirdsEyeConfig(pixel_size=0.0)
    with pytest.raises(PerceptionConfigError, match="whole number"):
        BirdsEyeConfig(pixel_size=0.03)


# --- height band ---------------------------------------------------------------------------


def test_height_band_counts_only_curb_points():
    pts = straight_lane_points()
    p = HeightBandPerception(state_shape=(4, 8))
    state = p(pts)
    assert state.shape == (4, 8) and state.dtype == np.float32
    n_curb = int(np.sum(np.isclose(pts[:, 2], -0.24)))
    assert state.sum() == n_curb > 0
    assert n_curb == 2 * 3 * round(4.0 / 0.015)  # 3 samples across each curb, every 1.5 cm
    # symmetric lane -> mirror-symmetric state
    np.testing.assert_array_equal(state, state[:, ::-1])


def test_height_band_offset_by_one_cell_moves_the_state_by_one_column():
    p = HeightBandPerception(state_shape=(4, 8))  # 0.25 m lateral cells
    centred = p(straight_lane_points(centre_y=0.0))
    shifted = p(straight_lane_points(centre_y=0.25))  # robot 0.25 m right of the centre
    np.testing.assert_array_equal(shifted[:, :-1], centred[:, 1:])
    assert _column_mass(centred) - _column_mass(shifted) == pytest.approx(1.0)


def test_height_band_low_mount_shifts_the_band():
    pts = straight_lane_points(mount_height=0.10)
    assert HeightBandPerception()(pts).sum() == 0  # 0.30 m band misses a 0.10 m mount
    n_curb = int(np.sum(np.isclose(pts[:, 2], -0.04)))
    assert HeightBandPerception(mount_height=0.10)(pts).sum() == n_curb


# --- grid gradient ---------------------------------------------------------------------------


def test_grid_gradient_marks_the_curb_cells():
    p = GridGradientPerception()
    res = p.process(straight_lane_points())
    edges = res.images["edges"]
    assert edges.shape == (40, 10)
    # curbs at y in [0.225, 0.275] and [-0.275, -0.225] -> fine columns 3 and 6 (0.2 m cells)
    np.testing.assert_array_equal(np.flatnonzero(edges.any(axis=0)), [3, 6])
    assert edges.sum() == 80
    assert res.state.shape == (4, 8) and res.state.sum() == pytest.approx(80.0)


def test_grid_gradient_offset_by_0p1m():
    p = GridGradientPerception()
    e0 = p.process(straight_lane_points(centre_y=0.0)).images["edges"]
    e1 = p.process(straight_lane_points(centre_y=0.1)).images["edges"]
    e2 = p.process(straight_lane_points(centre_y=0.2)).images["edges"]
    # 0.2 m fine cells: curbs at +0.25/-0.25 m sit in fine columns 3/6; 0.1 m to the left
    # keeps the left curb (+0.35 m) in column 3 and moves the right one (-0.15 m) to column 5
    np.testing.assert_array_equal(np.flatnonzero(e0.any(axis=0)), [3, 6])
    np.testing.assert_array_equal(np.flatnonzero(e1.any(axis=0)), [3, 5])
    np.testing.assert_array_equal(e2[:, :-1], e0[:, 1:])  # 0.2 m: one fine column
    # pooled 10 fine columns -> 8 state columns (0.8 state columns per fine column),
    # 10 fine rows per state row: fine column 3 = state [2.4, 3.2] -> 7.5 in 2, 2.5 in 3, ...
    s0, s2 = (p(straight_lane_points(centre_y=c)) for c in (0.0, 0.2))
    np.testing.assert_allclose(s0, np.tile([0, 0, 7.5, 2.5, 2.5, 7.5, 0, 0], (4, 1)), atol=1e-5)
    np.testing.assert_allclose(s2, np.tile([0, 5, 5, 0, 10, 0, 0, 0], (4, 1)), atol=1e-5)


def test_grid_gradient_flat_ground_has_no_edges():
    pts = straight_lane_points(curb_height=0.0)
    assert GridGradientPerception()(pts).sum() == 0


# --- edges and pooling ---------------------------------------------------------------------


def test_grid_edges_are_first_and_last_drivable_column():
    mask = straight_lane_mask(centre_y=0.0)  # |y| <= 0.25 m -> columns 15..24
    e = grid_edges(mask)
    assert (e.sum(axis=1) == 2).all()
    np.testing.assert_array_equal(np.flatnonzero(e.any(axis=0)), [15, 24])
    assert grid_edges(np.zeros((4, 4))).sum() == 0


def test_fcn_style_state_moves_with_a_0p1m_offset():
    """0.1 m = 2 px at 5 cm; pooled 8 x 8 from the lower 40 x 40 px: 5 px per column."""
    e0 = grid_edges(straight_lane_mask(centre_y=0.0))
    e1 = grid_edges(straight_lane_mask(centre_y=0.1))
    s0, s1 = pool_lower(e0, (8, 8)), pool_lower(e1, (8, 8))
    # each state row covers 5 image rows with 2 edge pixels each
    np.testing.assert_array_equal(s0.sum(axis=1), np.full(8, 10.0))
    # edges at columns 15, 24 -> state columns 3, 4; shifted 2 px left: 13, 22 -> columns 2, 4
    np.testing.assert_array_equal(np.flatnonzero(s0.sum(axis=0)), [3, 4])
    np.testing.assert_array_equal(np.flatnonzero(s1.sum(axis=0)), [2, 4])
    # at pixel level the edge mass moves by exactly 2 columns
    assert _column_mass(e0) - _column_mass(e1) == pytest.approx(2.0)


def test_laplacian_edges_hug_the_mask_border():
    mask = straight_lane_mask()
    e = laplacian_edges(mask)
    cols = np.flatnonzero(e.any(axis=0))
    assert cols.size > 0 and set(cols) <= set(range(12, 28))
    assert e[:, 18:22].sum() == 0  # lane interior
    assert laplacian_edges(np.ones((8, 8))).sum() == 0
    with pytest.raises(PerceptionConfigError, match="threshold"):
        laplacian_edges(mask, threshold=0.0)


def test_pool_sum_conserves_mass_for_uneven_grids():
    rng = np.random.default_rng(0)
    img = rng.integers(0, 3, size=(40, 10)).astype(np.float32)
    for shape in [(4, 4), (4, 8), (8, 8), (5, 7)]:
        assert pool_sum(img, shape).sum() == pytest.approx(img.sum(), rel=1e-5)
    block = pool_sum(img, (4, 5))  # divisible: exact block sums
    np.testing.assert_allclose(block[0, 0], img[:10, :2].sum())


def test_pool_lower_uses_only_the_near_half():
    e = np.zeros((80, 40), dtype=np.float32)
    e[:40] = 1.0  # far half only
    assert pool_lower(e, (8, 8)).sum() == 0
    e[79, 0] = 1.0
    s = pool_lower(e, (8, 8))
    assert s[7, 0] == 1.0 and s.sum() == 1.0


# --- interface, registry, bad input --------------------------------------------------------


@pytest.mark.parametrize("name", ["height_band", "grid_gradient"])
def test_empty_and_nan_clouds_give_zero_states(name):
    p = make_perception(name)
    for pts in (np.zeros((0, 3), np.float32), np.full((5, 3), np.nan, np.float32)):
        s = p(pts)
        assert s.shape == p.state_shape and s.dtype == np.float32 and s.sum() == 0
    clean = straight_lane_points()
    dirty = np.concatenate([clean, np.full((10, 3), np.nan, np.float32)])
    dirty[::7, 1] = np.inf
    keep = np.isfinite(dirty).all(axis=1)
    np.testing.assert_array_equal(p(dirty), p(dirty[keep]))


def test_points_outside_the_crop_are_ignored():
    p = HeightBandPerception()
    far = np.array([[4.5, 0.0, -0.24], [1.0, 1.5, -0.24], [-0.5, 0.0, -0.24]], np.float32)
    assert p(far).sum() == 0


def test_state_shape_limits():
    for shape in [(3, 4), (4, 9), (4.5, 4)]:
        with pytest.raises(PerceptionConfigError, match=r"state_shape"):
            GridGradientPerception(state_shape=shape)
    assert HeightBandPerception(state_shape=(8, 4)).state_shape == (8, 4)


def test_points_must_be_n_by_3():
    with pytest.raises(PerceptionConfigError, match=r"\(N, 3\)"):
        HeightBandPerception()(np.zeros((4, 2)))


def test_registry_names_hints_and_duplicates():
    assert {"height_band", "grid_gradient", "fcn_grid", "fcn_laplacian"} <= set(perception_names())
    with pytest.raises(UnknownPerceptionError, match="Did you mean 'grid_gradient'"):
        make_perception("grid_gradeint")
    with pytest.raises(PerceptionConfigError, match="already registered"):
        register_perception("height_band", HeightBandPerception)
    assert make_perception("height_band", state_shape=(4, 6)).state_shape == (4, 6)


def test_state_bounds_for_observation_spaces():
    g = GridGradientPerception(state_shape=(4, 8))
    assert g.state_low == 0.0 and g.state_high == pytest.approx(12.5)  # 40×10 fine / 4×8
    edges_everywhere = np.ones((40, 10), np.float32)
    assert pool_sum(edges_everywhere, g.state_shape).max() == pytest.approx(g.state_high)
    assert HeightBandPerception().state_high == np.inf


def test_context_sets_the_mount_height():
    from robotics.perception import PerceptionContext

    ctx = PerceptionContext(sensor_height=0.12)
    p = make_perception("grid_gradient", ctx, state_shape=(4, 4))
    assert isinstance(p, GridGradientPerception) and p.mount_height == 0.12
    assert make_perception("grid_gradient", state_shape=(4, 4)).mount_height == 0.30


def test_grid_edge_error_scores_rows_with_an_edge_and_says_when_none_has() -> None:
    from robotics.perception.metrics import grid_edge_error

    truth = np.zeros((1, 8, 10), dtype=np.uint8)
    truth[0, 4:, 3:7] = 1  # edges at columns 3 and 6 in the four lower rows
    pred = truth.copy()
    pred[0, 4:, 2] = 1  # left edge one column off
    r = grid_edge_error(pred, truth)
    assert r == {"mean_px": 0.5, "p95_px": 1.0, "scored_rows": 4, "missed_rows": 0.0}
    empty = grid_edge_error(np.zeros_like(truth), truth)
    assert empty["mean_px"] is None and empty["p95_px"] is None
    assert empty["scored_rows"] == 0 and empty["missed_rows"] == 1.0
