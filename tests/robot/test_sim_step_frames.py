"""Simulation.step(n) loses no frame: it returns every 60 FPS frame that fell due in its n
steps, rendered only when asked (the documented usage, run as written)."""

from __future__ import annotations

import numpy as np
import pytest

from robot.errors import InvalidSimOption
from robot.kinematics.model import load_model
from robot.kinematics.rcm_ik import RcmIkSolver
from robot.sim.scene import build_scene
from robot.sim.scripts import PressAndWobble
from robot.sim.simulation import SimConfig, Simulation

CFG = SimConfig(render_size_px=32)  # small frames: the test is about which, not how


@pytest.fixture(scope="module")
def scene():
    return build_scene()


@pytest.fixture(scope="module")
def ik():
    return RcmIkSolver(load_model())


def _expected_frames(sim: Simulation, n_steps: int) -> list[int]:
    """Frame k is due at k / 60 s: those whose time falls within the first n_steps states."""
    return [k for k in range(1000) if k / CFG.frame_rate_hz < n_steps * sim.dt_s - 1e-12]


def test_documented_usage_returns_every_frame_of_a_stride(scene):
    with Simulation(CFG, scene) as sim:
        frames = []
        for _ in range(40):  # 40 strides of 10 steps: 2 s of sim time
            frames += sim.step(10, render=True)  # as in the module docstring
            sim.reading()
    want = _expected_frames(sim, 400)
    assert [f.index for f in frames] == want == list(range(120))
    for f in frames:
        # the first state at or after k / 60 s, stamped with its own time
        assert f.index / 60 - 1e-9 <= f.t_exposure_s < f.index / 60 + sim.dt_s
        assert f.image.shape == (32, 32, 3) and f.image.dtype == np.uint8


def test_the_old_usage_misses_them_all(scene):
    """`sim.step(10); if sim.frame_due(): ...` sees the latest step only (why step returns)."""
    with Simulation(CFG, scene) as sim:
        due = 0
        for _ in range(40):
            sim.step(10)
            due += sim.frame_due()
    assert due == 0


def test_frames_equal_those_of_single_steps_while_moving(scene, ik):
    """Stride 10 with render=True gives the same frames (images, times, numbers) as stepping
    one at a time and rendering when frame_due(), with the robot moving."""
    script = PressAndWobble()
    with Simulation(CFG, scene) as a, Simulation(CFG, scene) as b:
        got, ref = [], []
        for j in range(10):  # 0.5 s
            sol = script.solve(ik, j * 10 * a.dt_s)
            a.set_solution(sol)
            b.set_solution(sol)
            got += a.step(10, render=True)
            for _ in range(10):
                assert b.step() == []
                if b.frame_due():
                    ref.append(b.render())
    assert [f.index for f in got] == [f.index for f in ref] == list(range(30))
    assert [f.t_exposure_s for f in got] == [f.t_exposure_s for f in ref]
    assert all(np.array_equal(x.image, y.image) for x, y in zip(got, ref, strict=True))
    assert not np.array_equal(got[0].image, got[-1].image)  # it did move


def test_only_the_frames_asked_for_are_rendered(scene, monkeypatch):
    with Simulation(CFG, scene) as sim:
        seen = []

        def every_tenth(k: int) -> bool:
            seen.append(k)
            return k % 10 == 0

        frames = []
        for _ in range(20):  # 1 s
            frames += sim.step(10, render=every_tenth)
        assert seen == list(range(60))  # the predicate hears of every frame that fell due
        assert [f.index for f in frames] == [0, 10, 20, 30, 40, 50]

        def no_render(*args, **kwargs):
            raise AssertionError("rendered a frame nobody asked for")

        monkeypatch.setattr(sim.renderer, "render", no_render)
        assert sim.step(20) == [] and sim.step(20, render=False) == []
        assert sim.step(0, render=True) == []


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"n": -1}, "n"),
        ({"n": 2.0}, "n"),
        ({"n": True}, "n"),
        ({"n": 1, "render": "yes"}, "render"),
    ],
)
def test_bad_step_arguments_are_sim_options_errors(scene, kwargs, field):
    with Simulation(CFG, scene) as sim:
        with pytest.raises(InvalidSimOption) as err:
            sim.step(**kwargs)
        assert err.value.args and field in str(err.value)
        assert sim.steps == 0
