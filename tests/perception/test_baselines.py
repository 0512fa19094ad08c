"""Classical baselines: features and least-squares fits recover known relations."""

import numpy as np
import pytest

from perception.errors import InvalidConfig
from perception.evaluation.baselines import fit_baseline, image_features


def test_features_by_hand():
    img = np.zeros((64, 64, 3), np.uint8)
    img[:, 32:] = (255, 0, 0)  # right half red: one vertical edge
    f = image_features(img, size_px=64)
    assert f[:3] == pytest.approx([0.5, 0.0, 0.0])
    assert f[3:6] == pytest.approx([0.5, 0.0, 0.0])
    assert 0 < f[6] < 0.1  # a 1-2 px wide edge line over 64 rows
    assert image_features(np.zeros((32, 32, 3), np.uint8), 64)[6] == 0.0


def test_fits_recover_linear_and_quadratic():
    rng = np.random.default_rng(0)
    x = rng.random((200, 7))
    y_lin = 1.0 + x @ np.arange(1.0, 8.0)
    lin = fit_baseline(x, y_lin, 1)
    assert np.allclose(lin.predict(x), y_lin)
    y_quad = 0.5 + 2 * x[:, 0] ** 2 - x[:, 1] * x[:, 6]
    assert not np.allclose(fit_baseline(x, y_quad, 1).predict(x), y_quad, atol=1e-3)
    assert np.allclose(fit_baseline(x, y_quad, 2).predict(x), y_quad)
    assert len(fit_baseline(x, y_quad, 2).coef) == 36
    with pytest.raises(InvalidConfig):
        fit_baseline(x, y_lin, 3)
