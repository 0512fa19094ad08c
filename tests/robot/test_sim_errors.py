"""Each simulation error type, raised by the real failure it names (with the sim time)."""

from __future__ import annotations

import numpy as np
import pytest

from robot.errors import (
    InvalidSimOption,
    MujocoWarning,
    RenderUnavailable,
    RobotError,
    SimError,
    SimulationDiverged,
    ToolPunchedThrough,
)
from robot.sim.bench_scene import BenchConfig, BenchScene


@pytest.fixture(scope="module")
def scene() -> BenchScene:
    return BenchScene()


def test_hierarchy() -> None:
    for cls in (
        InvalidSimOption,
        MujocoWarning,
        RenderUnavailable,
        SimulationDiverged,
        ToolPunchedThrough,
    ):
        assert issubclass(cls, SimError) and issubclass(cls, RobotError)


@pytest.mark.parametrize(
    "field, value",
    [
        ("max_speed_m_per_s", 0.05),
        ("tool_tilt_rad", 2.0),
        ("size_px", 4),
        ("force_limit_n", 3.0),
        ("max_traction_m", 0.05),
    ],
)
def test_invalid_bench_option(field: str, value: object) -> None:
    with pytest.raises(InvalidSimOption) as err:
        BenchConfig(**{field: value})
    assert err.value.option == field and "valid" in str(err.value)


def test_invalid_targets(scene: BenchScene) -> None:
    with pytest.raises(InvalidSimOption, match="depth_m"):
        scene.set_target(depth_m=0.05)
    with pytest.raises(InvalidSimOption, match="traction_m"):
        scene.set_target(traction_m=0.02)
    with pytest.raises(InvalidSimOption, match="force_n"):
        scene.hold_force(9.0)


def test_nan_state_diverges(scene: BenchScene) -> None:
    scene.reset()
    scene.step(10)
    scene.data.qvel[0] = np.nan
    with pytest.raises(SimulationDiverged, match="qvel") as err:
        scene.step()
    assert err.value.time_s == pytest.approx(0.05)


def test_non_finite_state_is_caught() -> None:
    from robot.sim.guards import check_finite

    scene = BenchScene()
    scene.data.qacc[3] = np.inf
    with pytest.raises(SimulationDiverged, match="non-finite qacc"):
        check_finite(scene.data)
    scene = BenchScene()
    scene.data.actuator_force[0] = np.nan  # NaN forces hold the robot still: a press read 0 N
    with pytest.raises(SimulationDiverged, match="non-finite actuator_force"):
        check_finite(scene.data)


def test_exploding_contact_force() -> None:
    scene = BenchScene(BenchConfig(force_limit_n=5.5))
    scene.set_target(depth_m=0.012)
    with pytest.raises(SimulationDiverged, match="exploding contact force") as err:
        scene.run_until_settled()
    assert err.value.value > 5.5 and err.value.time_s > 1.0


def test_stepped_tool_punches_through(scene: BenchScene) -> None:
    scene.reset()
    # A step (teleport) instead of a ramp: the tip lands below the shell.
    scene.data.qpos[scene._press_q] = 0.014
    scene.data.ctrl[0] = 0.014
    with pytest.raises(ToolPunchedThrough, match="punched through") as err:
        scene.step(5)
    assert err.value.below_m > err.value.limit_m


def test_huge_velocity_diverges(scene: BenchScene) -> None:
    scene.reset()
    scene.data.qvel[0] = 1e12  # beyond mjMAXVAL: MuJoCo warns (badqvel) and resets the state
    with pytest.raises(SimulationDiverged, match="badqvel"):
        scene.step()


def test_mujoco_warning_is_raised(scene: BenchScene) -> None:
    scene.reset()
    scene.step(3)
    scene._cmd[1] = np.nan  # a NaN control: MuJoCo warns (badctrl) and zeroes it
    with pytest.raises(MujocoWarning, match="badctrl") as err:
        scene.step()
    assert err.value.counts["badctrl"] == 1 and err.value.time_s == pytest.approx(0.015)
