"""Shared fixtures of the perception tests: one tiny synthetic dataset per session."""

import pytest

from tests.perception.synthetic import write_synthetic


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    """8 sequences x 8 frames of 48 px (64 frames), written with DatasetWriter."""
    root = tmp_path_factory.mktemp("tiny_dataset")
    write_synthetic(root, n_sequences=8, frames_per_sequence=8, size_px=48, seed=0)
    return root


@pytest.fixture(scope="session")
def trained(tiny_dataset, tmp_path_factory):
    """Two epochs at 32 px on the tiny dataset: (TrainResult, checkpoint path)."""
    from perception.training.train import TrainConfig, train

    out = tmp_path_factory.mktemp("model") / "model.pt"
    # 1 thread: 2 s; 2 threads on a loaded 2-core box: 30 s. No precise BN: a two-epoch
    # net's population statistics are tiny and it then amplifies input rounding (resizes)
    # far beyond the tolerances that the tests of the estimator's pipeline check
    cfg = TrainConfig(
        input_size_px=32, epochs=2, batch_size=8, augment=False, seed=0, threads=1,
        precise_bn_batches=0,
    )  # fmt: skip
    return train(tiny_dataset, out, cfg, progress=False)
