"""One estimate per instrument: ROI crops around each projected tip, Unknown for hidden tips."""

import math

import numpy as np
import pytest

from perception.errors import InvalidConfig, InvalidTimestamp
from perception.model.checkpoint import load_checkpoint, save_checkpoint
from perception.runtime.estimator import ForceEstimator
from perception.runtime.guardrails import Band
from perception.runtime.roi import (
    BENCH_ROI_HALF_WIDTH_M,
    RoiConfig,
    TipStatus,
    TipView,
    crop_roi,
    roi_side_px,
    tip_status,
)
from tests.perception.synthetic import disc_image


def test_crop_is_centred_on_the_tip_and_black_beyond_the_frame():
    frame = np.zeros((40, 60, 3), np.uint8)
    frame[10, 50] = (255, 0, 0)  # the "tip" pixel (pixel centres at integers: u=50, v=10)
    crop = crop_roi(frame, 50.0, 10.0, 16, 16)
    assert crop.shape == (16, 16, 3)
    ((row, col),) = np.argwhere(crop[..., 0] == 255)  # pixel 7 spans 7..8: the centre is 8.0
    assert (row, col) == (7, 7)  # integer crop: within half a pixel of the centre
    edge = np.full((40, 60, 3), 100, np.uint8)
    crop = crop_roi(edge, 2.0, 38.0, 20, 20)  # near the bottom-left corner: x0 -7, y0 29
    assert crop[:, :7].max() == 0 and crop[11:].max() == 0  # outside: black
    assert crop[:11, 7:].min() == 100  # inside: the frame
    assert crop_roi(edge, -100.0, 10.0, 16, 16).max() == 0
    assert crop_roi(edge, 30.0, 20.0, 32, 16).shape == (16, 16, 3)  # resized to the input


def test_tip_status():
    shape = (48, 64, 3)
    assert tip_status(TipView(10.0, 20.0, True, 900.0), shape) is TipStatus.OK
    assert tip_status(TipView(10.0, 20.0, False, 900.0), shape) is TipStatus.NOT_VISIBLE
    assert tip_status(TipView(63.5, 20.0, True, 900.0), shape) is TipStatus.OUT_OF_VIEW
    assert tip_status(TipView(10.0, -0.6, True, 900.0), shape) is TipStatus.OUT_OF_VIEW
    assert tip_status(TipView(-0.4, 47.4, True, 900.0), shape) is TipStatus.OK  # edge pixels
    assert tip_status(TipView(math.nan, 3.0, True, 900.0), shape) is TipStatus.NO_POSITION
    assert tip_status(TipView(10.0, 20.0), shape) is TipStatus.NO_POSITION  # no image scale
    assert tip_status(TipView(10.0, 20.0, True, -5.0), shape) is TipStatus.NO_POSITION
    with pytest.raises(InvalidConfig, match="half_width_m"):
        RoiConfig(0.0)
    # the ROI covers the same tissue wherever the camera is: twice as far, half the pixels
    assert roi_side_px(TipView(0, 0, True, 1000.0), RoiConfig(0.01)) == 20
    assert roi_side_px(TipView(0, 0, True, 500.0), RoiConfig(0.01)) == 10


@pytest.fixture(scope="module")
def roi_estimator(trained, tmp_path_factory):
    ck = load_checkpoint(trained.checkpoint_path)
    path = tmp_path_factory.mktemp("roi") / "roi.pt"
    save_checkpoint(path, ck.model, 32, ck.sigma_p95_n, 8, roi_half_width_m=0.012)
    return ForceEstimator.from_checkpoint(path, backend="torch", mc_samples=0, threads=1)


def _two_tool_frame(size=96):
    rng = np.random.default_rng(0)
    frame = np.zeros((size, size, 3), np.uint8)
    frame[:, : size // 2] = disc_image(0.5, size // 2 * 2, rng, "frontal")[:, : size // 2]
    frame[:, size // 2 :] = disc_image(4.0, size // 2 * 2, rng, "frontal")[:, size // 2 :]
    return frame


def test_each_visible_tip_gets_its_own_crop_in_one_batch(roi_estimator):
    est = roi_estimator
    frame = _two_tool_frame()
    tips = {"left": TipView(24.0, 48.0, True, 2000.0), "right": TipView(72.0, 48.0, True, 2000.0)}
    out = est.estimate_tips(frame, tips, 1.25)
    assert set(out) == {"left", "right"}
    for side, tip in tips.items():
        crop = crop_roi(frame, tip.u_px, tip.v_px, 48, 32)  # 2 x 12 mm x 2000 px/m = 48 px
        alone = est.estimate(crop, 1.25)
        assert out[side].raw_force_n == pytest.approx(alone.raw_force_n, abs=1e-5)
        assert out[side].t_exposure_s == 1.25 and math.isfinite(out[side].force_n)
    crops, status = est.tip_crops(frame, tips)
    assert status == {"left": TipStatus.OK, "right": TipStatus.OK}
    assert crops["left"].shape == (32, 32, 3) and not np.array_equal(crops["left"], crops["right"])


def test_hidden_or_out_of_view_tip_is_unknown_never_a_number(roi_estimator):
    frame = _two_tool_frame()
    tips = {
        "left": TipView(24.0, 48.0, False, 2000.0),
        "right": TipView(200.0, 48.0, True, 2000.0),
        "third": TipView(math.nan, math.nan, True, 2000.0),
        "fourth": TipView(24.0, 48.0, True),  # no image scale from the loop
    }
    out = roi_estimator.estimate_tips(frame, tips, 0.5)
    for e in out.values():
        assert e.withheld and e.band == Band.HIGH_UNKNOWN and e.t_exposure_s == 0.5
        assert math.isnan(e.force_n) and math.isnan(e.sigma_n) and math.isnan(e.raw_force_n)
    with pytest.raises(InvalidTimestamp):  # stamped even when no tip can be estimated
        roi_estimator.estimate_tips(frame, tips, math.nan)
    both = {"left": tips["left"], "r": TipView(72, 48, True, 2000.0)}
    one = roi_estimator.estimate_tips(frame, both, 0.5)
    assert one["left"].withheld and math.isnan(one["left"].force_n)
    assert math.isfinite(one["r"].force_n)


def test_full_frame_model_gets_the_bench_framing_around_each_tip(trained):
    est = ForceEstimator.from_checkpoint(
        trained.checkpoint_path, backend="torch", mc_samples=0, threads=1
    )
    assert est.roi == RoiConfig(BENCH_ROI_HALF_WIDTH_M)  # what whole bench frames showed
    frame = _two_tool_frame()
    scale = 96 / (2 * BENCH_ROI_HALF_WIDTH_M)  # the bench field fills the 96 px frame
    tip = TipView(47.5, 47.5, True, scale)  # the frame's centre (pixel centres at integers)
    crops, _ = est.tip_crops(frame, {"c": tip})
    np.testing.assert_array_equal(crops["c"], crop_roi(frame, 47.5, 47.5, 96, 32))
    out = est.estimate_tips(frame, {"c": tip}, 0.0)
    whole = est.estimate(frame, 0.0)  # the centred bench-sized crop is the whole frame
    assert out["c"].raw_force_n == pytest.approx(whole.raw_force_n, abs=1e-5)


def test_roi_training_two_epochs_loss_falls_and_checkpoint_records_the_roi(tiny_dataset, tmp_path):
    from perception.training.train import TrainConfig, train

    cfg = TrainConfig(
        input_size_px=32, epochs=2, batch_size=8, augment=False, threads=1, roi_half_width_m=0.018
    )
    res = train(tiny_dataset, tmp_path / "roi.pt", cfg, progress=False)
    assert res.history[1].train_loss < res.history[0].train_loss
    ck = load_checkpoint(res.checkpoint_path)
    assert ck.roi_half_width_m == 0.018
    assert ForceEstimator(ck, backend="torch", threads=1).roi == RoiConfig(0.018)


def test_roi_training_needs_tip_positions(tiny_dataset, tmp_path):
    import csv
    import shutil

    from perception.data.dataset import COLUMNS
    from perception.training.train import TrainConfig, train

    root = tmp_path / "legacy"
    shutil.copytree(tiny_dataset, root)
    with open(root / "labels.csv", newline="") as f:
        rows = [r[: len(COLUMNS)] for r in csv.reader(f)]
    with open(root / "labels.csv", "w", newline="") as f:
        csv.writer(f).writerows(rows)
    cfg = TrainConfig(input_size_px=32, epochs=1, batch_size=8, threads=1, roi_half_width_m=0.01)
    with pytest.raises(InvalidConfig, match="no tip_u_px"):
        train(root, tmp_path / "x.pt", cfg, progress=False)
