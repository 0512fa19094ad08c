"""OF-2 (the CNN with optical-flow magnitude as a 4th input channel): the channel, the network,
its fine-tune from an RGB checkpoint, and its scoring beside a control."""

import numpy as np
import pytest
import torch

from perception.data.augment import AUGMENT_PRESETS, augment
from perception.data.dataset import FrameRecord, load_dataset
from perception.data.flow_channel import FLOW_PX_PER_LEVEL, flow_uint8, previous_in_track
from perception.data.torch_data import FrameTensorDataset
from perception.errors import CheckpointError, InvalidConfig
from perception.evaluation.comparators import ComparatorConfig
from perception.evaluation.evaluate import EvaluateConfig, evaluate
from perception.evaluation.model_card import _comparators_section
from perception.model.checkpoint import load_checkpoint
from perception.model.network import ForceRegressor, NetworkConfig, with_flow_channel
from tests.perception.synthetic import disc_image, responsive_model


def test_flow_channel_is_zero_when_still_and_sees_a_growing_disc():
    still = disc_image(2.0, 64, np.random.default_rng(1), "frontal")
    assert not flow_uint8(None, still).any()  # a track's first frame: no flow
    assert flow_uint8(still, still).max() <= 1  # under 1/32 px
    rng = np.random.default_rng(0)
    small, big = (disc_image(f, 64, rng, "frontal") for f in (1.0, 3.0))
    moved = flow_uint8(small, big).astype(float) * FLOW_PX_PER_LEVEL
    assert moved.shape == (64, 64) and moved.max() > 1.0  # the edge moves ~7.7 px


def test_previous_frame_is_the_same_instruments_one_step_before():
    recs = [
        FrameRecord(f"f{k}", 0.0, f"p{k}", "rob0000", "endoscope", (k // 2) / 6.0, tool)
        for k, tool in enumerate(["left", "right"] * 3)
    ][::-1]  # rows in any order
    prev = previous_in_track(recs)
    by_name = {r.filename: k for k, r in enumerate(recs)}
    assert prev[by_name["f0"]] is None and prev[by_name["f1"]] is None
    assert prev[by_name["f4"]] == by_name["f2"] and prev[by_name["f5"]] == by_name["f3"]


def test_augmentation_moves_the_flow_channel_with_the_image_but_never_brightens_it():
    rgb = disc_image(2.0, 48, np.random.default_rng(0), "frontal")
    flow = np.zeros((48, 48), np.uint8)
    flow[:, :8] = 100  # a band at the left edge
    cfg = AUGMENT_PRESETS["paper"]
    plain = augment(rgb, np.random.default_rng(3), cfg)
    both = augment(np.dstack([rgb, flow]), np.random.default_rng(3), cfg)
    np.testing.assert_array_equal(both[..., :3], plain)  # RGB exactly as without the channel
    assert both[..., 3].max() <= 100  # warped (interpolated), not scaled by the gain
    with pytest.raises(Exception, match="3 or 4"):
        augment(np.dstack([rgb, flow, flow]), np.random.default_rng(3), cfg)


def test_widened_network_reads_rgb_exactly_as_the_rgb_network():
    rng = np.random.default_rng(0)
    frames = [disc_image(f, 64, rng, "frontal") for f in (0.5, 2.0, 4.0)]
    rgb_net = responsive_model(frames, NetworkConfig())  # a fresh net reads every crop alike
    of2 = ForceRegressor(NetworkConfig(flow_channel=True)).eval()
    of2.load_state_dict(with_flow_channel(rgb_net.state_dict()))
    x = torch.stack([torch.from_numpy(f).permute(2, 0, 1) / 255 for f in frames[:2]])
    flow = torch.rand(2, 1, 64, 64)
    with torch.no_grad():
        torch.testing.assert_close(of2(torch.cat([x, flow], 1)), rgb_net(x))
        of2.backbone.stem[0].weight[:, 3].fill_(0.1)  # once trained, the flow matters
        assert not torch.allclose(of2(torch.cat([x, flow], 1)), rgb_net(x))
    with pytest.raises(InvalidConfig, match="3 \\(RGB\\)"):
        with_flow_channel(of2.state_dict())


def test_flow_crops_carry_a_fourth_channel_zero_on_each_tracks_first_frame(tiny_dataset):
    ds = load_dataset(tiny_dataset)
    crops = FrameTensorDataset(ds, range(len(ds.records)), 32, flow_channel=True)
    prev = previous_in_track(ds.records)
    x, _ = crops[0]
    assert x.shape == (4, 32, 32)
    firsts = [k for k in range(len(ds.records)) if prev[k] is None]
    later = [k for k in range(len(ds.records)) if prev[k] is not None]
    assert len(firsts) == 8 and all(not crops[k][0][3].any() for k in firsts)
    assert any(crops[k][0][3].any() for k in later)  # the disc grows between levels
    np.testing.assert_array_equal(  # RGB as the plain crops
        crops[5][0][:3].numpy(), FrameTensorDataset(ds, range(len(ds.records)), 32)[5][0].numpy()
    )


@pytest.fixture(scope="module")
def of2_checkpoint(tiny_dataset, trained, tmp_path_factory):
    """OF-2 fine-tuned for one epoch from the tiny RGB model."""
    from perception.training.train import TrainConfig, train

    out = tmp_path_factory.mktemp("of2") / "of2.pt"
    cfg = TrainConfig(
        input_size_px=32, epochs=1, batch_size=8, augment=True, seed=0, threads=1,
        precise_bn_batches=2, flow_channel=True, init_checkpoint=str(trained.checkpoint_path),
        appearance_p=0.5,
    )  # fmt: skip
    return train(tiny_dataset, out, cfg, progress=False)


def test_of2_fine_tunes_from_the_rgb_checkpoint_and_is_not_a_runtime_model(of2_checkpoint):
    from perception.runtime.estimator import ForceEstimator

    assert np.isfinite(of2_checkpoint.history[0].val_loss)
    ck = load_checkpoint(of2_checkpoint.checkpoint_path)
    assert ck.model.config.flow_channel
    assert ck.model.backbone.stem[0].weight.shape[1] == 4
    assert ck.training["initialised_from"]["checkpoint"] == "model.pt"
    with pytest.raises(CheckpointError, match="comparator"):
        ForceEstimator(ck, backend="torch")


def test_an_rgb_run_refuses_to_start_from_an_of2_checkpoint(of2_checkpoint, tiny_dataset, tmp_path):
    from perception.training.train import TrainConfig, train

    cfg = TrainConfig(
        input_size_px=32, epochs=1, batch_size=8, threads=1, precise_bn_batches=0,
        init_checkpoint=str(of2_checkpoint.checkpoint_path),
    )  # fmt: skip
    with pytest.raises(InvalidConfig, match="--flow-channel"):
        train(tiny_dataset, tmp_path / "x.pt", cfg, progress=False)


def test_of2_is_scored_beside_the_cnn_and_its_control(
    tiny_dataset, trained, of2_checkpoint, tmp_path
):
    cfg = EvaluateConfig(
        baselines=False, progress=False, threads=1, backend="torch", comparators=("of2",),
        of2_model=str(of2_checkpoint.checkpoint_path), of2_control=str(trained.checkpoint_path),
    )  # fmt: skip
    m = evaluate(tiny_dataset, trained.checkpoint_path, tmp_path / "e", cfg).metrics
    c = m["comparators"]
    assert [r["model"] for r in c["table"]] == ["cnn", "of2", "of2_control"]
    # the control here is the evaluated CNN itself: read the comparator's way, the same figure
    assert c["of2_control"]["mae_n"] == pytest.approx(c["cnn"]["mae_n"], abs=0.02)
    assert c["of2"]["mae_n"] != pytest.approx(c["cnn"]["mae_n"], abs=1e-6)
    w = c["of2"]["wilcoxon_vs_control"]
    assert w["n_sequences"] == 2 and 0.0 <= w["p_value"] <= 1.0
    card = "\n".join(_comparators_section(m))
    assert "| of2 |" in card and "| of2_control |" in card and "OF-2 against its control" in card


def test_of2_without_its_checkpoint_is_refused_before_any_work():
    with pytest.raises(InvalidConfig, match="--of2-model"):
        EvaluateConfig(comparators=("of2",))
    with pytest.raises(InvalidConfig, match="of2_control"):
        ComparatorConfig(of2_control="ctrl.pt")
    with pytest.raises(InvalidConfig, match="only with it"):
        ComparatorConfig(of2_model="of2.pt")  # given, but of2 not asked for
