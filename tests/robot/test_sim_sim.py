"""Simulation of the robot in the scene: scripted motion, loops, RCM error, forces, frames."""

from __future__ import annotations

import numpy as np
import pytest

from robot.errors import InvalidSimOption, SimulationDiverged, ToolPunchedThrough
from robot.kinematics.model import load_model
from robot.kinematics.rcm_ik import RcmIkSolver
from robot.sim.guards import warning_counts
from robot.sim.press_probe import press_force_n
from robot.sim.scene import build_scene
from robot.sim.scripts import PressAndWobble
from robot.sim.simulation import SimConfig, Simulation


@pytest.fixture(scope="module")
def scene():
    return build_scene()


@pytest.fixture(scope="module")
def ik():
    return RcmIkSolver(load_model())


def _run(sim: Simulation, ik: RcmIkSolver, seconds: float, render_every: int = 0) -> dict:
    script = PressAndWobble()
    rows, frames = [], []
    n = round(seconds / sim.dt_s)
    for k in range(n):
        sim.set_solution(script.solve(ik, k * sim.dt_s))
        sim.step()
        r = sim.reading()
        rows.append(
            [
                r.t_s,
                r.tools["right"].contact.force_n,
                r.tools["left"].contact.force_n,
                r.tools["right"].shaft.rcm_error_m,
                r.tools["left"].shaft.rcm_error_m,
                r.camera_shaft.rcm_error_m,
                r.closure_residual_m,
                min(r.tools[s].shaft.port_clearance_m for s in ("left", "right")),
                *r.tools["right"].T_world_tip[:3, 3],
            ]
        )
        if render_every and sim.frame_due():
            frames.append(sim.render())
    return {"trace": np.array(rows), "frames": frames}


def _check_bounds(trace: np.ndarray) -> None:
    assert np.percentile(trace[:, 3:6], 99, axis=0).max() <= 0.5e-3  # dynamic RCM error p99
    assert trace[:, 6].max() <= 1e-4  # loop closures hold while moving
    assert trace[:, 7].min() > 0  # shafts stay inside the port


@pytest.fixture(scope="module")
def run2s(scene, ik):
    sim = Simulation(SimConfig(render_size_px=96), scene=scene)
    out = _run(sim, ik, 2.0, render_every=1)
    out["sim"] = sim
    return out


def test_scripted_2s_bounds_and_no_warnings(run2s) -> None:
    trace, sim = run2s["trace"], run2s["sim"]
    _check_bounds(trace)
    assert warning_counts(sim.data) == {}
    assert trace[-1, 1] > 1.0  # the right tool presses the tissue
    assert trace[:, 2].max() == 0.0  # the left tool stays above it
    assert np.all(np.diff(trace[:, 0]) == pytest.approx(sim.dt_s))


@pytest.mark.slow
def test_scripted_10s_bounds_and_no_warnings(scene, ik) -> None:
    sim = Simulation(scene=scene)
    out = _run(sim, ik, 10.0)
    _check_bounds(out["trace"])
    assert warning_counts(sim.data) == {}
    assert out["trace"][:, 1].max() > 2.5


def test_frames_at_60fps_with_sim_time_stamps(run2s) -> None:
    frames = run2s["frames"]
    assert len(frames) == 120
    t = np.array([f.t_exposure_s for f in frames])
    k = np.array([f.index for f in frames])
    assert np.array_equal(k, np.arange(120))
    assert np.all(t >= k / 60 - 1e-12) and np.all(t - k / 60 < 0.005 + 1e-12)
    first, last = frames[0].image, frames[-1].image
    assert first.shape == (96, 96, 3) and first.std() > 10
    assert np.abs(first.astype(float) - last.astype(float)).mean() > 0.5  # robot moved


def test_same_script_same_trace_bit_for_bit(scene, ik) -> None:
    a = _run(Simulation(scene=scene), ik, 1.5)["trace"]
    b = _run(Simulation(scene=scene), ik, 1.5)["trace"]
    assert a[-1, 1] > 0.1 and np.array_equal(a, b)


def test_targets_are_slew_limited(scene) -> None:
    sim = Simulation(scene=scene)
    q0 = sim.data.ctrl[sim._act_index["insertion_left"]]
    sim.set_targets({"insertion_left": q0 - 0.05})  # a 50 mm jump in the request
    sim.step(10)
    moved = q0 - sim.data.ctrl[sim._act_index["insertion_left"]]
    assert moved == pytest.approx(10 * sim.dt_s * sim.config.max_speed_m_per_s)


def test_bad_targets(scene) -> None:
    sim = Simulation(scene=scene)
    with pytest.raises(InvalidSimOption, match="rail_1"):
        sim.set_targets({"rail_7": 0.7})
    with pytest.raises(InvalidSimOption, match="finite"):
        sim.set_targets({"rail_1": float("nan")})
    with pytest.raises(InvalidSimOption, match="left"):
        sim.contact_force("middle")
    with pytest.raises(InvalidSimOption, match="render_size_px"):
        SimConfig(render_size_px=5)
    with pytest.raises(InvalidSimOption, match="punch_limit_m"):
        SimConfig(punch_limit_m=0.0)


def test_tool_punched_through_is_detected(scene) -> None:
    sim = Simulation(scene=scene)
    sim.step(2)
    # Teleport the right instrument 12 mm deeper (a step, not a ramp): it lands ~10 mm below
    # the shell (deeper, the distal shaft capsule's end lands in the shell too and the step
    # is caught as an exploding contact force instead).
    m = sim.model
    adr = m.jnt_qposadr[m.joint("insertion_right").id]
    sim.data.qpos[adr] += 0.012
    sim.set_targets({"insertion_right": float(sim.data.qpos[adr])})
    sim.data.ctrl[sim._act_index["insertion_right"]] = sim.data.qpos[adr]
    with pytest.raises(ToolPunchedThrough, match="tip_right") as err:
        sim.step(5)
    assert err.value.time_s == pytest.approx(0.01)


def test_divergence_is_detected(scene) -> None:
    sim = Simulation(scene=scene)
    sim.step(4)
    sim.data.qvel[3] = np.inf
    with pytest.raises(SimulationDiverged, match="qvel") as err:
        sim.step()
    assert err.value.time_s == pytest.approx(0.02)


def test_async_renderer_draws_the_same_frame(scene) -> None:
    from robot.sim.async_render import AsyncEndoscopeRenderer

    sim = Simulation(SimConfig(render_size_px=64), scene=scene)
    sim.step(5)  # state 4 (t = 20 ms) is frame 1
    assert sim.frame_due()
    sync = sim.render()
    with AsyncEndoscopeRenderer(sim.model, "endoscope", 64) as r:
        assert r.submit(sim.data, sim.time_s, sim.frame_index()) is None
        sim.step(3)  # physics moves on while the frame is drawn
        frame = r.result()
    assert frame.index == sync.index == 1 and frame.t_exposure_s == sync.t_exposure_s
    assert np.array_equal(frame.image, sync.image)
    with pytest.raises(InvalidSimOption, match="endoscope"):
        AsyncEndoscopeRenderer(sim.model, "nope")


def test_randomisation_in_the_robot_scene(scene) -> None:
    sim = Simulation(SimConfig(render_size_px=64), scene=scene)
    sim.step(1)
    nominal = sim.render().image
    rnd = sim.randomizer()
    sample = rnd.apply(5)
    m = sim.model
    # One skin spans shell and wall; where they are separate materials, both get the same draw.
    mats = [m.material(name).id for name in sim.scene.tissue_materials]
    assert mats[0] == m.material(sim.scene.tissue.name).id
    assert all(np.array_equal(m.mat_rgba[mats[0]], m.mat_rgba[i]) for i in mats)  # no seam
    assert sim.scene.tissue.young_pa == sample.young_pa
    assert np.abs(sim.render().image.astype(float) - nominal).mean() > 1.0
    rnd.restore()
    assert np.array_equal(sim.render().image, nominal)


def test_jaws_and_camera_follow_their_targets(scene) -> None:
    sim = Simulation(scene=scene)
    m, d = sim.model, sim.data
    goal = {"jaw_left_1": 0.4, "jaw_left_2": 0.4, "camera_insertion": 0.085}
    sim.set_targets(goal)
    sim.step(200)  # 1 s: slew-limited ramps plus settling
    for name, value in goal.items():
        q = d.qpos[m.jnt_qposadr[m.joint(name).id]]
        assert q == pytest.approx(value, abs=2e-3), name
    r = sim.reading()
    assert r.closure_residual_m <= 1e-4
    assert r.T_world_camera[2, 3] == pytest.approx(-0.035, abs=2e-3)  # 5 mm deeper than home


def test_tool_through_the_wall_is_detected(scene, ik) -> None:
    sim = Simulation(scene=scene)
    # The left tip 10 mm outside the shell, ramped down below the (rigid, visual) wall.
    top = scene.config.tissue_centre_w_m[2] + scene.config.tissue.radius_m
    home = scene.config.home
    with pytest.raises(ToolPunchedThrough, match="wall around the shell") as err:
        for k in range(400):
            z = top + 0.014 - 0.04 * min(k / 200, 1.0)
            sim.set_solution(
                ik.solve([-0.04, 0.0, z], home.tip_right_w, [0, 0, -1.0], home.camera_depth_m)
            )
            sim.step()
    assert err.value.below_m > sim.config.punch_limit_m and err.value.time_s > 0.3


def test_the_shell_reads_the_same_force_wherever_its_fine_zone_is(ik) -> None:
    """The same 4 mm press gives the same force under either instrument when the fine zone
    is under it; the left start with the fine zone left at the site is ~3x too stiff (8 mm
    from the pinned border, coarse cells), which the robot data set once recorded."""
    right = press_force_n("right", (0.003, -0.003), (0.0, 0.0), ik=ik)
    left_under = press_force_n("left", (-0.022, 0.004), (-0.022, 0.004), ik=ik)
    left_off = press_force_n("left", (-0.022, 0.004), (0.0, 0.0), ik=ik)
    assert 1.0 < right < 2.0
    assert left_under == pytest.approx(right, rel=0.05)
    assert left_off > 2.0 * right


def test_a_press_probe_with_a_bad_side_or_depth_is_refused(ik) -> None:
    with pytest.raises(InvalidSimOption, match="side"):
        press_force_n("third", (0.0, 0.0), ik=ik)
    with pytest.raises(InvalidSimOption, match="depth_m"):
        press_force_n("left", (0.0, 0.0), depth_m=0.02, ik=ik)
