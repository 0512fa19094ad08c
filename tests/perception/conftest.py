"""Shared fixtures of the perception tests: one tiny synthetic dataset per session."""

import pytest

from tests.perception.synthetic import write_synthetic


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    """8 sequences x 8 frames of 48 px (64 frames), written with DatasetWriter."""
    root = tmp_path_factory.mktemp("tiny_dataset")
    write_synthetic(root, n_sequences=8, frames_per_sequence=8, size_px=48, seed=0)
    return root
