"""The EfficientNetV2-B0 regressor: exact parameter counts, shapes, MC-dropout, pretrained load."""

import subprocess
import sys

import pytest
import torch

from perception.errors import CheckpointError, InvalidConfig, PretrainedWeightsMismatch
from perception.model.network import (
    EMBEDDING_DIM,
    ForceRegressor,
    NetworkConfig,
    count_parameters,
    load_pretrained_backbone,
)


def test_parameter_counts_match_keras_exactly():
    count = count_parameters(ForceRegressor())
    assert count.trainable == 7_171_473
    assert count.keras_total == 7_232_081  # paper: 7,232,083
    assert count.bn_statistics == 60_608


def test_forward_shapes_and_channels_last():
    torch.manual_seed(0)
    model = ForceRegressor().eval()
    x = torch.rand(2, 3, 64, 64)
    with torch.no_grad():
        y = model(x)
        emb = model.embed(x)
        y_cl = model.to(memory_format=torch.channels_last)(x.to(memory_format=torch.channels_last))
    assert y.shape == (2,)
    assert emb.shape == (2, EMBEDDING_DIM)
    assert torch.allclose(y, y_cl, atol=1e-5)


def test_mc_dropout_spreads_only_with_dropout():
    import numpy as np

    from perception.runtime.uncertainty import head_weights, mc_head

    x = torch.rand(1, 3, 32, 32)
    for p, spreads in ((0.3, True), (0.0, False)):
        torch.manual_seed(0)
        model = ForceRegressor(NetworkConfig(head_dropout_p=p)).eval()
        with torch.no_grad():
            det, det2, emb = model(x), model(x), model.embed(x).numpy()
        assert torch.equal(det, det2)  # eval: deterministic
        res = mc_head(emb, head_weights(model), 8, np.random.default_rng(0))
        assert res.force_n == pytest.approx(det.numpy(), abs=1e-5)  # the dropout-free head
        assert (res.sigma_n[0] > 0) == spreads


def test_bad_config_rejected():
    with pytest.raises(InvalidConfig, match="head_dropout_p"):
        NetworkConfig(head_dropout_p=1.5)
    with pytest.raises(InvalidConfig, match=r"input_norm='clahe' is invalid; valid: one of"):
        NetworkConfig(input_norm="clahe")


def test_per_crop_norm_ignores_a_flat_haze():
    """A smoke-like blend with a flat colour, I' = (1 - a) I + a c, leaves the per-crop
    normalised network's output as it was (up to the flat-crop epsilon); ImageNet's moves."""
    torch.manual_seed(0)
    x = 0.3 + 0.4 * torch.rand(2, 3, 64, 64)  # the robot view's crops spread ~0.1 around 0.4
    hazed = 0.6 * x + 0.4 * torch.tensor([0.84, 0.84, 0.86]).view(1, 3, 1, 1)
    for norm, invariant in (("per_crop", True), ("imagenet", False)):
        torch.manual_seed(0)
        model = ForceRegressor(NetworkConfig(input_norm=norm)).eval()
        with torch.no_grad():
            clean, moved = model.embed(x), model.embed(hazed)
        change = ((moved - clean).norm() / clean.norm()).item()
        assert (change < 0.02) == invariant, (norm, change)


def test_load_pretrained_backbone_from_file(tmp_path):
    torch.manual_seed(1)
    source = ForceRegressor()
    path = tmp_path / "backbone.pt"
    torch.save(source.backbone.state_dict(), path)
    target = ForceRegressor()
    load_pretrained_backbone(target, path)
    for k, v in source.backbone.state_dict().items():
        assert torch.equal(target.backbone.state_dict()[k], v)
    # a full regressor state dict (backbone.* keys) works too
    full = tmp_path / "full.pt"
    torch.save(source.state_dict(), full)
    target = ForceRegressor()
    head_before = {k: v.clone() for k, v in target.head.state_dict().items()}
    load_pretrained_backbone(target, full)
    for k, v in source.backbone.state_dict().items():
        assert torch.equal(target.backbone.state_dict()[k], v)
    for k, v in target.head.state_dict().items():  # the file's head is ignored
        assert torch.equal(v, head_before[k])


def test_load_pretrained_backbone_mismatch(tmp_path):
    state = ForceRegressor().backbone.state_dict()
    state["stem.0.weight"] = torch.zeros(16, 3, 3, 3)
    del state["head.1.bias"]
    state["extra.weight"] = torch.zeros(1)
    state["stem.1.bias"] = [0.0] * 32  # not a tensor at all
    path = tmp_path / "bad.pt"
    torch.save(state, path)
    with pytest.raises(PretrainedWeightsMismatch) as err:
        load_pretrained_backbone(ForceRegressor(), path)
    assert err.value.missing == ["head.1.bias"]
    assert err.value.unexpected == ["extra.weight"]
    assert "stem.0.weight" in err.value.wrong_shape[0]
    assert err.value.wrong_shape[1].startswith("stem.1.bias: list")
    with pytest.raises(CheckpointError, match="does not exist"):
        load_pretrained_backbone(ForceRegressor(), tmp_path / "nope.pt")


def test_import_perception_does_not_import_torch():
    code = "import sys, perception; print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
