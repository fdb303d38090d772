"""FCN model, model files, FCN perceptions, data-set generator and training (small and quick)."""

from __future__ import annotations

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from robotics.perception import (  # noqa: E402
    ModelFileError,
    ModelNotFoundError,
    make_perception,
)
from robotics.perception.birdseye import BirdsEyeConfig  # noqa: E402
from robotics.perception.fcn import (  # noqa: E402
    FORMAT,
    FCN8s,
    default_model_path,
    load_model,
    save_model,
)

pytestmark = [pytest.mark.robotics, pytest.mark.torch]

#: Floors for the shipped model on a freshly generated held-out (scenario 3) set of 30 images.
#: Measured: 0.916 overall / 0.950 near returns on the 200 held-out images of the training data
#: set, and 0.918-0.920 / 0.949-0.956 (Grid edge error 0.23-0.27 px) on 30-image sets with
#: seeds 12345, 1, 2. The floors leave about 0.03 for scatter.
HELDOUT_IOU_FLOOR = 0.88
NEAR_IOU_FLOOR = 0.92
EDGE_ERROR_CEILING_PX = 0.6


def _small() -> FCN8s:
    torch.manual_seed(0)
    return FCN8s(widths=(4, 4, 8, 8), head=8)


def test_coordinate_planes_are_internal():
    m = FCN8s()
    assert m.block1[0].in_channels == 4 and m.arch["in_channels"] == 2
    assert FCN8s(coords=False).block1[0].in_channels == 2


@pytest.mark.parametrize(("pixel", "shape"), [(0.05, (80, 40)), (0.025, (160, 80))])
def test_fcn_output_matches_input_size(pixel, shape):
    assert BirdsEyeConfig(pixel_size=pixel).shape == shape
    m = _small().eval()
    with torch.inference_mode():
        y = m(torch.zeros(2, 2, *shape))
    assert tuple(y.shape) == (2, 1, *shape)


def test_fcn_has_score_layers_at_three_scales():
    m = FCN8s(coords=False)
    x = torch.zeros(1, 2, 80, 48)
    f4 = m.block2(m.block1(x))
    f8 = m.block3(f4)
    f16 = m.block4(f8)
    assert f4.shape[-2:] == (20, 12) and f8.shape[-2:] == (10, 6) and f16.shape[-2:] == (5, 3)
    assert m.score16.out_channels == m.score8.out_channels == m.score4.out_channels == 1


def test_model_file_roundtrip(tmp_path):
    m = _small().eval()
    path = save_model(tmp_path / "m.pt", m, BirdsEyeConfig(), train={"epochs": 1})
    m2, bev, info = load_model(path)
    x = torch.rand(1, 2, 80, 40)
    with torch.inference_mode():
        torch.testing.assert_close(m(x), m2(x))
    assert bev.shape == (80, 40) and info["train"] == {"epochs": 1}


def test_missing_model_file_says_how_to_build_it(tmp_path):
    with pytest.raises(ModelNotFoundError, match="build-model"):
        load_model(tmp_path / "nope.pt")
    with pytest.raises(FileNotFoundError):
        make_perception("fcn_grid", model_path=tmp_path / "nope.pt")


def test_bad_model_files_give_clear_errors(tmp_path):
    good = save_model(tmp_path / "good.pt", _small(), BirdsEyeConfig())
    blob = torch.load(good, weights_only=True)

    wrong_version = dict(blob, version=99)
    torch.save(wrong_version, tmp_path / "v.pt")
    with pytest.raises(ModelFileError, match="version 99"):
        load_model(tmp_path / "v.pt")

    torch.save(dict(blob, format="something-else"), tmp_path / "f.pt")
    with pytest.raises(ModelFileError, match=FORMAT):
        load_model(tmp_path / "f.pt")

    sd = dict(blob["state_dict"])
    sd["score16.weight"] = torch.zeros(1, 3, 1, 1)  # wrong shape
    torch.save(dict(blob, state_dict=sd), tmp_path / "s.pt")
    with pytest.raises(ModelFileError, match="do not fit"):
        load_model(tmp_path / "s.pt")

    (tmp_path / "junk.pt").write_bytes(b"not a torch file")
    with pytest.raises(ModelFileError, match="not a readable"):
        load_model(tmp_path / "junk.pt")


def test_shipped_model_loads_and_is_small():
    path = default_model_path()
    assert path.is_file(), f"shipped model missing: {path}"
    assert path.stat().st_size < 2_000_000
    model, bev, info = load_model(path)
    assert bev.shape == (80, 40)
    assert info["metrics"]["holdout"]["overall"]["iou"] >= 0.90  # measured at build time
    assert sum(p.numel() for p in model.parameters()) < 1_000_000


@pytest.mark.parametrize("name", ["fcn_grid", "fcn_laplacian"])
def test_fcn_perceptions_bad_input(name):
    p = make_perception(name)
    assert p.state_shape == (8, 8)
    for pts in (np.zeros((0, 3), np.float32), np.full((7, 3), np.nan, np.float32)):
        r = p.process(pts)
        assert r.state.shape == (8, 8) and r.state.dtype == np.float32 and r.state.sum() == 0
        assert r.images["mask"].sum() == 0
    assert make_perception(name, state_shape=(4, 4)).state_shape == (4, 4)


# --- with the simulator ----------------------------------------------------------------------

pybullet = pytest.importorskip("pybullet")


@pytest.fixture(scope="module")
def heldout():
    """30 fresh scenario-3 samples (seed 12345, not the training seed)."""
    from robotics.perception.dataset import DatasetConfig, generate_dataset

    cfg = DatasetConfig(samples_per_scenario={"scenario3": 30}, block=10)
    return generate_dataset(None, cfg, seed=12345, progress=False)


def test_shipped_model_iou_on_a_fresh_heldout_set(heldout):
    from robotics.perception.training import evaluate_fcn

    r = evaluate_fcn(heldout, None, scenario="scenario3")
    assert r["samples"] == 30
    assert r["overall"]["iou"] >= HELDOUT_IOU_FLOOR, r
    assert r["near_returns"]["iou"] >= NEAR_IOU_FLOOR, r
    assert r["grid_edge_error_lower_half"]["mean_px"] <= EDGE_ERROR_CEILING_PX, r


def test_generator_masks_match_the_scanned_curbs(heldout):
    ds = heldout
    assert ds.images.shape == (30, 2, 80, 40) and ds.masks.shape == (30, 80, 40)
    # the robot stands in its lane (|d| <= 0.2 m < 0.25 m): the pixels just ahead are drivable
    assert ds.masks[:, -1, 19:21].any(axis=1).all()
    # curb tops (height channel > 0.5, i.e. z > -0.25 m) lie on the mask border (within 2 px)
    from scipy import ndimage

    mask = ds.masks.astype(bool)
    border = mask ^ ndimage.binary_erosion(mask, np.ones((1, 3, 3), bool))
    border |= ~mask & ndimage.binary_dilation(mask, np.ones((1, 3, 3), bool))
    near_border = ndimage.binary_dilation(border, np.ones((1, 5, 5), bool))
    curb = ds.images[:, 0] > 128
    assert curb.sum() > 100
    assert (curb & near_border).sum() / curb.sum() > 0.95


def test_stored_images_match_the_run_time_image():
    """Data set encoding (uint8, both channels 0..255) / 255 == what the perception feeds the
    network at run time, so the shipped model sees the same inputs it was trained on."""
    from robotics.perception.birdseye import birdseye_image, to_uint8
    from robotics.perception.fcn import predict_probability
    from robotics.perception.figure import scan_pose

    p = make_perception("fcn_grid")
    sp = scan_pose("scenario1", s=11.0, lateral=0.1, fov_deg=15.0)
    img = birdseye_image(p._prepare(sp["points"]), p.birdseye)
    stored = np.stack([to_uint8(img[0]), to_uint8(img[1])])
    assert set(np.unique(stored[1]).tolist()) == {0, 255}
    np.testing.assert_allclose(stored / 255.0, img, atol=0.5 / 255)
    a = predict_probability(p.model, img) > 0.5
    b = predict_probability(p.model, (stored / 255.0).astype(np.float32)) > 0.5
    assert (a == b).mean() > 0.995
    np.testing.assert_array_equal(p.process(sp["points"]).images["mask"], a)


def test_generator_is_deterministic_and_writes_a_manifest(tmp_path):
    from robotics.perception.dataset import DatasetConfig, generate_dataset, load_dataset

    cfg = DatasetConfig(
        samples_per_scenario={"scenario1": 3, "scenario2": 2, "right_lane": 2}, block=2
    )
    a = generate_dataset(tmp_path / "a", cfg, seed=7, progress=False)
    b = generate_dataset(None, cfg, seed=7, progress=False)
    np.testing.assert_array_equal(a.images, b.images)
    np.testing.assert_array_equal(a.masks, b.masks)
    man = json.loads((tmp_path / "a" / "manifest.json").read_text())
    assert man["seed"] == 7 and man["version"] == 2 and man["counts"]["scenario1"] == 3
    assert man["mounts"]["right_lane"] == "low"
    c = load_dataset(tmp_path / "a")
    np.testing.assert_array_equal(c.images, a.images)
    assert set(c.meta["fov_deg"].tolist()) <= {15.0, 30.0}
    assert set(np.unique(c.images[:, 1]).tolist()) == {0, 255}
    with pytest.raises(FileNotFoundError, match=r"python -m robotics\.perception dataset"):
        load_dataset(tmp_path / "missing")


@pytest.fixture(scope="module")
def offset_scans():
    """Noise-free ±30° scans on the first straight of scenario 1 (4.5 m of it ahead), robot
    0.1 m right (+) and 0.1 m left (-) of the centre: the curbs sit at y = +0.35/-0.15 m and
    +0.15/-0.35 m in the sensor frame."""
    from robotics.perception.figure import scan_pose

    return {
        d: scan_pose("scenario1", s=0.5, lateral=d, fov_deg=30.0)["points"] for d in (+0.1, -0.1)
    }


def _nonzero_cols(a: np.ndarray) -> list[int]:
    return np.flatnonzero(a.sum(axis=0) > 0).tolist()


def test_real_scans_height_band_moves_one_column(offset_scans):
    # 5 columns of 0.4 m: borders at y = ±0.2, ±0.6 m; each curb moves one column right
    p = make_perception("height_band", state_shape=(4, 5))
    assert _nonzero_cols(p(offset_scans[+0.1])) == [1, 2]
    assert _nonzero_cols(p(offset_scans[-0.1])) == [2, 3]


def test_real_scans_grid_gradient_moves_one_fine_column(offset_scans):
    # fine cells 0.2 m wide: +0.35 -> 3, -0.15 -> 5; +0.15 -> 4, -0.35 -> 6
    p = make_perception("grid_gradient")
    e_right = p.process(offset_scans[+0.1]).images["edges"]
    e_left = p.process(offset_scans[-0.1]).images["edges"]
    assert _nonzero_cols(e_right) == [3, 5]
    assert _nonzero_cols(e_left) == [4, 6]


def test_real_scans_fcn_grid_edges_move_four_pixels(offset_scans):
    p = make_perception("fcn_grid")
    mass = []
    for d in (+0.1, -0.1):
        r = p.process(offset_scans[d])
        lower = r.images["edges"][40:]
        mass.append(float((lower.sum(axis=0) * np.arange(40)).sum() / lower.sum()))
        # lane y in [d - 0.25, d + 0.25] -> edge pixels 13/22 (d=+0.1) or 17/26 (d=-0.1),
        # i.e. state columns 2/4 or 3/5 of 8 (5 px each)
        first, last = (13, 22) if d > 0 else (17, 26)
        rows = lower.any(axis=1)
        assert rows.mean() > 0.9
        got_first = lower[rows].argmax(axis=1)
        got_last = 39 - lower[rows, ::-1].argmax(axis=1)
        err = np.abs(np.concatenate([got_first - first, got_last - last]))
        assert err.mean() <= 1.0, (d, err)  # blind band included: the mask is extrapolated
        expect = [2, 4] if d > 0 else [3, 5]
        assert r.state[:, expect].sum() >= 0.9 * r.state.sum(), (d, r.state)
    assert mass[1] - mass[0] == pytest.approx(4.0, abs=1.0)  # 0.2 m = 4 px


def test_training_and_evaluation_run_end_to_end(tmp_path):
    from robotics.perception.synthetic import synthetic_dataset
    from robotics.perception.training import evaluate_fcn, train_fcn

    ds = synthetic_dataset(40, seed=3)
    ds.meta["scenario"][30:] = "held"
    res = train_fcn(
        ds,
        tmp_path / "m.pt",
        holdout="held",
        epochs=2,
        batch_size=8,
        widths=(4, 4, 8, 8),
        head=8,
        progress=False,
    )
    assert res.model_path.is_file() and 1 <= res.best_epoch <= 2
    assert len(res.history) == 2 and res.settings["holdout"] == "held"
    _, _, info = load_model(res.model_path)
    assert info["train"]["train_samples"] + info["train"]["val_samples"] == 30
    r = evaluate_fcn(ds, res.model_path, scenario="held")
    assert r["samples"] == 10 and 0.0 <= r["overall"]["iou"] <= 1.0


def test_figure_of_all_perceptions(tmp_path):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from robotics.perception.plots import plot_perception_figure
    from robotics.perception.synthetic import straight_lane_mask, straight_lane_points

    percs = [
        make_perception(n) for n in ("height_band", "grid_gradient", "fcn_grid", "fcn_laplacian")
    ]
    fig = plot_perception_figure(
        straight_lane_points(centre_y=0.05, min_range=1.1),
        percs,
        truth_mask=straight_lane_mask(centre_y=0.05),
        title="synthetic",
        path=tmp_path / "f.png",
    )
    assert (tmp_path / "f.png").stat().st_size > 10_000
    assert len(fig.axes) == 10  # 6 image panels + 4 state grids
    plt.close(fig)


@pytest.mark.parametrize(("name", "shape"), [("fcn_grid", (8, 8)), ("grid_gradient", (4, 8))])
def test_selectable_by_name_in_the_snn_env(name, shape):
    gym = pytest.importorskip("gymnasium")
    pytest.importorskip("robotics.envs")

    env = gym.make("spikesim/LaneKeepingSNN-v0", perception=name)
    try:
        obs, _ = env.reset(seed=0)
        assert obs.shape == shape and obs.dtype == np.float32
        assert env.observation_space.contains(obs) and obs.sum() > 0
        obs, *_ = env.step(np.array([1.5, 1.5], np.float32))
        assert env.observation_space.contains(obs)
    finally:
        env.close()


def test_command_line_dataset_and_evaluate(tmp_path, capsys):
    from robotics.perception.__main__ import main

    data = tmp_path / "ds"
    assert main(["dataset", "--out", str(data), "--samples", "scenario3=6", "--seed", "3"]) == 0
    assert (data / "manifest.json").is_file()
    out_json = tmp_path / "m.json"
    assert main(["evaluate", "--data", str(data), "--json", str(out_json)]) == 0
    r = json.loads(out_json.read_text())
    assert r["samples"] == 6 and 0.0 <= r["overall"]["iou"] <= 1.0
    assert "IoU" in capsys.readouterr().out


def test_optimized_inference_matches_the_eager_model():
    """The frozen trace (the perception's default) gives the eager model's probabilities to
    float32 rounding and the same states on scans along a track; a wrong shape is refused."""
    from robotics.perception.errors import PerceptionConfigError
    from robotics.perception.fcn import InferenceModel, predict_probability
    from robotics.perception.figure import scan_pose

    fast = make_perception("fcn_grid")
    eager = make_perception("fcn_grid", optimize=False)
    assert isinstance(fast._predict, InferenceModel)
    for s, lateral in ((2.0, 0.0), (11.0, 0.1), (19.0, -0.15)):
        points = scan_pose("scenario1", s=s, lateral=lateral, fov_deg=15.0)["points"]
        img = fast.process(points).images["birdseye"]
        np.testing.assert_allclose(fast._predict(img), predict_probability(eager.model, img),
                                   atol=1e-4)
        np.testing.assert_array_equal(fast(points), eager(points))
    with pytest.raises(PerceptionConfigError, match="traced shape"):
        fast._predict(np.zeros((2, 10, 10), dtype=np.float32))
    assert isinstance(InferenceModel(_small(), (2, 32, 16))(np.zeros((2, 32, 16), np.float32)),
                      np.ndarray)
