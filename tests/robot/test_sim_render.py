"""Endoscope rendering, 60 FPS pacing and randomisation hooks (no recompiling)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from robot.errors import InvalidSimOption
from robot.sim.bench_scene import VIEWS, BenchConfig, BenchScene
from robot.sim.randomize import RandomizationConfig
from robot.sim.render import EndoscopeRenderer, FramePacer


@pytest.fixture(scope="module")
def scene() -> BenchScene:
    s = BenchScene(BenchConfig(size_px=128))
    yield s
    s.close()


def _diff(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a.astype(float) - b.astype(float)).mean())


def test_every_view_renders_a_non_blank_image(scene: BenchScene) -> None:
    for view in VIEWS:
        f = scene.render(view)
        assert f.image.shape == (128, 128, 3) and f.image.dtype == np.uint8
        assert f.image.std() > 15 and f.image.mean() > 30
        assert f.t_exposure_s == scene.time_s


def test_image_changes_when_the_tool_indents(scene: BenchScene) -> None:
    scene.reset()
    before = scene.render("lateral").image
    scene.set_target(depth_m=0.008)
    scene.run_until_settled()
    after = scene.render("lateral").image
    assert scene.contact_force().force_n > 2.0
    assert _diff(before, after) > 0.5
    scene.reset()
    assert _diff(before, scene.render("lateral").image) == 0.0  # rendering is repeatable


def test_randomisation_changes_the_image_without_recompiling(scene: BenchScene) -> None:
    scene.reset()
    model_id = id(scene.model)
    nominal = scene.render("oblique").image
    rnd = scene.randomizer()
    sample = rnd.apply(3)
    assert 0.4 <= sample.light_intensity <= 1.5
    # The tint recolours; the brightness (channel sum) is intensity x nominal, in 40-150 %.
    for k, lid in enumerate(rnd.light_ids):
        nominal_sum = rnd._nominal["light_diffuse"][k].sum()
        assert scene.model.light_diffuse[lid].sum() == pytest.approx(
            sample.light_intensity * nominal_sum,
            rel=1e-6,  # float32 model fields
        )
    assert np.ptp(sample.light_rgb) > 0  # a tint was drawn
    assert 2.0e5 <= sample.young_pa <= 4.0e5 and 0.75 <= sample.foundation_scale <= 1.25
    assert scene.tissue.young_pa == sample.young_pa
    randomised = scene.render("oblique").image
    assert id(scene.model) == model_id
    assert _diff(nominal, randomised) > 1.0
    again = rnd.apply(3)
    assert np.array_equal(sample.cam_offset_m, again.cam_offset_m)  # seeded
    rnd.restore()
    assert np.array_equal(scene.render("oblique").image, nominal)


def test_each_hook_alone_changes_the_image(scene: BenchScene) -> None:
    scene.reset()
    nominal = scene.render("oblique").image
    off = dict(
        cam_pos_jitter_m=0.0,
        cam_rot_jitter_rad=0.0,
        light_intensity_range=(1.0, 1.0),
        light_tint=0.0,
        tissue_rgb_scale_range=(1.0, 1.0),
        tissue_specular_range=(0.6, 0.6),
        tissue_shininess_range=(0.85, 0.85),
    )
    for hook, value in [
        ("cam_pos_jitter_m", 0.003),
        ("light_intensity_range", (0.4, 0.5)),
        ("tissue_rgb_scale_range", (0.6, 0.7)),
    ]:
        rnd = scene.randomizer(RandomizationConfig(**{**off, hook: value}))
        rnd.apply(0, stiffness=False)
        assert _diff(nominal, scene.render("oblique").image) > 0.5, hook
        rnd.restore()


def test_frame_pacer_60fps() -> None:
    p = FramePacer(0.005, 60.0)
    steps = p.frames_until(1200)  # 6 s
    assert len(steps) == 360
    assert steps[:4] == [0, 4, 7, 10]
    times = np.array(steps) * 0.005
    assert np.all(times >= np.arange(360) / 60.0 - 1e-12)
    assert np.all(times - np.arange(360) / 60.0 < 0.005)
    assert [p.frame_at_step(s) for s in range(5)] == [0, None, None, None, 1]


def test_render_errors(scene: BenchScene) -> None:
    with pytest.raises(InvalidSimOption, match="frontal"):
        scene.render("top")
    with pytest.raises(InvalidSimOption, match="size_px"):
        EndoscopeRenderer(scene.model, size_px=8)
    with pytest.raises(InvalidSimOption, match="oblique"):
        EndoscopeRenderer(scene.model).camera_id("nope")
    with pytest.raises(InvalidSimOption):
        FramePacer(0.005, 500.0)
    with pytest.raises(InvalidSimOption, match="light_intensity_range"):
        RandomizationConfig(light_intensity_range=(0.2, 1.0))
    with pytest.raises(InvalidSimOption, match="camera"):
        from robot.sim.randomize import DomainRandomizer

        DomainRandomizer(scene.model, cameras=["nope"], lights=[])


def test_render_unavailable_is_typed() -> None:
    # An EGL device that does not exist: context creation fails; the renderer says so, typed.
    code = (
        "from robot.sim.bench_scene import BenchScene\nfrom robot.errors import RenderUnavailable\n"
        "s = BenchScene()\ntry:\n    s.render('frontal')\nexcept RenderUnavailable as e:\n"
        "    print('TYPED', e.backend)\n"
    )
    env = {**os.environ, "MUJOCO_GL": "egl", "MUJOCO_EGL_DEVICE_ID": "99"}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )
    assert "TYPED egl" in out.stdout, out.stderr[-2000:]
