"""Preprocessing: resize + [0, 1]; wrong shape/dtype and NaN frames raise their own errors."""

import numpy as np
import pytest

from perception.errors import ImageFormatError, NonFiniteFrame
from perception.runtime.preprocess import preprocess_frame


def test_uint8_and_float_paths_agree():
    rng = np.random.default_rng(0)
    img = rng.integers(0, 256, (64, 80, 3), dtype=np.uint8)
    a = preprocess_frame(img, 32)
    b = preprocess_frame(img.astype(np.float32) / 255.0, 32)
    assert a.shape == (3, 32, 32) and a.dtype == np.float32
    assert 0.0 <= a.min() and a.max() <= 1.0
    assert np.allclose(a, b, atol=1.0 / 255.0)
    assert a.flags["C_CONTIGUOUS"]


@pytest.mark.parametrize(
    "frame",
    [
        np.zeros((32, 32), np.uint8),
        np.zeros((32, 32, 4), np.uint8),
        np.zeros((32, 32, 3), np.int16),
        np.zeros((32, 32, 3), np.uint16),
        np.full((32, 32, 3), 2.0, np.float32),  # float not in [0, 1]
        [[0, 0, 0]],
    ],
)
def test_wrong_shape_or_dtype(frame):
    with pytest.raises(ImageFormatError, match="expected RGB"):
        preprocess_frame(frame, 32)


def test_nan_frame_rejected():
    frame = np.full((32, 32, 3), 0.5, np.float32)
    frame[3, 4, 1] = np.nan
    frame[0, 0, 0] = np.inf
    with pytest.raises(NonFiniteFrame) as err:
        preprocess_frame(frame, 32)
    assert err.value.n_bad == 2
