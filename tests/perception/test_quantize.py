"""silsim quantize: the int8 backbone beside a checkpoint, and the estimator's use of it."""

import shutil

import numpy as np
import pytest

from perception.errors import CheckpointError
from perception.runtime.estimator import ForceEstimator
from perception.runtime.quantize import (
    CHECKPOINT_SHA256_KEY,
    checkpoint_sha256,
    int8_onnx_path_for,
    quantize_backbone,
)
from teleop.cli import main as silsim


@pytest.fixture
def model(trained, tmp_path):
    """A copy of the shared two-epoch model: its int8 file must not change other tests'."""
    return shutil.copy(trained.checkpoint_path, tmp_path / "model.pt")


def test_int8_backbone_is_made_from_its_checkpoint_and_used_by_auto(model, tiny_dataset):
    with pytest.raises(CheckpointError, match="does not exist: run `silsim quantize"):
        ForceEstimator.from_checkpoint(model, backend="onnx-int8")
    assert ForceEstimator.from_checkpoint(model).backend == "onnx"  # auto without the file
    path = quantize_backbone(model, tiny_dataset, crops=16)
    assert path == int8_onnx_path_for(model)
    fp32 = ForceEstimator.from_checkpoint(model, backend="onnx", mc_samples=0)
    int8 = ForceEstimator.from_checkpoint(model, mc_samples=0)
    assert int8.backend == "onnx-int8"
    assert int8._onnx.metadata[CHECKPOINT_SHA256_KEY] == checkpoint_sha256(model)
    rng = np.random.default_rng(0)
    x = rng.random((32, 3, 32, 32), dtype=np.float32)
    a, b = fp32.embed(x), int8.embed(x)
    assert a.shape == b.shape and not np.array_equal(a, b)  # really another network
    assert np.corrcoef(a.ravel(), b.ravel())[0, 1] > 0.99  # and the same one, rounded


def test_an_int8_file_of_another_checkpoint_is_not_used(model, trained, tiny_dataset, tmp_path):
    quantize_backbone(model, tiny_dataset, crops=16)
    other = tmp_path / "other.pt"
    shutil.copy(trained.checkpoint_path, other)
    with open(other, "ab") as f:  # another file (torch ignores trailing bytes)
        f.write(b"\0")
    shutil.copy(int8_onnx_path_for(model), int8_onnx_path_for(other))
    assert ForceEstimator.from_checkpoint(other).backend == "onnx"
    with pytest.raises(CheckpointError, match="made from another checkpoint"):
        ForceEstimator.from_checkpoint(other, backend="onnx-int8")


def test_quantize_command_errors_in_one_line(model, tiny_dataset, tmp_path, capsys):
    assert silsim(["quantize", "--model", str(tmp_path / "none.pt"), "--data", "x"]) == 2
    assert "does not exist" in capsys.readouterr().err
    bad = ["quantize", "--model", str(model), "--data", str(tiny_dataset), "--crops", "100000"]
    assert silsim(bad) == 2
    err = capsys.readouterr().err
    assert "crops=100000" in err and len(err.strip().splitlines()) == 1
