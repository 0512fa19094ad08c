"""Appearance randomisation for training: each kind changes the image as named, seeded."""

import numpy as np
import pytest

from perception.data.appearance import _KINDS, AppearanceConfig, randomize_appearance
from perception.errors import ImageFormatError, InvalidConfig
from tests.perception.synthetic import disc_image

KINDS = dict((fn.__name__.strip("_"), fn) for _, fn in _KINDS)


@pytest.fixture
def image():
    return disc_image(2.0, 64, np.random.default_rng(0), "frontal")


def test_haze_pulls_towards_a_light_tint_and_flattens_contrast(image):
    out = KINDS["haze"](image, 0.6, np.random.default_rng(0)).astype(float)
    assert out.mean() > image.mean() + 20
    assert out.std() < 0.7 * image.astype(float).std()


def test_stains_are_dark_red_and_cover_about_their_level(image):
    out = KINDS["stains"](image, 0.2, np.random.default_rng(1))
    changed = np.any(out != image, axis=2)
    assert 0.15 < changed.mean() < 0.6  # polygons are added until the level is reached
    r, g, b = out[changed].astype(float).mean(axis=0)
    assert r > 1.5 * g and r > 1.5 * b  # red
    assert out[changed].mean() < image[changed].mean() - 30  # and darker than the tissue


@pytest.mark.parametrize("level", [0.03, 0.1])
def test_highlights_saturate_about_their_area(image, level):
    out = KINDS["highlights"](image, level, np.random.default_rng(2))
    saturated = np.all(out == 255, axis=2).mean() - np.all(image == 255, axis=2).mean()
    assert 0.3 * level < saturated < 1.2 * level  # spots may overlap or leave the image


def test_cutout_paints_one_flat_region(image):
    out = KINDS["cutout"](image, 0.2, np.random.default_rng(3))
    changed = np.any(out != image, axis=2)
    assert 0.02 < changed.mean() < 0.25
    assert len(np.unique(out[changed].reshape(-1, 3), axis=0)) == 1


def test_probability_seed_and_errors(image):
    never = AppearanceConfig(probability=0.0)
    assert randomize_appearance(image, np.random.default_rng(0), never) is image
    always = AppearanceConfig(probability=1.0)
    a = randomize_appearance(image, np.random.default_rng(5), always)
    b = randomize_appearance(image, np.random.default_rng(5), always)
    assert np.array_equal(a, b) and not np.array_equal(a, image)
    assert a.shape == image.shape and a.dtype == np.uint8
    half = AppearanceConfig(probability=0.5)
    rng = np.random.default_rng(6)
    hit = [not np.array_equal(randomize_appearance(image, rng, half), image) for _ in range(200)]
    assert 0.35 < np.mean(hit) < 0.65
    with pytest.raises(InvalidConfig, match="probability"):
        AppearanceConfig(probability=1.5)
    with pytest.raises(ImageFormatError):
        randomize_appearance(image.astype(np.float32), rng, always)


def _kind_counts(monkeypatch, image, config, n=2000):
    """How often each kind is drawn: the kinds replaced by recorders."""
    import perception.data.appearance as appearance

    counts = [0] * len(_KINDS)

    def recorder(k):
        def apply(img, level, rng):
            counts[k] += 1
            return img

        return apply

    monkeypatch.setattr(
        appearance, "_KINDS", tuple((f, recorder(k)) for k, (f, _) in enumerate(_KINDS))
    )
    rng = np.random.default_rng(7)
    for _ in range(n):
        randomize_appearance(image, rng, config)
    return np.array(counts) / n


def test_kind_weights_set_the_mix_and_none_draws_uniformly(monkeypatch, image):
    weighted = _kind_counts(monkeypatch, image, AppearanceConfig(1.0, kind_weights=(3, 1, 1, 1)))
    assert abs(weighted[0] - 0.5) < 0.04 and np.all(abs(weighted[1:] - 1 / 6) < 0.04)
    cutouts = _kind_counts(monkeypatch, image, AppearanceConfig(1.0, kind_weights=(0, 0, 0, 2)))
    assert list(cutouts) == [0, 0, 0, 1]
    uniform = _kind_counts(monkeypatch, image, AppearanceConfig(1.0))
    assert np.all(abs(uniform - 0.25) < 0.04)


def test_no_weights_keep_the_draws_of_earlier_runs(image):
    """Runs trained before kind weights existed (the shipped model) reproduce: the same
    generator calls, so the same images for a seed."""
    rng = np.random.default_rng(9)
    got = [randomize_appearance(image, rng, AppearanceConfig(1.0)) for _ in range(8)]
    rng = np.random.default_rng(9)
    for out in got:
        rng.random()  # the probability draw
        field, apply = _KINDS[int(rng.integers(len(_KINDS)))]
        level = float(rng.uniform(0.0, getattr(AppearanceConfig(), field)))
        assert np.array_equal(out, apply(image, level, rng))


@pytest.mark.parametrize(
    "weights", [(1, 1, 1), (1, -1, 1, 1), (0, 0, 0, 0), (1, float("nan"), 1, 1)]
)
def test_bad_kind_weights_are_refused_naming_the_kinds(weights):
    with pytest.raises(InvalidConfig, match="haze, stains, highlights, cutouts"):
        AppearanceConfig(kind_weights=weights)
