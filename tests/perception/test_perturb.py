"""Perturbations reach their coverage/area/alpha (measured in the output image), seeded."""

import math

import numpy as np
import pytest

from perception.data.perturb import PERTURBATIONS, motion_blur_kernel, perturb
from perception.errors import InvalidConfig, UnknownChoice
from tests.perception.synthetic import disc_image

SIZE = 128


@pytest.fixture(scope="module")
def image():
    img = disc_image(2.5, SIZE, np.random.default_rng(0), "frontal")
    return np.minimum(img, 250)  # no saturated pixels to start with


def _tol(target):
    return max(0.1 * target, 0.004)


@pytest.mark.parametrize("level", PERTURBATIONS["blood"])
def test_blood_coverage(image, level):
    for seed in range(3):
        out = perturb(image, "blood", level, np.random.default_rng(seed))
        changed = np.any(np.abs(out.image.astype(int) - image) > 20, axis=2).mean()
        assert abs(out.achieved - level) < _tol(level)
        assert abs(changed - level) < _tol(level) + 0.01  # a few blood pixels match the tissue


@pytest.mark.parametrize("level", PERTURBATIONS["glare"])
def test_glare_area(image, level):
    for seed in range(3):
        out = perturb(image, "glare", level, np.random.default_rng(seed))
        saturated = np.all(out.image == 255, axis=2).mean()
        assert saturated == pytest.approx(out.achieved)
        assert abs(saturated - level) < _tol(level)


@pytest.mark.parametrize("level", PERTURBATIONS["occlusion"])
def test_occlusion_area(image, level):
    for seed in range(6):  # both styles: instrument shaft and tissue flap
        out = perturb(image, "occlusion", level, np.random.default_rng(seed))
        changed = np.any(out.image != image, axis=2).mean()
        assert abs(out.achieved - level) < _tol(level)
        assert changed <= out.achieved + 1e-9
        assert changed > 0.8 * level


@pytest.mark.parametrize("alpha", PERTURBATIONS["smoke"])
def test_smoke_alpha(alpha):
    black = np.zeros((SIZE, SIZE, 3), np.uint8)
    out = perturb(black, "smoke", alpha, np.random.default_rng(1))
    # on black, output = alpha x smoke colour (~215): mean alpha is measurable
    measured = out.image.astype(float).mean() / 216.7
    assert abs(out.achieved - alpha) < 0.02
    assert abs(measured - alpha) < 0.06


@pytest.mark.parametrize("length", PERTURBATIONS["motion_blur"])
def test_motion_blur_length(length):
    for angle in np.linspace(0, math.pi, 7):
        k = motion_blur_kernel(length, angle)
        ys, xs = np.nonzero(k)
        extent = max(xs.max() - xs.min(), ys.max() - ys.min()) + 1
        assert extent == length and np.count_nonzero(k) == length
        assert k.sum() == pytest.approx(1.0)
    img = np.zeros((41, 41, 3), np.uint8)
    img[20, 20] = 255
    out = perturb(img, "motion_blur", length, np.random.default_rng(2))
    ys, xs = np.nonzero(out.image[..., 0])
    assert max(np.ptp(xs), np.ptp(ys)) + 1 == length


def test_seeded_and_errors(image):
    a = perturb(image, "blood", 0.1, np.random.default_rng(7)).image
    b = perturb(image, "blood", 0.1, np.random.default_rng(7)).image
    assert np.array_equal(a, b)
    with pytest.raises(UnknownChoice, match="smoke, blood, glare, occlusion, motion_blur"):
        perturb(image, "rain", 0.1, np.random.default_rng(0))
    with pytest.raises(InvalidConfig):
        perturb(image, "glare", 1.5, np.random.default_rng(0))
    with pytest.raises(InvalidConfig):
        perturb(image, "motion_blur", 4, np.random.default_rng(0))
