"""The seam perception -> haptics: rendered frames -> shipped estimator -> mapper -> Omega 7.

The bench indentation scene (the one the shipped model was trained on) presses its tip
through rising force levels; a 60 FPS frame is rendered at each level and estimated with its
exposure time stamp; the haptic mapper turns the estimates into commands and the virtual
Omega 7 renders them. The rendered force must rise with the pressed force. With one time
stamp for every frame (the old `t_exposure_s=0.0` default) the mapper sees every later
estimate as stale and holds the first value: that is why the estimator requires the stamp.
"""

import itertools
import math

import numpy as np
import pytest

from haptics import HapticConfig, HapticMapper, VirtualOmega7
from perception.errors import InvalidTimestamp

LEVELS_N = (1.0, 2.0, 3.0, 4.0)  # below the Red edge, so every estimate shows a number


@pytest.fixture(scope="module")
def rising_frames():
    """(frames, true forces [N]): the tip hovering, then held at each of LEVELS_N."""
    from robot.sim.bench_scene import BenchConfig, BenchScene

    def next_frame(scene):
        while True:
            scene.step()
            if scene.frame_due():
                return scene.render("oblique")

    from robot.sim.look import load_look

    frames, forces = [], []
    # The shipped model was trained on frames of the "reference" look (robot.sim.look).
    with BenchScene(BenchConfig(size_px=128, look=load_look("reference"))) as scene:
        scene.set_target(depth_m=-0.003)
        scene.run_until_settled()
        frames.append(next_frame(scene))
        forces.append(scene.contact_force().force_n)
        for level in LEVELS_N:
            scene.hold_force(level)
            scene.run_until_settled(max_s=12.0)
            frames.append(next_frame(scene))
            forces.append(scene.contact_force().force_n)
    return frames, forces


@pytest.fixture(scope="module")
def estimator():
    from perception.runtime.shipped import BENCH_CHECKPOINT, shipped_estimator

    return shipped_estimator(BENCH_CHECKPOINT, backend="torch")  # these are bench frames


def _render(estimates, issued_s, settle_s: float = 0.05) -> list[float]:
    """Map each estimate, issue it at issued_s [s] (the device clock is the sim clock) and
    render it on a virtual Omega 7 (1 kHz servo, slew-limited); the rendered force [N]
    settle_s after each command."""
    mapper = HapticMapper(HapticConfig())
    rendered = []
    with VirtualOmega7() as device:
        for e, t in zip(estimates, issued_s, strict=True):
            device.advance_to(t)
            device.render(mapper.update(e, t_issued_s=t))
            device.step(settle_s)
            rendered.append(float(device.rendered_force_n[2]))
    return rendered


def test_rendered_command_rises_with_the_pressed_force(rising_frames, estimator):
    frames, forces = rising_frames
    assert forces[0] < 0.05
    assert all(abs(f - lv) < 0.05 for f, lv in zip(forces[1:], LEVELS_N, strict=True))
    times = [f.t_exposure_s for f in frames]
    assert all(b > a for a, b in itertools.pairwise(times))  # 60 FPS frames in sim time
    assert all(abs(t * 60 - round(t * 60)) < 0.3 for t in times)
    estimates = [estimator.estimate(f.image, f.t_exposure_s) for f in frames]
    assert [e.t_exposure_s for e in estimates] == times
    assert not any(e.withheld for e in estimates)
    rendered = _render(estimates, times)
    assert all(b > a for a, b in itertools.pairwise(rendered)), rendered
    assert rendered[-1] > rendered[0] + 2.0  # [N] of the device's 12 N

    # the trap the required stamp removes: one stamp for all, the command holds the first value
    stale = [e._replace(t_exposure_s=0.0) for e in estimates]
    held = _render(stale, times)
    assert np.allclose(held, held[0]) and held[-1] < rendered[-1] - 2.0


def test_the_exposure_time_is_required_and_finite(rising_frames, estimator):
    frame = rising_frames[0][0].image
    with pytest.raises(TypeError):
        estimator.estimate(frame)  # no default stamp
    for bad in (math.nan, math.inf, -math.inf, "soon", None):
        with pytest.raises(InvalidTimestamp, match="t_exposure_s") as err:
            estimator.estimate(frame, bad)
        assert err.value.value is bad
    with pytest.raises(InvalidTimestamp, match="frame 1"):
        estimator.estimate_batch([frame, frame], [0.0, math.nan])
